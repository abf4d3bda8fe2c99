#ifndef LABIAL_CORE_PHONETICS_INVENTORY_H_
#define LABIAL_CORE_PHONETICS_INVENTORY_H_

// Phoneme inventories (one data file per language, data/phonetics/<lang>.yaml), their
// articulatory features, the phonetic PRIOR of which labial parameters each phoneme constrains
// (training/training.h: "relevant transitions"), and timed phone sequences mapped onto an
// inventory.
//
// Select phonemes by features, never by hard-coded symbols:
//   const Inventory fr = Inventory::Load("fr");
//   auto bilabials = fr.Select(FeatureQuery::Parse("place=bilabial"));          // p b m
//   auto rounded = fr.Select(FeatureQuery::Parse("class=vowel rounding=rounded"));
//   auto open = fr.Select(FeatureQuery::Parse("class=vowel height=open,near_open,open_mid"));
//   auto pr_constrainers = fr.Select(FeatureQuery().Constraining(LabialParam::kPR));
//   if (fr.Get("y").Constrains(LabialParam::kPR)) ...
//
// Canonical symbols are those of the inventory file: French and German use SAMPA ("a", "E", "o~",
// "S", "H"), English uses ARPAbet without stress ("AA", "IY", "DH").

#include <array>
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "core/annotation/annotation.h"
#include "core/phonetics/symbol_map.h"
#include "core/tracks.h"

namespace labial {

enum class PhonemeClass { kVowel, kSemivowel, kConsonant };

enum class Place {
  kNone,  // vowels
  kBilabial,
  kLabiodental,
  kDental,
  kAlveolar,
  kPostalveolar,
  kRetroflex,
  kPalatal,
  kLabiopalatal,  // French /H/
  kLabiovelar,    // /w/
  kVelar,
  kUvular,
  kGlottal,
};

enum class Manner {
  kNone,  // vowels
  kPlosive,
  kNasal,
  kFricative,
  kAffricate,
  kApproximant,  // semivowels and /r/-like approximants
  kLateral,
  kTrill,
  kTap,
};

enum class Voicing { kVoiceless, kVoiced };

enum class Height {
  kNone,  // consonants
  kClose,
  kNearClose,
  kCloseMid,
  kMid,
  kOpenMid,
  kNearOpen,
  kOpen,
};

enum class Backness { kNone, kFront, kCentral, kBack };

// Lip rounding. Consonants are kRounded when they carry lip rounding (French /S Z/, /w H/),
// kNone when lip posture is not part of them.
enum class Rounding { kNone, kUnrounded, kRounded };

// Where a constraining phoneme drives a parameter, as a hint for simulators and initial guesses;
// values are learnt from the speaker's data.
enum class TargetHint {
  kNone,    // constrains without a direction
  kClosed,  // LA: bilabial closure (aperture 0)
  kLow,     // e.g. LA of /f v/, PR of spread vowels, ST of rounded vowels, JA of close vowels
  kMid,
  kHigh,  // e.g. PR of rounded vowels and /S Z/, ST of spread vowels, JA of open vowels
};

struct ParamPrior {
  bool constrains = false;  // false: neutral for this parameter (coarticulated from neighbours)
  TargetHint target = TargetHint::kNone;
};

struct Phoneme {
  std::string symbol;  // canonical, unique in its inventory
  std::string ipa;     // for display and the IPA symbol map
  PhonemeClass phoneme_class = PhonemeClass::kConsonant;
  Place place = Place::kNone;
  Manner manner = Manner::kNone;
  Voicing voicing = Voicing::kVoiced;
  Height height = Height::kNone;
  Backness backness = Backness::kNone;
  Rounding rounding = Rounding::kNone;
  bool nasal = false;  // nasal consonants and nasal vowels
  // Typical duration in connected speech, s (a hint for simulators; 0 when unknown).
  double typical_duration_s = 0.0;
  // The phonetic prior, indexed by LabialParam (kLA, kPR, kST, kJA).
  std::array<ParamPrior, kNumLabialParams> prior{};

  bool is_vowel() const { return phoneme_class == PhonemeClass::kVowel; }
  bool is_semivowel() const { return phoneme_class == PhonemeClass::kSemivowel; }
  bool is_consonant() const { return phoneme_class == PhonemeClass::kConsonant; }
  bool Constrains(LabialParam param) const { return prior[static_cast<int>(param)].constrains; }
  TargetHint Target(LabialParam param) const { return prior[static_cast<int>(param)].target; }
};

// A conjunction of feature conditions; each set field accepts any of its values. An empty query
// selects every phoneme.
struct FeatureQuery {
  std::set<PhonemeClass> classes;
  std::set<Place> places;
  std::set<Manner> manners;
  std::set<Voicing> voicings;
  std::set<Height> heights;
  std::set<Backness> backnesses;
  std::set<Rounding> roundings;
  std::optional<bool> nasal;
  std::set<LabialParam> constraining;  // the phoneme constrains all of these parameters
  std::set<LabialParam> neutral;       // and none of these

  FeatureQuery& Class(PhonemeClass c) { return classes.insert(c), *this; }
  FeatureQuery& At(Place p) { return places.insert(p), *this; }
  FeatureQuery& With(Manner m) { return manners.insert(m), *this; }
  FeatureQuery& With(Voicing v) { return voicings.insert(v), *this; }
  FeatureQuery& With(Height h) { return heights.insert(h), *this; }
  FeatureQuery& With(Backness b) { return backnesses.insert(b), *this; }
  FeatureQuery& With(Rounding r) { return roundings.insert(r), *this; }
  FeatureQuery& Nasal(bool value) { return nasal = value, *this; }
  FeatureQuery& Constraining(LabialParam p) { return constraining.insert(p), *this; }
  FeatureQuery& Neutral(LabialParam p) { return neutral.insert(p), *this; }

  bool Matches(const Phoneme& phoneme) const;

  // "key=value[,value...] key=value ..." with keys class, place, manner, voicing, height,
  // backness, rounding, nasal (true/false), constrains (LA,PR,ST,JA), neutral (LA,...), and the
  // enum names in lower case with underscores ("bilabial", "open_mid", "labiodental"). Throws
  // DataError naming the unknown key or value (and the valid ones).
  static FeatureQuery Parse(std::string_view text);
};

// Names used in inventory files and FeatureQuery::Parse: "vowel", "bilabial", "open_mid", ...
const char* FeatureName(PhonemeClass value);
const char* FeatureName(Place value);
const char* FeatureName(Manner value);
const char* FeatureName(Voicing value);
const char* FeatureName(Height value);
const char* FeatureName(Backness value);
const char* FeatureName(Rounding value);
const char* FeatureName(TargetHint value);

class Inventory {
 public:
  Inventory() = default;

  // data/phonetics/<language>.yaml (DataFile()). Throws DataError for an unknown language (listing
  // those available) or a malformed file (naming the line).
  static Inventory Load(std::string_view language);
  static Inventory LoadFile(const std::filesystem::path& path);
  // The languages that have an inventory file ("de", "en", "fr").
  static std::vector<std::string> AvailableLanguages();

  const std::string& language() const { return language_; }
  const std::string& name() const { return name_; }
  const std::vector<Phoneme>& phonemes() const { return phonemes_; }
  std::size_t size() const { return phonemes_.size(); }

  // The phoneme of a canonical symbol, or nullptr. References stay valid as long as the inventory.
  const Phoneme* Find(std::string_view symbol) const;
  // As Find, but throws DataError (naming the inventory file) when the symbol is absent.
  const Phoneme& Get(std::string_view symbol) const;
  // Index of the phoneme in phonemes(), or -1.
  int Index(std::string_view symbol) const;

  std::vector<const Phoneme*> Select(const FeatureQuery& query) const;
  std::vector<std::string> SelectSymbols(const FeatureQuery& query) const;

  // Adds a phoneme (for tests and programmatic inventories); throws DataError on a duplicate.
  void Add(Phoneme phoneme);

  // Throws DataError when a target of `map` is not in this inventory (naming the symbol).
  void CheckMap(const SymbolMap& map, const std::filesystem::path& map_file) const;

 private:
  std::string language_;
  std::string name_;
  std::filesystem::path file_;
  std::vector<Phoneme> phonemes_;
  std::map<std::string, int, std::less<>> index_;
};

// One timed phone of a sequence mapped onto an inventory.
struct Phone {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string symbol;  // canonical symbol, or kPauseSymbol for pauses
  bool pause = false;
  std::string label;  // the original annotation label (empty for unlabelled pauses)
  double duration_s() const { return end_s - start_s; }
};

struct PhoneSequence {
  std::string language;
  std::vector<Phone> phones;

  std::size_t num_phonemes() const;  // phones that are not pauses
  // The phones' canonical symbols as an interval tier (pauses as empty labels).
  Tier ToTier(std::string name = "phones") const;
  // Space-separated canonical symbols, pauses included as "_".
  std::string SymbolString() const;
};

// What mapping a tier found. `unmapped` counts each unknown label, `unmapped_first_line` gives the
// source line of its first occurrence (0 when the tier has no line information).
struct MapReport {
  std::size_t num_intervals = 0;
  std::size_t num_phonemes = 0;
  std::size_t num_pauses = 0;
  std::map<std::string, std::size_t> unmapped;
  std::map<std::string, std::size_t> unmapped_first_line;
  bool ok() const { return unmapped.empty(); }
};

// Maps every interval of `tier` through `map` onto `inventory`; empty labels are pauses, and a
// label that is already a canonical symbol maps to itself. Adjacent pauses are kept separate.
// Without a report, the first unknown label throws DataError naming tier.source_file, the line of
// the interval (or "interval N of tier NAME") and the symbol. With a report, unknown labels are
// counted there and dropped from the sequence instead.
PhoneSequence MapTier(const Tier& tier, const Inventory& inventory, const SymbolMap& map,
                      MapReport* report = nullptr);

}  // namespace labial

#endif  // LABIAL_CORE_PHONETICS_INVENTORY_H_
