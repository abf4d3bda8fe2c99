#ifndef LABIAL_SYNTHESIS_SYNTHESIZER_H_
#define LABIAL_SYNTHESIS_SYNTHESIZER_H_

// Synthesis of lip and jaw trajectories from a timed phoneme sequence and a speaker's reference
// set (Robert, Laprie & Bonneau 2007, section 3):
//
//  1. segmentation into overlapping CV / VCV / VCCV (and longer cluster) units;
//  2. for each parameter, its relevant transitions: from one phoneme that constrains it (the
//     reference set's constraint table) to the next, across the neutral ones;
//  3. each transition's reference sigmoid retrieved by its key, or completed (missing vowels by
//     barycentric coordinates among the anchor vowels /a i u y/, both vowels in two steps, missing
//     clusters V1 C1 C2 V2 by overlapping V1 C1 V2 and V1 C2 V2, a key with neutral phonemes
//     inside from its ends' V1 V2, recorded adjacent, whose values it takes and whose t0 it takes
//     from the speaker's recorded transitions of its kind, FallbackBuckets), or, when nothing can
//     be completed, built from the phoneme statistics; the provenance says which. A completed
//     vowel end keeps the residual of the barycentric fit on the isolated vowels (the
//     interpolation reproduces the vowel's own isolated value, which the convex combination of
//     the anchors alone does not for a vowel outside their simplex, e.g. a nasal vowel);
//  4. temporal adaptation (t0 kept at its relative position between the end of the first phoneme
//     and the onset of the last; RelativeT0::Absolute);
//  5. amplitude adaptation (Eq. 2, synthesis/amplitude_adaptation.h); for a set trained with lip
//     contact (TrainingOptions::lip_contact), whose references into and out of a closure are
//     virtual movements aimed beyond contact, a closure's LA target is the speaker's closure as a
//     limit (AmplitudeNode::target_is_limit), so that depth is not pulled back to contact;
//  6. a spline through the concatenated sigmoids, sampled at any rate; LA never below the
//     speaker's closure (ReferenceSet::closure, measured in training), lip contact being a
//     physical limit (SynthesisOptions::stop_at_lip_contact).
//
// Concatenation: sigmoid i of a parameter rules the time from the centre of its first phoneme
// (tmin) to the centre of its last (tmax); before the first transition and after the last the
// value is held. Where two meet on a phoneme they are cross-faded, the node taking
// SynthesisOptions::junction_incoming_weight of the incoming sigmoid (chosen per parameter by
// cross-validation in training). A pause longer than SynthesisOptions::phrase_pause_s is a phrase
// boundary: it constrains every parameter towards the speaker's rest value (the statistics of the
// pause symbol "_" when the reference set has them, else the parameter's mean posture), and it
// decouples the amplitude adaptation of the phrases on either side. Shorter pauses are neutral.

#include <array>
#include <cstddef>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "synthesis/amplitude_adaptation.h"
#include "synthesis/lip_contact.h"
#include "training/reference_set.h"
#include "training/training.h"

namespace labial {

// Eq. 2 weights of one phoneme (AmplitudeNode).
struct PhonemeWeights {
  double a1 = 1.0;  // junction
  double a2 = 0.6;  // start of a sigmoid on the phoneme (used for vowels only)
  double a3 = 0.6;  // end of a sigmoid on the phoneme
};

struct SynthesisOptions {
  // Output sampling rate, Hz (> 0).
  double rate_hz = 120.0;
  // Speech rate: 1 keeps the given durations; 2 speaks twice as fast (every duration halved,
  // times measured from the first phone's start). (> 0)
  double speech_rate = 1.0;
  // Hyperarticulation: Vi and Vf are moved away from the parameter's neutral value by this factor
  // (1: as trained; 1.3: 30 % larger excursions; < 1 hypoarticulation), within the speaker's
  // range. (> 0)
  double hyperarticulation = 1.0;
  // Amplitude adaptation (Eq. 2) on or off (the ablation).
  bool amplitude_adaptation = true;
  AmplitudeAdaptationOptions adaptation;
  // Default Eq. 2 weights of vowels and of consonants that constrain the parameter, and
  // per-phoneme overrides (canonical symbols). The paper gives a2 to vowels only; here resistant
  // consonants get a2 and a3 too (by default, stronger than vowels), so that a closure holds on
  // both sides of a short /p/ whose recorded sigmoids are too slow for it (fast speech). Set
  // consonant_weights.a2 = 0 for the paper's choice.
  PhonemeWeights vowel_weights;
  PhonemeWeights consonant_weights{1.0, 2.0, 2.0};
  std::map<std::string, PhonemeWeights> phoneme_weights;
  // Resistance to coarticulation scales the paradigmatic weights (a2, a3) of each phoneme and
  // parameter (the paper's "phoneme dependent" weights, applied "to phonemes having a certain
  // degree of resistance"): a2, a3 x 1 / (1 + (sd / (resistance_spread_percent % of range))^2),
  // sd the spread of the phoneme's value at its centre in the training data (the reference
  // set's statistics). A closure (sd ~ 0) keeps its full weight; a phoneme whose value varies
  // with its context is left to the junctions. 0 disables the scaling (>= 0), the default: on the
  // simulator's paper corpus (30 test sentences) 5 % gave 10.0 % RMSE against 9.6 % unscaled,
  // on the 4-sentence synthetic speaker of the tests 4.5 % against 5.6 %.
  double resistance_spread_percent = 0.0;
  // Paradigmatic target of a vowel in Eq. 2: its isolated-vowel mean (the paper), or its mean at
  // the centre over every training context (connected speech: isolated vowels are
  // hyperarticulated, so pulling sentence vowels to them overshoots).
  bool vowel_targets_from_context = false;
  // The vowels whose units were recorded systematically, among which missing vowels are
  // interpolated (barycentric coordinates in the isolated-vowel space). Language data: the
  // paper's French /a i u y/ by default; any vowel of the inventory with an isolated reference.
  std::vector<std::string> anchor_vowels = {"a", "i", "u", "y"};
  // Apply the reference set's synthesis settings (ReferenceSet::synthesis: the Eq. 2 paradigmatic
  // scale of each parameter chosen by cross-validation in training) on top of the weights above.
  bool use_reference_set_settings = true;
  // Pauses at least this long (s) are phrase boundaries; shorter ones are neutral (>= 0).
  double phrase_pause_s = 0.15;
  // The speaker's rest posture at phrase-boundary pauses, mm, per parameter, used when the
  // reference set holds no statistics of the pause symbol "_"; NaN: unknown (then the parameter's
  // mean posture over the phonemes). MeasureRestPosture() measures it on training items.
  static constexpr double kUnknownMm = std::numeric_limits<double>::quiet_NaN();
  std::array<double, kNumLabialParams> rest_mm = {kUnknownMm, kUnknownMm, kUnknownMm, kUnknownMm};
  // Rate of a sigmoid built from statistics when no reference can be completed, 1/s (> 0), when
  // the reference set holds no recorded reference of the same kind to take the speaker's typical
  // rate and t0 from (medians over the parameter's references with the same number of neutral
  // phonemes inside and the same kinds of ends, vowel, consonant or pause, or, with fewer than 3
  // of those, whether it leaves rest, returns to it or neither).
  double fallback_rate_per_s = 40.0;
  // Cross-fade at the junction of two sigmoids on a phoneme, as a fraction of half the phoneme's
  // duration on either side of its centre (0: the sigmoids switch at the centre; in [0, 2]). The
  // reference set's synthesis settings may choose it per parameter (cross-validation).
  double junction_blend = 1.0;
  // The weight of the incoming sigmoid at the phoneme node of a junction, in [0, 1]: 0.5 centres
  // the cross-fade on the node (both sigmoids alike there); more moves it later, into the
  // outgoing sigmoid's window (1: the incoming sigmoid rules up to the node). The reference set's
  // synthesis settings may choose it per parameter (cross-validation).
  double junction_incoming_weight = 0.5;
  // How far the two sigmoids of a junction are re-levelled to meet on the phoneme node, in
  // [0, 1]: 0 leaves each as adapted (the cross-fade alone bridges what the amplitude adaptation
  // leaves of the jump); 1 moves the incoming one's end and the outgoing one's start to one node
  // value, junction_incoming_weight x the incoming end + the rest x the outgoing start, each
  // sigmoid keeping its far end and its shape (the move is spread by the sigmoid's own progress
  // across its window). Never at a pause. The reference set's synthesis settings may choose it
  // per parameter (cross-validation).
  double junction_relevel = 0.0;
  // Spline knot spacing, s (> 0): the concatenated sigmoids are sampled at this spacing and a
  // shape-preserving cubic (Fritsch-Carlson PCHIP) interpolates them, so the output never
  // overshoots (LA never goes below a closure) and every frame depends only on nearby knots.
  double knot_spacing_s = 0.01;
  // Lip contact as a physical limit: every output frame's LA at least the speaker's closure
  // (ReferenceSet::closure). false: the virtual trajectory, whose LA may pass the closure (the
  // sigmoids into a closure aim beyond contact); auto's blends of several models are stopped at
  // contact once combined (synthesis/model_choice.h).
  bool stop_at_lip_contact = true;
  bool Check() const;
  // Every option as "name" -> value text (exact doubles): what a result's stamp records, so that
  // a change to any of them is seen.
  std::map<std::string, std::string> ToMap() const;
};

// The shape of the junction where two sigmoids meet on a phoneme (SynthesisOptions::
// junction_incoming_weight, ::junction_blend, ::junction_relevel).
struct JunctionShape {
  double incoming_weight = 0.5;
  double blend = 1.0;
  double relevel = 0.0;
};

// How a transition's sigmoid was obtained.
enum class SigmoidSource {
  kRecorded,           // its key is in the reference set
  kVowelCompletion,    // missing vowel(s): barycentric combination of anchor-vowel units
  kClusterCompletion,  // missing cluster: overlap of the V1 Ck V2 units (maybe vowel-completed)
  kVowelToVowel,       // only the constraining ends' transition V1 V2 was recorded
  kFallback,           // nothing to complete from: phoneme statistics
};
const char* SigmoidSourceName(SigmoidSource source);

// One relevant transition of one parameter, as synthesised.
struct TransitionProvenance {
  LabialParam param = LabialParam::kLA;
  std::size_t first_phone = 0;  // indices into the input PhoneSequence::phones
  std::size_t last_phone = 0;
  std::string key;  // "PR:i k y"
  SigmoidSource source = SigmoidSource::kRecorded;
  // The keys combined and their weights ("0.62 LA:a p + 0.38 LA:i p"), or the fallback's reason.
  std::string detail;
  double t_min_s = 0.0, t_max_s = 0.0;  // the window the sigmoid rules (output clock)
  Sigmoid sigmoid;                      // after temporal adaptation and hyperarticulation
  double shift_mm = 0.0;                // amplitude adaptation
};

// A unit of the segmentation: a vowel-to-vowel stretch (V C* V) or the leading C* V / trailing
// V C* of a phrase; consecutive units overlap on their vowels.
struct SynthesisUnit {
  std::size_t first_phone = 0;
  std::size_t last_phone = 0;
  std::string phonemes;  // "a p R i"
  std::string kind;      // "CV", "VCV", "VCCV", "VCCCV", "VV", "VC", ...
};

struct SynthesisResult {
  ParamTracks tracks;  // at SynthesisOptions::rate_hz over the whole sequence (output clock)
  std::vector<SynthesisUnit> units;
  std::vector<TransitionProvenance> transitions;
  // LA's lip contacts (ApplyLipContact's rule, on the output clock) and the closure they hold;
  // none without a measured contact or with SynthesisOptions::stop_at_lip_contact off.
  std::vector<ContactHold> contacts;
  double closure_mm = std::numeric_limits<double>::quiet_NaN();
  // Eq. 2 before and after the adaptation, summed over the parameters.
  double adaptation_initial_cost = 0.0;
  double adaptation_final_cost = 0.0;
  // Transitions per source, and the fallbacks in words (one line each) for the command line.
  std::map<SigmoidSource, std::size_t> source_counts;
  std::vector<std::string> fallbacks;
  std::string BriefReport() const;
};

// A resolved reference: what the completion produced for one key.
struct ResolvedSigmoid {
  ReferenceSigmoid reference;  // key = the requested key
  SigmoidSource source = SigmoidSource::kRecorded;
  std::string detail;
};

// Barycentric coordinates of a vowel among anchor vowels in the isolated-vowel parameter space:
// weights w >= 0, sum 1, minimising sum_p ((sum_k w_k X_kp - x_p) / range_p)^2 over the
// parameters available in every vector (each scaled by the parameter's range so that millimetres
// of different parameters weigh alike). The simplex constraint keeps the interpolation convex
// (no extrapolated sigmoid); the minimiser is exact (active-set enumeration over the at most
// 2^k - 1 supports). Returns an empty vector when no anchor is given.
std::vector<double> BarycentricWeights(
    const std::array<double, kNumLabialParams>& vowel,
    const std::vector<std::array<double, kNumLabialParams>>& anchors,
    const std::array<double, kNumLabialParams>& scale);

// The speaker's rest posture: per parameter, the median over the pauses of `items` at least
// `min_pause_s` long of the mean value over the middle fifth of the pause; NaN where no such pause
// has a finite value.
std::array<double, kNumLabialParams> MeasureRestPosture(const std::vector<TrainingItem>& items,
                                                        double min_pause_s);

// Not copyable state-free engine; the reference set and the inventory are NOT owned and must
// outlive the synthesizer. Thread-safe: Synthesize is const and keeps no state.
class Synthesizer {
 public:
  // Throws UsageError when the options fail Check().
  Synthesizer(const ReferenceSet& reference_set, const Inventory& inventory,
              SynthesisOptions options = {});

  const SynthesisOptions& options() const { return options_; }
  const ReferenceSet& reference_set() const { return refset_; }
  // How far into a phrase-boundary pause its transitions reach (PauseAnchor), s: the reference
  // set's training option pause_reach_s (the default for sets trained without it).
  double pause_reach_s() const { return pause_reach_s_; }

  // The whole trajectory of `phones` (sorted, non-overlapping; pauses allowed). Throws DataError
  // for a phone sequence with no phoneme, unsorted times, or a symbol that is not in the
  // inventory (naming the phone index).
  SynthesisResult Synthesize(const PhoneSequence& phones) const;

  // As Synthesize, but the output grid starts at `grid_start_s` and has `num_frames` frames (used
  // by the incremental synthesizer so that its frames coincide with the offline ones, and by the
  // evaluation on measured grids). Grid time before the first phone or after the last is silence:
  // a pause there (a phrase boundary when it is long enough).
  SynthesisResult SynthesizeOnGrid(const PhoneSequence& phones, double grid_start_s,
                                   std::size_t num_frames) const;

  // Frames first_frame .. first_frame + num_frames - 1 of SynthesizeOnGrid(phones, grid_start_s,
  // first_frame + num_frames), the same values bit for bit (tracks.start_s: the first one's
  // time), with the spline's knots evaluated around them only: the cost of the frames asked for,
  // not of the grid before them (the live stream, synthesis/incremental.h).
  SynthesisResult SynthesizeGridFrames(const PhoneSequence& phones, double grid_start_s,
                                       std::size_t first_frame, std::size_t num_frames) const;

  // SynthesizeOnGrid's tracks under each of `junctions` in place of the junction's shape
  // (SynthesisOptions::junction_incoming_weight, ::junction_blend and ::junction_relevel, and
  // the reference set's choices), one per shape, each equal to what a synthesizer with that
  // shape gives: the junction acts after the amplitude adaptation, so the transitions and their
  // adaptation are computed once (the model selection's candidates, synthesis/model_selection.h).
  std::vector<ParamTracks> SynthesizeJunctionVariants(
      const PhoneSequence& phones, double grid_start_s, std::size_t num_frames,
      const std::vector<JunctionShape>& junctions) const;

  // The sigmoid of one key: retrieved, completed, or from statistics (step 3 above).
  ResolvedSigmoid Resolve(const ReferenceKey& key) const;

  // The overlapping units of a sequence (step 1).
  std::vector<SynthesisUnit> Segment(const PhoneSequence& phones) const;

 private:
  // The phones on the output clock (speech rate applied, silence added where the grid reaches
  // beyond them); `lead` silence phones stand before the input's first phone.
  struct Timeline {
    std::vector<Phone> phones;
    std::size_t lead = 0;
    std::size_t num_input = 0;
    // Index of an input phone from an index into `phones` (added silences map to a neighbour).
    std::size_t InputIndex(std::size_t k) const;
  };
  // One transition's sigmoid as placed in the sentence, ruling [t_min, t_max), with its values
  // at the window's ends as Eq. 2 sees them and its amplitude shift.
  struct Piece {
    Sigmoid sig;
    double t_min = 0.0, t_max = 0.0;
    // The window as the re-levelling's progress spans it: [t_min, t_max], but from or to a
    // pause's edge rather than its anchor (which moves when the next phone arrives); and the
    // sigmoid's logistic at either end.
    double progress_from = 0.0, progress_to = 0.0;
    double logistic_from = 0.0, logistic_to = 1.0;
    double start_value = 0.0, end_value = 0.0;
    double shift = 0.0;
  };
  // The steps of SynthesizeOnGrid, in order.
  void CheckPhones(const std::vector<Phone>& phones) const;
  Timeline MakeTimeline(const PhoneSequence& input, double grid_start_s, double grid_end_s) const;
  // Junction shapes whose tracks are wanted beside the synthesis (SynthesizeJunctionVariants).
  struct Variants {
    const std::vector<JunctionShape>& junctions;
    std::vector<ParamTracks>& tracks;  // one per shape, sized and shaped as the result's
  };
  SynthesisResult SynthesizeFrames(const PhoneSequence& phones, double grid_start_s,
                                   std::size_t first_frame, std::size_t num_frames,
                                   Variants* variants) const;
  void SynthesizeParam(LabialParam param, const Timeline& timeline, const ContactBounds& contacts,
                       double grid_start_s, std::size_t first_frame, std::size_t num_frames,
                       SynthesisResult* result, Variants* variants) const;
  std::vector<std::size_t> TransitionNodes(const std::vector<Phone>& phones,
                                           LabialParam param) const;
  AmplitudeNode MakeAmplitudeNode(const Phone& phone, LabialParam param, double paradigmatic,
                                  bool context_targets) const;
  Piece MakePiece(const Timeline& timeline, std::size_t a, std::size_t b, LabialParam param,
                  SynthesisResult* result) const;
  std::vector<double> JunctionBlends(const std::vector<Piece>& pieces,
                                     const std::vector<Phone>& phones,
                                     const std::vector<std::size_t>& nodes, double blend) const;
  // A value moved away from the parameter's neutral value by the hyperarticulation factor, within
  // the speaker's range.
  double Hyper(LabialParam param, double value_mm) const;

  bool IsVowel(const std::string& symbol) const;
  bool Constrains(const Phone& phone, LabialParam param) const;
  bool Lookup(const ReferenceKey& key, ReferenceSigmoid* out) const;
  bool ResolveVowels(const ReferenceKey& key, ReferenceSigmoid* out, std::string* detail) const;
  double RestValue(LabialParam param) const;
  double PhonemeValue(const std::string& symbol, LabialParam param) const;
  double NeutralValue(LabialParam param) const;
  const std::vector<double>* AnchorWeights(const std::string& vowel) const;

  const ReferenceSet& refset_;
  const Inventory& inventory_;
  SynthesisOptions options_;
  std::vector<std::string> anchors_;  // anchor vowels that have an isolated reference
  std::map<std::string, std::vector<double>> anchor_weights_;  // per non-anchor vowel
  std::array<double, kNumLabialParams> neutral_{};
  std::array<double, kNumLabialParams> rest_{};
  double pause_reach_s_ = 0.5;  // the reference set's training option (PauseAnchor)
  // The set's LA references are virtual movements stopped at lip contact (its training option
  // lip_contact): a closure's Eq. 2 target is then a limit.
  bool virtual_closures_ = false;
  // A fallback sigmoid's rate and t0, learnt from the set's recorded references per parameter and
  // kind of transition (FallbackBucket).
  struct FallbackShape {
    double c_per_s = 40.0;
    RelativeT0 t0{0.5, 0.0, 1.0};
    std::size_t count = 0;  // the recorded references it is the medians of
    bool timed = false;     // t0's fraction is the median of recorded references with a gap
  };
  // Two kinds of every key, {coarse, fine}: coarse 0..8, 0, 1 or >= 2 neutral phonemes inside,
  // + 3 from a pause, + 6 to a pause (the speaker leaves rest and returns to it at different
  // points of the gap); fine 9..35, the number inside and each end a vowel, a consonant or a
  // pause (a movement into a consonant's constraint is done by its onset, one into a vowel's
  // may run into the vowel).
  std::array<int, 2> FallbackBuckets(const ReferenceKey& key) const;
  static constexpr int kFallbackBuckets = 9 + 27;
  // The shape of key's fine kind, or of its coarse kind where the set has fewer than
  // kMinKindReferences references of the fine one (a median of one or two is one recording's
  // timing).
  static constexpr std::size_t kMinKindReferences = 3;
  const FallbackShape& Typical(const ReferenceKey& key) const;
  std::array<std::array<FallbackShape, kFallbackBuckets>, kNumLabialParams> fallback_{};
};

// The phones with their times scaled about the first phone's start by 1 / speech_rate (as the
// paper's synthesizer does), for the models that take times as given.
PhoneSequence ScalePhones(const PhoneSequence& phones, double speech_rate);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_SYNTHESIZER_H_
