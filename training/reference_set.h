#ifndef LABIAL_TRAINING_REFERENCE_SET_H_
#define LABIAL_TRAINING_REFERENCE_SET_H_

// The speaker's reference set: what training learns and synthesis reads. Plain values, no Ceres,
// no HDF5 in this header. Layout of the file on disk: training/REFSET.md.
//
// Units, once and for all:
//   - values (Vi, Vf, means, spreads, fit errors in mm) are in millimetres, like ParamTracks;
//   - times are in seconds; the sigmoid rate c is PER SECOND (the paper's 0.05 per ms = 50 /s);
//   - "% of range" is relative to ReferenceSet::ranges[param].span_mm().

#include <array>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/tracks.h"

namespace labial {

// Sig(t) = vi + (vf - vi) / (1 + exp(-c (t - t0))): the paper's Eq. 1 with absolute time.
struct Sigmoid {
  double vi = 0.0;  // initial value, mm
  double vf = 0.0;  // final value, mm
  double c = 50.0;  // rate, 1/s (> 0)
  double t0 = 0.0;  // centre, s (same clock as the tracks or the synthesised sentence)

  double Eval(double t) const { return vi + (vf - vi) / (1.0 + std::exp(-c * (t - t0))); }
  // How far the movement has come at t, in (0, 1): the logistic alone.
  double Logistic(double t) const { return 1.0 / (1.0 + std::exp(-c * (t - t0))); }
  // d Sig / d t, mm/s.
  double Derivative(double t) const {
    const double e = std::exp(-c * (t - t0));
    return (vf - vi) * c * e / ((1.0 + e) * (1.0 + e));
  }
};

// Key of a reference sigmoid: a parameter + the phonemes from the first constraining phoneme to the
// next one, neutral ones in between, in canonical inventory symbols (core/phonetics/inventory.h).
// Example: {kPR, {"i", "k", "y"}}; its string form is "PR:i k y".
struct ReferenceKey {
  LabialParam param = LabialParam::kLA;
  std::vector<std::string> phonemes;  // size >= 2; front() and back() constrain `param`

  // "PR:i k y".
  std::string ToString() const;
  // Inverse of ToString(); returns false when `text` is not "<LA|PR|ST|JA>:<p1> <p2> ...".
  static bool Parse(const std::string& text, ReferenceKey* key);
  // The phonemes joined by single spaces: "i k y".
  std::string PhonemeString() const;

  friend bool operator<(const ReferenceKey& a, const ReferenceKey& b) {
    if (a.param != b.param) return static_cast<int>(a.param) < static_cast<int>(b.param);
    return a.phonemes < b.phonemes;
  }
  friend bool operator==(const ReferenceKey& a, const ReferenceKey& b) {
    return a.param == b.param && a.phonemes == b.phonemes;
  }
};

// Where the centre t0 sits, relative to the end of the first phoneme (time A) and the onset of the
// last phoneme (time B) of the key. Both forms are stored:
//   t0 = A + t0_fraction * (B - A)  when B - A > 0 (fraction may be < 0 or > 1: anticipation that
//                                     starts inside the first phoneme, or lag into the last);
//   t0 = A + t0_offset_s             the form used when the gap B - A is 0 (adjacent phonemes, e.g.
//                                     "a p"), in the recording or in the sentence to synthesise.
// RelativeT0::Absolute() applies this rule (the paper's temporal adaptation, section 3.2.1): a t0
// between A and B keeps its fraction of the new gap. One beyond B (fraction > 1: the movement
// centred inside the last phoneme) keeps its recorded distance past B, (fraction - 1) x gap_s,
// scaled by `last_scale` (the last phoneme's duration in the sentence over its duration in the
// recordings), and one before A likewise inside the first phoneme: the gap's consonants say
// nothing of where a movement sits inside a vowel, and a fraction of a longer cluster would push it
// past the vowel's centre (on the simulator's Öhman speaker, `PR:u t p a` completed from `u t a`
// and `u p a`, fraction 1.25-1.65: t0 after /a/'s centre, the sigmoid a third of its way there).
struct RelativeT0 {
  double t0_fraction = 0.5;  // of (B - A); meaningless (0) when gap_s == 0
  double t0_offset_s = 0.0;  // t0 - A, seconds
  double gap_s = 0.0;        // B - A in the training recording(s), seconds (>= 0)

  double Absolute(double end_of_first_s, double onset_of_last_s, double first_scale = 1.0,
                  double last_scale = 1.0) const {
    const double gap = onset_of_last_s - end_of_first_s;
    if (gap > 1e-9 && gap_s > 1e-9) {
      if (t0_fraction > 1.0) return onset_of_last_s + (t0_fraction - 1.0) * gap_s * last_scale;
      if (t0_fraction < 0.0) return end_of_first_s + t0_fraction * gap_s * first_scale;
      return end_of_first_s + t0_fraction * gap;
    }
    return end_of_first_s + t0_offset_s;
  }
};

// One reference sigmoid: one key, fitted on one or several training recordings and merged.
struct ReferenceSigmoid {
  ReferenceKey key;
  double vi = 0.0;  // mm (mean over the merged recordings)
  double vf = 0.0;  // mm
  double c = 50.0;  // 1/s (mean over the merged recordings)
  RelativeT0 t0;    // means over the merged recordings

  // Mean durations in the training recordings (seconds), for synthesis's temporal adaptation.
  double first_duration_s = 0.0;  // of the first phoneme of the key
  double last_duration_s = 0.0;   // of the last phoneme of the key

  // Fit quality: RMS residual of the fit in mm and in % of the parameter's range (the mean over the
  // merged recordings), and the worst single recording.
  double rms_mm = 0.0;
  double rms_percent = 0.0;
  double max_rms_percent = 0.0;
  std::size_t num_samples = 0;            // track samples used by the fits, all recordings
  std::vector<std::string> source_items;  // item ids of the recordings merged (one per fit)

  // Spread across the merged recordings: sample standard deviations (0 for a single recording).
  double vi_sd = 0.0, vf_sd = 0.0, c_sd = 0.0, t0_fraction_sd = 0.0, t0_offset_sd = 0.0;

  std::size_t num_recordings() const { return source_items.size(); }
  // The sigmoid placed in a sentence whose first phoneme ends at A and last phoneme starts at B,
  // and lasts first_s and last_s there (NaN, or a duration the recordings lack: the recorded
  // distance beyond the gap is kept unscaled; RelativeT0::Absolute).
  Sigmoid ToSigmoid(double end_of_first_s, double onset_of_last_s,
                    double first_s = std::numeric_limits<double>::quiet_NaN(),
                    double last_s = std::numeric_limits<double>::quiet_NaN()) const {
    auto scale = [](double now, double recorded) {
      return std::isfinite(now) && now > 0.0 && std::isfinite(recorded) && recorded > 0.0
                 ? now / recorded
                 : 1.0;
    };
    return Sigmoid{vi, vf, c,
                   t0.Absolute(end_of_first_s, onset_of_last_s, scale(first_s, first_duration_s),
                               scale(last_s, last_duration_s))};
  }
};

// Statistics of one parameter over the samples of one phoneme's segments.
struct ValueStats {
  std::size_t count = 0;  // occurrences (segments)
  double min_mm = 0.0;    // over all samples of the segments
  double max_mm = 0.0;
  double mean_mm = 0.0;         // over all samples of the segments
  double centre_mean_mm = 0.0;  // mean of the values at the segments' centres
  double centre_sd_mm = 0.0;    // sample SD of those centre values (0 when count < 2): the spread
};

// Per-phoneme statistics of one parameter: overall and by context. A context is the phoneme's
// neighbours "L_R" ("#" at an item boundary), e.g. "a_i" for /p/ in /api/.
struct PhonemeStats {
  std::string phoneme;
  LabialParam param = LabialParam::kLA;
  ValueStats all;
  std::map<std::string, ValueStats> by_context;
  // Spread of the context means (SD of by_context[*].centre_mean_mm, 0 with < 2 contexts) in mm:
  // how much the phoneme's value varies across contexts. Drives the constraint rule.
  double context_sd_mm = 0.0;
};

// An isolated vowel's reference: the four parameters at its centre (category `vowel` items).
struct VowelReference {
  std::string phoneme;
  std::array<double, kNumLabialParams> mean_mm{};  // NaN for a parameter not available
  std::array<double, kNumLabialParams> sd_mm{};    // across recordings (0 for one)
  std::size_t count = 0;                           // recordings
  std::vector<std::string> source_items;
};

// Whether one phoneme constrains one parameter, and why (training/REFSET.md, "Constraint rule").
struct ConstraintEntry {
  std::string phoneme;
  LabialParam param = LabialParam::kLA;
  bool prior = false;       // the phonetic prior (core/phonetics/inventory.h)
  bool constrains = false;  // the decision used for this speaker
  // Evidence from the speaker's data: centre SD across occurrences and across contexts, in % of
  // the parameter's range, and the number of occurrences; NaN when there was no data.
  double spread_percent = 0.0;
  double context_spread_percent = 0.0;
  std::size_t count = 0;
  std::string reason;  // "prior, confirmed (spread 4.1 % <= 12 %)", "prior; no data", ...
};

// Interdependency of stretching on protrusion: ST = intercept + slope * PR, fitted on samples
// where both are available. When `used`, a phoneme that constrains PR also constrains ST (rounding
// determines stretching), so ST's transitions run between PR- or ST-constraining phonemes.
struct StOnPrDependency {
  bool used = false;
  double slope = 0.0;  // mm of ST per mm of PR (expected < 0: ST falls as PR rises)
  double intercept_mm = 0.0;
  double correlation = 0.0;  // Pearson r of ST and PR
  std::size_t num_samples = 0;
};

struct ConstraintTable {
  std::vector<ConstraintEntry> entries;  // one per (phoneme, parameter) seen or in the prior
  StOnPrDependency st_on_pr;
  // Does `phoneme` constrain `param` for this speaker (including the ST-on-PR rule)? False for a
  // phoneme not in the table.
  bool Constrains(const std::string& phoneme, LabialParam param) const;
  const ConstraintEntry* Find(const std::string& phoneme, LabialParam param) const;
};

// Range of one parameter over the training data; the denominator of every "% of range".
struct ParamRange {
  bool available = false;  // false: no training recording had this parameter (ST from EMA)
  double min_mm = 0.0;
  double max_mm = 0.0;
  double span_mm() const { return max_mm - min_mm; }
};

struct ReferenceSetMetadata {
  int format_version = 3;
  std::string speaker;          // manifest speaker id
  std::string language;         // manifest language (BCP-47 or ISO 639, e.g. "fr")
  std::string tool_version;     // labial version that trained the set
  std::string manifest_sha256;  // hex, of the manifest file as read ("" if trained without one)
  std::string created_utc;      // ISO 8601
  // TrainingOptions as name -> value text (training/training.h documents each option).
  std::map<std::string, std::string> training_options;
  // The training option `name` as a number; nullopt when the set does not record it or its text
  // is not a finite number.
  std::optional<double> NumericTrainingOption(const std::string& name) const;
};

// Synthesis settings chosen for the speaker by cross-validation inside the training split
// (synthesis/model_selection.h). Sets trained without selection, and every format-1 file, have
// `selected` false and every scale 1 (synthesis as configured).
struct SynthesisSettings {
  bool selected = false;
  // Scale of the Eq. 2 paradigmatic weights (a2, a3) of each parameter (>= 0).
  std::array<double, kNumLabialParams> paradigmatic_scale = {1.0, 1.0, 1.0, 1.0};
  // Weight of the term sum_i |s_i| that keeps each sigmoid at its recorded amplitude, relative
  // to the a weights (>= 0); NaN: synthesis's own (AmplitudeAdaptationOptions::ridge).
  std::array<double, kNumLabialParams> stiffness = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  // Paradigmatic target of a vowel: 1 its mean over its training contexts, 0 its isolated-vowel
  // mean (the paper), -1 synthesis's own choice (SynthesisOptions::vowel_targets_from_context).
  std::array<int, kNumLabialParams> context_vowel_targets = {-1, -1, -1, -1};
  // The weight of the incoming sigmoid's end in a junction's node value, in [0, 1]; NaN:
  // synthesis's own (SynthesisOptions::junction_incoming_weight).
  std::array<double, kNumLabialParams> junction_incoming_weight = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  // The junction's cross-fade width, in [0, 2]; NaN: synthesis's own
  // (SynthesisOptions::junction_blend).
  std::array<double, kNumLabialParams> junction_blend = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  // How far a junction's two sigmoids are re-levelled to meet on the node, in [0, 1]; NaN:
  // synthesis's own (SynthesisOptions::junction_relevel).
  std::array<double, kNumLabialParams> junction_relevel = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  std::string method;  // how they were chosen, e.g. "4-fold cross-validation, 70 sentences"
};

// The three synthesis models a reference set carries (format 3): the paper's reference sigmoids,
// Cohen & Massaro's dominance functions (synthesis/cohen_massaro.h) and the sliding-window
// regression (synthesis/window_model.h). kAuto is not stored: it is the per-parameter choice.
enum class SynthesisModel { kPaper = 0, kDominance = 1, kWindow = 2 };
constexpr int kNumSynthesisModels = 3;
constexpr std::array<SynthesisModel, kNumSynthesisModels> kAllSynthesisModels = {
    SynthesisModel::kPaper, SynthesisModel::kDominance, SynthesisModel::kWindow};
// "paper", "dominance", "window".
const char* SynthesisModelName(SynthesisModel model);
// Inverse of SynthesisModelName; false for any other text.
bool ParseSynthesisModel(const std::string& text, SynthesisModel* model);

// One phoneme's dominance function on one parameter (CohenMassaroPhoneme, plain values).
struct DominancePhoneme {
  std::string phoneme;  // canonical symbol, "_" for pauses
  double target_mm = 0.0;
  double log_alpha = 0.0;
  double log_theta_anticipation = 3.0;  // theta in 1/s^c
  double log_theta_carryover = 3.0;
  double offset_s = 0.0;
  double resistance_logit = -20.0;  // rho = 1 / (1 + exp(-logit)); used when `resistant`
  bool resistant = false;
};

// Cohen & Massaro's model as fitted in training (CohenMassaroModel::ToData / FromData).
struct DominanceModelData {
  bool fitted = false;
  double exponent = 1.0;  // c of the dominance
  double window_s = 0.6;  // segments further than this from a frame are ignored
  std::array<bool, kNumLabialParams> available{};
  std::array<double, kNumLabialParams> default_target_mm{};  // for phonemes unseen in training
  std::array<std::vector<DominancePhoneme>, kNumLabialParams> phonemes;  // sorted by symbol
};

// The sliding-window regression of one parameter (synthesis/window_model.h): the value at t is
//   (1 / (2L + 1)) sum_{l=-L..L} [x(t - l step)^T 1] weights.col(l + L),
// x(u) the phonetic features at u + j step, j = -K..K, concatenated (K = context_steps, L =
// output_steps); the result is clamped to [min_mm, max_mm].
struct WindowParamModel {
  bool fitted = false;
  int context_steps = 0;  // K
  int output_steps = 0;   // L
  double ridge = 0.0;     // lambda, per training frame (the features' Gram divided by the frames)
  double min_mm = 0.0, max_mm = 0.0;
  Eigen::MatrixXd weights;  // ((2K + 1) F + 1) x (2L + 1); the last row the intercepts
};

struct WindowModelData {
  bool fitted = false;
  double step_s = 0.025;              // spacing of the window's frames, s
  std::vector<std::string> features;  // the F feature names per frame (WindowFeatures::Names)
  std::array<WindowParamModel, kNumLabialParams> params;
  std::string method;  // how K, L and lambda were chosen
};

// The models that synthesise each parameter and their weights (each >= 0, a parameter's summing
// to 1): one model with weight 1 (`--model paper|dominance|window`), or auto's convex combination
// of the models' predictions (ModelChoice). A parameter's value is the weighted sum of its
// models' values; a model of weight 0 is not run.
struct ModelMix {
  std::array<std::array<double, kNumSynthesisModels>, kNumLabialParams> weight{};

  // Every parameter from `model` alone; each parameter from its own model alone.
  static ModelMix Single(SynthesisModel model);
  static ModelMix Single(const std::array<SynthesisModel, kNumLabialParams>& models);
  // Whether parameter p (or any parameter) gives `model` a weight above 0.
  bool Uses(int p, SynthesisModel model) const;
  bool Uses(SynthesisModel model) const;
  // Parameter p's model of largest weight (ties: the earlier model, the paper's first).
  SynthesisModel Main(int p) const;
  // Parameter p's models: "paper", or "0.62 paper + 0.38 dominance".
  std::string Describe(int p) const;
  // "LA paper, PR 0.62 paper + 0.38 dominance, ST dominance, JA paper".
  std::string Describe() const;
  // Every weight finite and >= 0, each parameter's summing to 1 (within 1e-9).
  bool Valid() const;
};

// What synthesises each parameter under `--model auto`, and why: each model's cross-validated
// RMSE on the training split (% of range; NaN: not measured), and the weights of the models'
// predictions that minimise the pooled held-out squared error (stacking; synthesis/
// model_selection.h), with that combination's held-out RMSE.
struct ModelChoice {
  bool decided = false;  // false: auto is the paper's model everywhere (older sets, no selection)
  ModelMix mix = ModelMix::Single(SynthesisModel::kPaper);
  std::array<std::array<double, kNumSynthesisModels>, kNumLabialParams> cv_rmse_percent = {{
      {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
       std::numeric_limits<double>::quiet_NaN()},
      {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
       std::numeric_limits<double>::quiet_NaN()},
      {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
       std::numeric_limits<double>::quiet_NaN()},
      {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
       std::numeric_limits<double>::quiet_NaN()},
  }};
  std::array<double, kNumLabialParams> auto_cv_rmse_percent = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  std::string method;
};

// When the lips are in contact around a bilabial, measured in training: in each training bilabial
// whose lowest LA is at most ContactTiming::kContactMm above the closure, the contact is the run
// of frames at most that above it around the lowest one (real lips press on below the median
// closure while they touch). Its edges, where LA crosses that tolerance between the run's first
// (last) frame and the one before (after) it, interpolated (the frames' own times would put the
// onset late and the release early by half a frame on average), are timed from the bilabial's
// start and end; the median of each, by the phone before (onset) and after (release) the
// bilabial. And how fast the speaker's lips close and open: the 99.9th percentile of LA's falling
// and rising speeds between consecutive training frames.
struct ContactTiming {
  // A frame is in contact at most this above the closure, mm (the evaluation's closed frames'
  // tolerance).
  static constexpr double kContactMm = 0.5;
  // The speeds' percentile (robust to a tracking glitch, near the fastest movement otherwise).
  static constexpr double kSpeedPercentile = 99.9;
  struct Median {
    double s = 0.0;         // median offset, seconds (negative: before the boundary)
    std::size_t count = 0;  // bilabials measured
  };
  // By key: the neighbour's symbol; its class ("*vowel", "*semivowel", "*consonant", "*pause":
  // a pause or the edge of the item); "*", every bilabial.
  std::map<std::string, Median> onset, release;
  // mm/s; +infinity when not measured (no bound around a contact).
  double closing_mm_per_s = std::numeric_limits<double>::infinity();
  double opening_mm_per_s = std::numeric_limits<double>::infinity();
  // How much earlier than its median onset and later than its median release synthesis holds a
  // contact, s (>= 0): chosen by the model selection so that the held-out sentences' closed
  // frames are held (ModelSelectionOptions::closed_frames_target); 0 in sets before format 9.
  double margin_s = 0.0;

  bool empty() const { return onset.empty() || release.empty(); }
  // The most specific measured key of a neighbour: its symbol, its class, then every bilabial
  // (leave-one-out on the training bilabials of the 12-run matrix: the symbol's median whenever
  // it was measured predicts a held-out contact best). 0 when empty.
  static double Lookup(const std::map<std::string, Median>& table, const std::string& symbol,
                       const std::string& class_key);
};

// The speaker's closure, measured in training: the median over the training segments of the
// phonemes whose prior target on LA is a closure (/p b m/) of the lowest LA in the segment, mm;
// NaN when not measured (older sets, no bilabial).
struct ClosureMeasure {
  double la_mm = std::numeric_limits<double>::quiet_NaN();
  std::size_t segments = 0;
  ContactTiming timing;  // empty: not measured (sets of format < 5)
};

struct ReferenceSet {
  // 2: pause transitions ("_" keys), per-parameter adopt thresholds, /synthesis. 3: /models (the
  // dominance and window models, the per-parameter choice, the closure). 4: auto's weights per
  // parameter and model (/models/weights). 5: the lips' contact timing (/models/contact_*). 6: the
  // junctions' weights and widths (/synthesis junction_incoming_weight, junction_blend). 7: the
  // parameters' lags (root attribute lag_s; before: no lag). 8: the junctions' re-levelling
  // (/synthesis junction_relevel; before: none). 9: the contact's margin (/models
  // contact_margin_s; before: 0). Older
  // files are read as they are (no /synthesis group in format 1; no /models before 3: auto is the
  // paper's model; in 3, auto's choice has weight 1).
  static constexpr int kFormatVersion = 9;

  ReferenceSetMetadata metadata;
  std::array<ParamRange, kNumLabialParams> ranges;
  std::map<ReferenceKey, ReferenceSigmoid> sigmoids;
  std::vector<PhonemeStats> phoneme_stats;       // sorted by (param, phoneme)
  std::map<std::string, VowelReference> vowels;  // by phoneme
  ConstraintTable constraints;
  SynthesisSettings synthesis;
  DominanceModelData dominance;
  WindowModelData window;
  ModelChoice choice;
  ClosureMeasure closure;
  // Each parameter's articulatory lag behind the phones, s (MeasureLag, training/training.h):
  // the paper's statistics, sigmoids and constraints are of the parameter read this much after
  // each phone's time, and its synthesis places them so (the other models, the ranges and the
  // lips' contact are on the measured clock). 0: none (sets before format 7).
  std::array<double, kNumLabialParams> lag_s{};

  // Lookup by key; nullptr when absent.
  const ReferenceSigmoid* Find(const ReferenceKey& key) const;
  const ReferenceSigmoid* Find(LabialParam param, const std::vector<std::string>& phonemes) const;
  // By "i k y" (phonemes separated by spaces).
  const ReferenceSigmoid* Find(LabialParam param, const std::string& phoneme_string) const;
  const PhonemeStats* FindStats(const std::string& phoneme, LabialParam param) const;
  const VowelReference* FindVowel(const std::string& phoneme) const;
  // All sigmoids of one parameter.
  std::vector<const ReferenceSigmoid*> SigmoidsOf(LabialParam param) const;
};

// Writes `set` to `path` as HDF5 (layout: training/REFSET.md) atomically: a temporary file beside
// `path`, renamed on success. Throws DataError naming `path` when it cannot be written.
void WriteReferenceSet(const std::filesystem::path& path, const ReferenceSet& set);

// Reads a set written by WriteReferenceSet. Throws DataError naming the file and the object (e.g.
// "/sigmoids/PR/3") for a missing, truncated or foreign file, or a newer format version.
ReferenceSet ReadReferenceSet(const std::filesystem::path& path);

}  // namespace labial

#endif  // LABIAL_TRAINING_REFERENCE_SET_H_
