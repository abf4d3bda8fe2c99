#ifndef LABIAL_TRAINING_TRAINING_H_
#define LABIAL_TRAINING_TRAINING_H_

// The training stage of the paper (section 3): from each training item's parameter tracks and phone
// sequence to the speaker's reference set.
//
//   1. ranges of the four parameters over the training items (the "% of range" denominators),
//      and each parameter's lag behind the phones (MeasureLag): the paper's model is trained and
//      synthesised on the phones' clock moved that much later, per parameter;
//   2. per-phoneme statistics (min, max, mean, spread at the centre, by context) and the
//      isolated-vowel references (items of category vowel);
//   3. the constraint table: the inventory's phonetic prior refined by the speaker's data (rule
//      below and in training/REFSET.md), and the interdependency of ST on PR;
//   4. the relevant transitions of every training item: for each parameter, from one constraining
//      phoneme to the next across the neutral ones (pauses end a chain);
//   5. a sigmoid fitted to each (training/sigmoid_fit.h), poor fits kept out with their reason;
//      the accepted fits of one key merged into one reference.
//
// Constraint rule (per parameter p with range R; spread = SD of p at the phoneme's centre over its
// occurrences, in % of R):
//   - fewer than min_occurrences occurrences: the prior decides;
//   - the prior says "constrains" for a vowel: kept (unless release_vowels, then as a consonant);
//   - the prior says "constrains" for a consonant: kept unless spread > release_spread_percent
//     and the phoneme's values are not distinct from the parameter's values over all phonemes:
//     the divergence KL(N(mean, sd) || N(grand mean, grand sd)) of its centre values from the
//     grand distribution of every phoneme's centre values is at most release_max_divergence (the
//     statistical test of critical articulators of Jackson & Singampalli 2009, "Statistical
//     identification of articulation constraints in the production of speech"). The same test
//     applies to a vowel under release_vowels: one whose aperture varies with its context but
//     stays far from the consonants' (an /a/ pulled towards its neighbours' closures) keeps its
//     node, since releasing it would run one sigmoid from the closure before it to the closure
//     after it across the open vowel;
//   - the prior says "neutral": constrains when spread <= adopt_spread_percent;
//   - ST also follows PR (when the ST-on-PR dependency is used, i.e. the correlation of ST and PR
//     over the training samples is <= st_on_pr_max_correlation): a phoneme constraining PR
//     constrains ST.

#include <array>
#include <cstddef>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "core/progress.h"
#include "core/tracks.h"
#include "training/reference_set.h"
#include "training/sigmoid_fit.h"

namespace labial {

// One item of the corpus as training sees it.
struct TrainingItem {
  std::string id;
  ItemCategory category = ItemCategory::kSentence;
  Split split = Split::kTrain;
  ParamTracks params;    // smoothed parameter tracks (mm)
  PhoneSequence phones;  // canonical symbols of the training inventory; pauses allowed
};

struct TrainingOptions {
  SigmoidFitOptions fit;
  // Train on items of split `train` only (the paper's 85 %); false: every item given.
  bool train_split_only = true;

  // Constraint rule (see the top of this file), spreads in % of the parameter's range.
  bool refine_constraints = true;  // false: the phonetic prior as it is
  double release_spread_percent = 20.0;
  // A prior constraint is released only when its divergence from the grand distribution is at
  // most this (nats, >= 0; infinity: the spread alone decides).
  double release_max_divergence = 0.5;
  // Whether a vowel's prior constraint may be released at all. false: a vowel keeps every
  // target the prior gives it, however much its value varies with its context (the formal
  // algorithm of Robert et al. 2005 gives every vowel all three lip criteria; on speakers whose
  // vowels are coarticulated by superimposed consonant gestures, Ohman's, a released vowel lets
  // one sigmoid run from the consonant before it to the one after it across the vowel).
  bool release_vowels = false;
  double adopt_spread_percent = 5.0;
  // Per-parameter adopt thresholds (LA PR ST JA), e.g. chosen by cross-validation
  // (synthesis/model_selection.h); NaN: adopt_spread_percent. Each <= release_spread_percent.
  std::array<double, kNumLabialParams> param_adopt_spread_percent = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  // The adopt threshold of one parameter (the per-parameter one when set).
  double AdoptSpreadPercent(LabialParam param) const;
  std::size_t min_occurrences = 3;
  // Lip contact: LA's sigmoids are fitted as the virtual movement that contact stops at the
  // speaker's closure (TransitionSamples::floor_mm; the closure measured from the same items,
  // MeasureClosure), so that a closure held after its phoneme and its late release are learnt.
  // Off by default: on the 12-run matrix of three speaker models (70 training sentences each) it
  // holds more closed frames on 11 runs at the same RMSE, but on the demo's 4 training sentences
  // it is worse on both seeds (training/REFSET.md, "Lip contact").
  bool lip_contact = false;
  // ST on PR: used when enabled and the correlation r(ST, PR) <= this (stretching falls as
  // protrusion rises).
  bool use_st_on_pr = true;
  double st_on_pr_max_correlation = -0.3;

  // Range of each parameter: these percentiles of the training samples (0 and 100: the full range,
  // as the paper's "% of the full range").
  double range_low_percentile = 0.0;
  double range_high_percentile = 100.0;

  // The value "at the phoneme's centre": mean over the middle `centre_fraction` of the segment
  // (at least the sample nearest the centre).
  double centre_fraction = 0.2;
  // Transitions shorter than this (centre to centre, s) are not fitted (reason logged).
  double min_transition_s = 0.02;
  // The speaker's rest posture: pauses at least this long (s) give the statistics of the pause
  // symbol "_" (value at the pause's centre, as for phonemes), which synthesis uses at phrase
  // boundaries. Shorter pauses are ignored (the articulators do not reach rest in them).
  double rest_min_pause_s = 0.15;
  // Phrase boundaries as transition ends: a pause at least rest_min_pause_s long is a node of the
  // relevant transitions of every parameter (the rest posture constrains them all), so that the
  // movements out of and back to rest are learnt as reference sigmoids ("_ p", "a _", ...) as
  // every other transition. The pause stands at its anchor (PauseAnchor): an item's leading or
  // trailing pause where it is farthest from speech, at most pause_reach_s (s) away from the
  // speech (the articulators keep moving to rest well into a pause, so its centre is no rest
  // value); a pause between phonemes at its centre. false: a pause only ends a chain.
  bool pause_transitions = true;
  double pause_reach_s = 0.5;

  // The articulatory lag (MeasureLag): per parameter, the delay of the movement behind the
  // phone segmentation, measured on the training items and applied by the paper's model (its
  // statistics, transitions and synthesis read the parameter at each phone's time plus the lag).
  // false: no lag, the phones' own clock (the paper). The lags tried: 0 to max_lag_s by
  // lag_step_s (max_lag_s in [0, 1], lag_step_s >= 1 ms; a movement that leads the phones is not
  // modelled: a lead would make the live stream's frames depend on phones not yet pushed).
  bool measure_lag = true;
  double max_lag_s = 0.15;
  double lag_step_s = 0.005;

  // Threads for the fits (0: hardware concurrency).
  int num_threads = 1;

  bool Check() const;
  // Every option as name -> value text, for the reference set's metadata.
  std::map<std::string, std::string> ToMap() const;
};

// One relevant transition of one item.
struct TransitionRecord {
  std::string item_id;
  ReferenceKey key;
  double window_begin_s = 0.0;  // centre of the first phoneme
  double window_end_s = 0.0;    // centre of the last phoneme
  double end_of_first_s = 0.0;
  double onset_of_last_s = 0.0;
  bool accepted = false;
  bool flat = false;
  bool at_edge = false;  // fitted flat because the movement's centre fell at the window's edge
  double rms_percent = 0.0;
  std::string reason;  // why it was kept out (empty when accepted)
};

struct ParamTrainingSummary {
  bool available = false;
  std::size_t transitions_found = 0;
  std::size_t transitions_fitted = 0;  // accepted
  std::size_t transitions_rejected = 0;
  std::size_t transitions_flat = 0;        // accepted as flat (among the fitted)
  std::size_t transitions_at_edge = 0;     // of those, flat because t0 fell at the window's edge
  std::size_t references = 0;              // distinct keys in the set
  std::vector<double> fit_errors_percent;  // RMS % of range of the accepted fits, sorted
  // Percentile of fit_errors_percent (NaN when empty), q in [0, 100].
  double FitErrorPercentile(double q) const;
};

struct TrainingSummary {
  std::size_t items_given = 0;
  std::size_t items_used = 0;  // after the split filter
  std::size_t vowel_items = 0;
  std::size_t phonemes = 0;  // phone segments (not pauses) in the used items
  std::array<ParamTrainingSummary, kNumLabialParams> params;
  std::vector<TransitionRecord> transitions;     // every relevant transition, in item order
  std::array<double, kNumLabialParams> lag_s{};  // ReferenceSet::lag_s
  double time_s = 0.0;

  // A few lines: the lags, per parameter found/fitted/rejected, fit error median/p90/max % of
  // range, time.
  std::string BriefReport() const;
  // The most frequent rejection reasons (their first words), per parameter.
  std::map<std::string, std::size_t> RejectionReasons(LabialParam param) const;
};

// The speaker's closure (ReferenceSet::closure) measured on `items`: the median over the segments
// of the phonemes whose prior target on LA is a closure of the lowest LA in the segment, and the
// contact's timing (MeasureContactTiming).
ClosureMeasure MeasureClosure(const std::vector<const TrainingItem*>& items,
                              const Inventory& inventory);
// The lips' contact around those segments (ContactTiming), at the closure `closure_mm`.
ContactTiming MeasureContactTiming(const std::vector<const TrainingItem*>& items,
                                   const Inventory& inventory, double closure_mm);
// A bilabial: a phone (not a pause) whose phoneme's prior target on LA is a closure (/p b m/ in
// French), the phones whose lips meet.
bool IsBilabial(const Phone& p, const Inventory& inventory);
// A bilabial's neighbour (nullptr: the item's edge) as ContactTiming keys it: its symbol ("_" for
// a pause or the edge) and its class ("*vowel", "*semivowel", "*consonant", "*pause").
std::pair<std::string, std::string> ContactNeighbourKeys(const Phone* phone,
                                                         const Inventory& inventory);

// Mean of the finite samples of column `col` in the middle `fraction` of [a, b] (a phoneme's value
// at its centre); the sample nearest the centre when that span holds none; NaN when there is no
// finite value.
double CentreValue(const ParamTracks& tracks, int col, double a, double b, double fraction);

// The articulatory lag of each parameter (ReferenceSet::lag_s), s: of the lags 0, lag_step_s, ...
// up to max_lag_s, the one at which the phonemes' identities explain most of the parameter's
// variance over the phoneme segments of `items` (eta squared of the value at centre + lag, each
// value the mean over the middle centre_fraction of the segment moved by the lag, grouped by
// symbol; over the phonemes seen at least min_occurrences times, pauses aside; the smallest lag
// on a tie). A speaker whose lips reach each phoneme's target some time after its acoustic centre
// (a damped articulator) is read where the phoneme rules the lips. 0 for a parameter without
// tracks, with fewer than two such phonemes, or whose share is largest at max_lag_s (still rising
// there: no maximum measured).
std::array<double, kNumLabialParams> MeasureLag(const std::vector<const TrainingItem*>& items,
                                                const TrainingOptions& options);

// `tracks` advanced per parameter by `lag_s` (the value at t is the one measured at t + lag, by
// linear interpolation; the last frame held beyond the end): the parameter on the phones' clock
// moved by the lag.
ParamTracks AdvanceTracks(const ParamTracks& tracks,
                          const std::array<double, kNumLabialParams>& lag_s);

// Trains the reference set. `inventory` is that of the items' phones (core/phonetics); `metadata`
// is copied into the set (training options are filled in here). Throws DataError naming the item
// for an item whose phones use a symbol missing from the inventory, whose tracks have no frames or
// a non-positive rate, or when no item is left to train on. `progress` may be null. The set's
// closure is measured on the items it trains on (MeasureClosure).
ReferenceSet TrainReferenceSet(const std::vector<TrainingItem>& items, const Inventory& inventory,
                               const TrainingOptions& options, const ReferenceSetMetadata& metadata,
                               Progress* progress, TrainingSummary* summary);

// Sigmoid fits kept between trainings of the same items under other options (the adopt
// candidates of a cross-validation): a fit depends only on the item, the parameter, the
// transition's window, the parameter's range, its floor (lip contact), its lag and the fit
// options, so a
// training that meets the same transition takes the kept fit, the very one it would compute.
// Thread-safe. A cache serves one set of items and one FitOptions: make a new one otherwise.
class SigmoidFitCache {
 public:
  struct Key {
    std::string item_id;
    int param = 0;
    double window_begin_s = 0.0, window_end_s = 0.0;
    double range_mm = 0.0;
    double floor_mm = 0.0;  // TransitionSamples::floor_mm
    double lag_s = 0.0;     // the parameter's lag (ReferenceSet::lag_s) the samples are read at
    auto operator<=>(const Key&) const = default;
  };
  // The kept fit, or null (then the caller fits and Put()s).
  std::optional<SigmoidFit> Find(const Key& key) const;
  void Put(const Key& key, const SigmoidFit& fit);
  std::size_t hits() const;
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::map<Key, SigmoidFit> fits_;
  mutable std::size_t hits_ = 0;
};

// The same, taking and keeping fits in `cache` (null: none).
ReferenceSet TrainReferenceSet(const std::vector<TrainingItem>& items, const Inventory& inventory,
                               const TrainingOptions& options, const ReferenceSetMetadata& metadata,
                               Progress* progress, TrainingSummary* summary,
                               SigmoidFitCache* cache);

// The relevant transitions of one phone sequence for one parameter under a constraint table:
// pairs of indices (first, last) into phones.phones, consecutive constraining phonemes in a chain
// without pauses. A pause at least `boundary_pause_s` long is itself a node (a phrase boundary:
// the rest posture constrains every parameter) and so begins and ends chains; shorter pauses only
// end a chain (the default: every pause only ends a chain).
std::vector<std::pair<std::size_t, std::size_t>> RelevantTransitions(
    const PhoneSequence& phones, LabialParam param, const ConstraintTable& constraints,
    double boundary_pause_s = std::numeric_limits<double>::infinity());

// The time at which the pause phones[i] stands as a node of the relevant transitions (its "centre"
// as a transition end): a pause with no phoneme before it (a leading pause) at
// max(start, end - reach_s), one with no phoneme after it (trailing) at min(end, start + reach_s),
// a pause between phonemes at its centre. Training and synthesis use the same rule.
double PauseAnchor(const std::vector<Phone>& phones, std::size_t i, double reach_s);

// The constraint table of the prior alone (every phoneme of the inventory), as used when the data
// cannot refine it.
ConstraintTable PriorConstraintTable(const Inventory& inventory);

}  // namespace labial

#endif  // LABIAL_TRAINING_TRAINING_H_
