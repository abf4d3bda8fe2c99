#ifndef LABIAL_SIMULATOR_SPEAKER_H_
#define LABIAL_SIMULATOR_SPEAKER_H_

#include <array>
#include <filesystem>
#include <string>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"

namespace labial::sim {

// What the articulation model needs to know of a phone: its articulatory class, taken from the
// phoneme inventory's features (never from its symbol), so that any language's inventory works.
struct PhoneClass {
  enum class Kind { kSilence, kVowel, kConsonant };
  // Vowel height, close to open (the IPA's seven heights).
  enum class Height { kClose, kNearClose, kCloseMid, kMid, kOpenMid, kNearOpen, kOpen };
  enum class Backness { kFront, kCentral, kBack };
  enum class Place {
    kBilabial,
    kLabiodental,
    kDental,
    kAlveolar,
    kPostalveolar,
    kPalatal,
    kVelar,
    kUvular,
    kGlottal,
    kLabialVelar,    // /w/: lips rounded, back tongue
    kLabialPalatal,  // /H/ (French "huit"): lips rounded, front tongue
  };

  Kind kind = Kind::kSilence;
  // Vowels.
  Height height = Height::kMid;
  Backness backness = Backness::kCentral;
  bool rounded = false;
  bool nasal = false;
  // Consonants.
  Place place = Place::kAlveolar;
  bool fricative = false;    // fricatives and affricates
  bool approximant = false;  // approximants, laterals, trills, taps
  bool semivowel = false;

  // From the inventory's features (class, place, manner, height, backness, rounding, nasality).
  static PhoneClass FromPhoneme(const Phoneme& phoneme);
  static PhoneClass Silence() { return PhoneClass(); }
};

// Anticipation strategy of a speaker (the paper's Figure 1; Abry & Lallouache's MEM): when the
// gesture towards a phone's target starts, relative to the segment, across phones that are neutral
// for the parameter.
enum class Strategy {
  kTimeLocked,    // a constant interval before the segment's acoustic onset, fast movement
  kLookAhead,     // as soon as the previous constraining phone ends, slow movement spread over
                  // the neutral interval
  kExpansionist,  // at least a minimum interval before the onset, lengthened with the neutral
                  // interval but never shortened
};
const char* StrategyName(Strategy strategy);  // "time_locked", "look_ahead", "expansionist"
// Parses a strategy name; false when unknown.
bool ParseStrategy(const std::string& name, Strategy* strategy);

// The articulatory model that turns a speaker's timed phones into trajectories (simulator/
// README.md): structurally different speakers for the same targets, timing and face.
enum class SpeakerModel {
  kTargetApproximation,  // "ta": critically damped movements from one constraining phone's
                         // target to the next (simulator/articulation.h)
  kOhman,     // "ohman": Öhman's numerical model, consonant gestures superimposed on a vowel-to-
              // vowel movement through a coarticulation function (simulator/ohman.h)
  kGestural,  // "gestural": a gestural score in the manner of task dynamics, blended critically
              // damped tract-variable gestures on a jaw/lips structure (simulator/gestural.h)
};
const char* SpeakerModelName(SpeakerModel model);  // "ta", "ohman", "gestural"
bool ParseSpeakerModel(const std::string& name, SpeakerModel* model);

// Öhman's model (Öhman 1966, 1967), per parameter: s = v + k(t) w_c (c - v), the vowel-to-vowel
// movement v, the consonant target c, its time function k and its coarticulation function w_c;
// the commanded s is then damped by a critically damped second-order system.
struct OhmanParams {
  // w_c for the parameters a consonant constrains (0 for those it leaves free).
  std::array<double, kNumLabialParams> coarticulation = {1.0, 0.85, 0.8, 0.6};
  double consonant_rise_s = 0.07;  // k(t) rises from 0 to 1 over this before the consonant
  double consonant_fall_s = 0.06;  // and falls back to 0 over this after it
  std::array<double, kNumLabialParams> damping_per_s = {60, 30, 32, 36};  // natural frequency
};

// The gestural-score speaker (Saltzman & Munhall 1989; Browman & Goldstein 1992).
struct GesturalParams {
  double vowel_strength = 1.0;      // blending strength of vowel gestures
  double consonant_strength = 8.0;  // and of consonant constrictions (stronger)
  double activation_ramp_s = 0.03;  // activation rises and falls linearly over this
  double release_s = 0.03;          // a gesture stays active this long after its segment
  double consonant_lead_s = 0.06;   // consonant gestures activate this long before the segment
  double neutral_stiffness_per_s = 12.0;  // the neutral attractor (no active gesture)
  double jaw_lip_ratio = 0.7;  // lip aperture opened per mm of jaw opening (lower lip on the jaw)
  double jaw_weight = 3.0;     // articulator weight of the jaw against the lips' 1 (heavier)
  double contact_stiffness_per_s = 400.0;  // lip tissue at contact: stops the virtual closure
};

// What one phone asks of one labial parameter.
struct ParamTarget {
  bool constrains = false;  // false: the phone is neutral for the parameter
  double value_mm = 0.0;    // the target (for LA: a value below closure_mm is a virtual target)
  double stiffness_per_s = 0.0;  // natural frequency omega of the critically damped system
};
using PhoneTargets = std::array<ParamTarget, kNumLabialParams>;  // LabialParam order

// A synthetic speaker: targets per phone class, dynamics, anticipation strategy, variability and
// face. Loaded from a YAML file in data/speakers/ (see spk_lookahead.yaml for every key).
struct Speaker {
  std::string id = "spk";
  std::string language = "fr";
  std::string source;  // the YAML text it was loaded from (copied into the corpus)

  SpeakerModel model = SpeakerModel::kTargetApproximation;
  OhmanParams ohman;
  GesturalParams gestural;

  Strategy strategy = Strategy::kLookAhead;
  double lead_s = 0.08;         // time-locked / expansionist minimum: onset before the segment
  double expansion = 0.8;       // expansionist: lead = max(lead_s, expansion * neutral interval)
  double look_ahead_s = 0.02;   // look-ahead: onset this long before the previous phone's end
  double reach_fraction = 0.5;  // look-ahead/expansionist: ~98 % of the way at this fraction
                                // of the segment
  double min_stiffness_per_s = 8.0;  // slowest adapted movement

  double closure_mm = 4.0;  // LA at full lip contact (marker centres on the two lips)
  std::array<double, kNumLabialParams> rest_mm = {5.0, 0.0, 0.0, 1.5};  // silence posture

  // Vowel targets by height (close .. open, seven values each).
  std::array<double, 7> vowel_la_mm = {7, 8, 10, 12, 14, 17, 20};
  std::array<double, 7> vowel_ja_mm = {3, 4, 5.5, 6.5, 8, 10, 12};
  std::array<double, 7> rounded_pr_mm = {9, 8.5, 7.5, 7, 6, 5, 4};
  std::array<double, 7> spread_st_mm = {7, 6.5, 5, 4, 3, 2, 1.5};  // front unrounded
  double unrounded_pr_mm = -1.0;
  double rounded_st_mm = 0.0;  // before the ST-PR coupling
  double back_unrounded_st_mm = 1.0;
  double rounded_la_scale = 0.75;  // rounded vowels are narrower
  double nasal_la_scale = 0.9;

  double bilabial_overshoot_mm = 3.0;  // virtual target below contact: closure is always reached
  double labiodental_la_mm = 6.0;
  double consonant_ja_mm = 2.5;     // jaw for non-velar obstruents
  double postalveolar_pr_mm = 5.0;  // /S Z/ protrude

  std::array<double, kNumLabialParams> stiffness_per_s = {35, 24, 26, 30};  // vowels
  double bilabial_stiffness_per_s = 75;
  double labiodental_stiffness_per_s = 60;
  double consonant_stiffness_per_s = 40;
  double silence_stiffness_per_s = 14;

  double st_per_pr = 0.5;  // stretching falls this much per mm of protrusion

  std::array<double, kNumLabialParams> target_sd_mm = {0.5, 0.35, 0.35, 0.4};
  double onset_sd_s = 0.008;
  double stiffness_sd = 0.08;  // relative
  double rate_min = 0.88;      // per-item speech-rate factor range (durations divided by it)
  double rate_max = 1.12;
  double duration_jitter = 0.12;  // relative sd of each phone's duration

  // Face.
  double mouth_width_mm = 50.0;
  double face_scale = 1.0;
  double head_rotation_deg = 1.0;    // rms of natural head rotation
  double head_translation_mm = 1.5;  // rms of natural head translation

  // The targets of a phone of this class.
  PhoneTargets Targets(const PhoneClass& phone) const;
  // Moves the LA scale so that the lip markers are `closure_mm` apart at lip contact (0: inner
  // lip markers that meet; ~10: painted outer-lip markers), keeping every lip gap as it was:
  // closure_mm, the rest LA, the vowels' LA and the labiodental LA all move by the difference.
  void SetMarkerDistanceAtClosure(double closure_mm);
  // Throws DataError when a value is out of range (negative stiffness, ...).
  void Validate(const std::string& file) const;
};

// Reads a speaker YAML file; throws DataError naming the file and the key when it is malformed.
// Keys missing from the file keep the defaults above.
Speaker LoadSpeaker(const std::filesystem::path& path);
Speaker ParseSpeaker(const std::string& yaml_text, const std::string& file_for_errors);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_SPEAKER_H_
