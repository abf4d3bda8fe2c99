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
  // Throws DataError when a value is out of range (negative stiffness, ...).
  void Validate(const std::string& file) const;
};

// Reads a speaker YAML file; throws DataError naming the file and the key when it is malformed.
// Keys missing from the file keep the defaults above.
Speaker LoadSpeaker(const std::filesystem::path& path);
Speaker ParseSpeaker(const std::string& yaml_text, const std::string& file_for_errors);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_SPEAKER_H_
