#include "core/phonetics/inventory.h"

#include <algorithm>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/data_dir.h"
#include "core/error.h"

namespace labial {
namespace {

template <typename E>
struct EnumName {
  E value;
  const char* name;
};

constexpr EnumName<PhonemeClass> kClassNames[] = {{PhonemeClass::kVowel, "vowel"},
                                                  {PhonemeClass::kSemivowel, "semivowel"},
                                                  {PhonemeClass::kConsonant, "consonant"}};
constexpr EnumName<Place> kPlaceNames[] = {
    {Place::kNone, "none"},
    {Place::kBilabial, "bilabial"},
    {Place::kLabiodental, "labiodental"},
    {Place::kDental, "dental"},
    {Place::kAlveolar, "alveolar"},
    {Place::kPostalveolar, "postalveolar"},
    {Place::kRetroflex, "retroflex"},
    {Place::kPalatal, "palatal"},
    {Place::kLabiopalatal, "labiopalatal"},
    {Place::kLabiovelar, "labiovelar"},
    {Place::kVelar, "velar"},
    {Place::kUvular, "uvular"},
    {Place::kGlottal, "glottal"},
};
constexpr EnumName<Manner> kMannerNames[] = {
    {Manner::kNone, "none"},
    {Manner::kPlosive, "plosive"},
    {Manner::kNasal, "nasal"},
    {Manner::kFricative, "fricative"},
    {Manner::kAffricate, "affricate"},
    {Manner::kApproximant, "approximant"},
    {Manner::kLateral, "lateral"},
    {Manner::kTrill, "trill"},
    {Manner::kTap, "tap"},
};
constexpr EnumName<Voicing> kVoicingNames[] = {{Voicing::kVoiceless, "voiceless"},
                                               {Voicing::kVoiced, "voiced"}};
constexpr EnumName<Height> kHeightNames[] = {
    {Height::kNone, "none"},          {Height::kClose, "close"}, {Height::kNearClose, "near_close"},
    {Height::kCloseMid, "close_mid"}, {Height::kMid, "mid"},     {Height::kOpenMid, "open_mid"},
    {Height::kNearOpen, "near_open"}, {Height::kOpen, "open"},
};
constexpr EnumName<Backness> kBacknessNames[] = {{Backness::kNone, "none"},
                                                 {Backness::kFront, "front"},
                                                 {Backness::kCentral, "central"},
                                                 {Backness::kBack, "back"}};
constexpr EnumName<Rounding> kRoundingNames[] = {{Rounding::kNone, "none"},
                                                 {Rounding::kUnrounded, "unrounded"},
                                                 {Rounding::kRounded, "rounded"}};
constexpr EnumName<TargetHint> kTargetNames[] = {{TargetHint::kNone, "any"},
                                                 {TargetHint::kClosed, "closed"},
                                                 {TargetHint::kLow, "low"},
                                                 {TargetHint::kMid, "mid"},
                                                 {TargetHint::kHigh, "high"}};

template <typename E, std::size_t N>
const char* NameOf(const EnumName<E> (&table)[N], E value) {
  for (const auto& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

template <typename E, std::size_t N>
std::string ValidNames(const EnumName<E> (&table)[N]) {
  std::string names;
  for (const auto& entry : table) {
    if (!names.empty()) names += ", ";
    names += entry.name;
  }
  return names;
}

template <typename E, std::size_t N>
bool ParseName(const EnumName<E> (&table)[N], std::string_view name, E* value) {
  for (const auto& entry : table) {
    if (name == entry.name) {
      *value = entry.value;
      return true;
    }
  }
  return false;
}

std::string Place_(const YAML::Node& node) { return LinePlace(node.Mark().line + 1); }

template <typename E, std::size_t N>
E ParseField(const YAML::Node& phoneme, const char* key, const EnumName<E> (&table)[N], E fallback,
             const std::filesystem::path& file) {
  const YAML::Node node = phoneme[key];
  if (!node) return fallback;
  const std::string text = node.as<std::string>();
  E value = fallback;
  if (!ParseName(table, text, &value)) {
    throw DataError(file, Place_(node),
                    fmt::format("{} '{}': expected one of {}", key, text, ValidNames(table)));
  }
  return value;
}

std::vector<std::string_view> SplitOn(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find(separator, start);
    const auto part =
        text.substr(start, end == std::string_view::npos ? text.size() - start : end - start);
    if (!part.empty()) parts.push_back(part);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return parts;
}

template <typename E, std::size_t N>
void ParseQueryValues(const EnumName<E> (&table)[N], std::string_view key, std::string_view values,
                      std::set<E>* out) {
  for (const auto value : SplitOn(values, ',')) {
    E parsed{};
    if (!ParseName(table, value, &parsed)) {
      throw DataError(
          fmt::format("feature query: {} '{}': expected one of {}", key, value, ValidNames(table)));
    }
    out->insert(parsed);
  }
}

}  // namespace

const char* FeatureName(PhonemeClass value) { return NameOf(kClassNames, value); }
const char* FeatureName(Place value) { return NameOf(kPlaceNames, value); }
const char* FeatureName(Manner value) { return NameOf(kMannerNames, value); }
const char* FeatureName(Voicing value) { return NameOf(kVoicingNames, value); }
const char* FeatureName(Height value) { return NameOf(kHeightNames, value); }
const char* FeatureName(Backness value) { return NameOf(kBacknessNames, value); }
const char* FeatureName(Rounding value) { return NameOf(kRoundingNames, value); }
const char* FeatureName(TargetHint value) { return NameOf(kTargetNames, value); }

bool FeatureQuery::Matches(const Phoneme& p) const {
  if (!classes.empty() && classes.count(p.phoneme_class) == 0) return false;
  if (!places.empty() && places.count(p.place) == 0) return false;
  if (!manners.empty() && manners.count(p.manner) == 0) return false;
  if (!voicings.empty() && voicings.count(p.voicing) == 0) return false;
  if (!heights.empty() && heights.count(p.height) == 0) return false;
  if (!backnesses.empty() && backnesses.count(p.backness) == 0) return false;
  if (!roundings.empty() && roundings.count(p.rounding) == 0) return false;
  if (nasal.has_value() && *nasal != p.nasal) return false;
  for (const LabialParam param : constraining) {
    if (!p.Constrains(param)) return false;
  }
  for (const LabialParam param : neutral) {
    if (p.Constrains(param)) return false;
  }
  return true;
}

FeatureQuery FeatureQuery::Parse(std::string_view text) {
  FeatureQuery query;
  for (const auto term : SplitOn(text, ' ')) {
    const std::size_t eq = term.find('=');
    if (eq == std::string_view::npos || eq == 0 || eq + 1 == term.size()) {
      throw DataError(fmt::format("feature query: '{}': expected key=value[,value...]", term));
    }
    const auto key = term.substr(0, eq);
    const auto values = term.substr(eq + 1);
    if (key == "class") {
      ParseQueryValues(kClassNames, key, values, &query.classes);
    } else if (key == "place") {
      ParseQueryValues(kPlaceNames, key, values, &query.places);
    } else if (key == "manner") {
      ParseQueryValues(kMannerNames, key, values, &query.manners);
    } else if (key == "voicing") {
      ParseQueryValues(kVoicingNames, key, values, &query.voicings);
    } else if (key == "height") {
      ParseQueryValues(kHeightNames, key, values, &query.heights);
    } else if (key == "backness") {
      ParseQueryValues(kBacknessNames, key, values, &query.backnesses);
    } else if (key == "rounding") {
      ParseQueryValues(kRoundingNames, key, values, &query.roundings);
    } else if (key == "nasal") {
      if (values != "true" && values != "false") {
        throw DataError(fmt::format("feature query: nasal '{}': expected true or false", values));
      }
      query.nasal = values == "true";
    } else if (key == "constrains" || key == "neutral") {
      for (const auto name : SplitOn(values, ',')) {
        LabialParam param{};
        if (!ParseLabialParam(std::string(name), &param)) {
          throw DataError(
              fmt::format("feature query: {} '{}': expected LA, PR, ST or JA", key, name));
        }
        (key == "constrains" ? query.constraining : query.neutral).insert(param);
      }
    } else {
      throw DataError(
          fmt::format("feature query: unknown key '{}': expected class, place, manner, "
                      "voicing, height, backness, rounding, nasal, constrains or "
                      "neutral",
                      key));
    }
  }
  return query;
}

Inventory Inventory::Load(std::string_view language) {
  const auto path = DataDir() / "phonetics" / (std::string(language) + ".yaml");
  std::error_code ec;
  if (language.empty() || language.find('/') != std::string_view::npos ||
      !std::filesystem::exists(path, ec)) {
    std::string names;
    for (const auto& l : AvailableLanguages()) names += (names.empty() ? "" : ", ") + l;
    throw DataError(
        path, "",
        fmt::format("no phoneme inventory for language '{}': expected one of {}", language, names));
  }
  return LoadFile(path);
}

std::vector<std::string> Inventory::AvailableLanguages() {
  std::vector<std::string> languages;
  std::error_code ec;
  std::filesystem::path dir;
  try {
    dir = DataDir() / "phonetics";
  } catch (const DataError&) {
    return languages;
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".yaml") languages.push_back(entry.path().stem().string());
  }
  std::sort(languages.begin(), languages.end());
  return languages;
}

Inventory Inventory::LoadFile(const std::filesystem::path& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::BadFile&) {
    throw DataError(path, "", "cannot read the inventory file");
  } catch (const YAML::Exception& e) {
    throw DataError(path, LinePlace(e.mark.line + 1), e.msg);
  }
  Inventory inventory;
  inventory.file_ = path;
  try {
    if (!root.IsMap() || !root["language"] || !root["phonemes"] || !root["phonemes"].IsSequence()) {
      throw DataError(path, LinePlace(1),
                      "expected a map with 'language', 'name' and a 'phonemes' list");
    }
    inventory.language_ = root["language"].as<std::string>();
    inventory.name_ = root["name"] ? root["name"].as<std::string>() : inventory.language_;
    for (const YAML::Node& node : root["phonemes"]) {
      if (!node.IsMap() || !node["symbol"] || !node["class"]) {
        throw DataError(path, Place_(node), "expected a phoneme {symbol: ..., class: ..., ...}");
      }
      Phoneme p;
      p.symbol = node["symbol"].as<std::string>();
      if (p.symbol.empty() || p.symbol == kPauseSymbol ||
          p.symbol.find_first_of(" \t") != std::string::npos) {
        throw DataError(path, Place_(node["symbol"]),
                        fmt::format("symbol '{}': expected a non-empty symbol without spaces, "
                                    "other than the pause '_'",
                                    p.symbol));
      }
      p.ipa = node["ipa"] ? node["ipa"].as<std::string>() : p.symbol;
      p.phoneme_class = ParseField(node, "class", kClassNames, PhonemeClass::kConsonant, path);
      p.place = ParseField(node, "place", kPlaceNames, Place::kNone, path);
      p.manner = ParseField(node, "manner", kMannerNames, Manner::kNone, path);
      p.voicing = ParseField(node, "voicing", kVoicingNames, Voicing::kVoiced, path);
      p.height = ParseField(node, "height", kHeightNames, Height::kNone, path);
      p.backness = ParseField(node, "backness", kBacknessNames, Backness::kNone, path);
      p.rounding = ParseField(node, "rounding", kRoundingNames, Rounding::kNone, path);
      p.nasal = node["nasal"] ? node["nasal"].as<bool>() : false;
      if (node["duration_ms"]) {
        const double ms = node["duration_ms"].as<double>();
        if (!(ms >= 0.0 && ms < 10000.0)) {
          throw DataError(path, Place_(node["duration_ms"]),
                          fmt::format("duration_ms {}: expected 0..10000 ms", ms));
        }
        p.typical_duration_s = ms / 1000.0;
      }
      if (p.is_vowel() && (p.height == Height::kNone || p.backness == Backness::kNone)) {
        throw DataError(path, Place_(node),
                        fmt::format("vowel '{}' needs height and backness", p.symbol));
      }
      if (!p.is_vowel() && (p.place == Place::kNone || p.manner == Manner::kNone)) {
        throw DataError(
            path, Place_(node),
            fmt::format("{} '{}' needs place and manner", FeatureName(p.phoneme_class), p.symbol));
      }
      if (const YAML::Node prior = node["prior"]; prior) {
        if (!prior.IsMap()) {
          throw DataError(path, Place_(prior),
                          "prior: expected {LA: closed|low|mid|high|any, ...}");
        }
        for (const auto& entry : prior) {
          const std::string param_name = entry.first.as<std::string>();
          LabialParam param{};
          if (!ParseLabialParam(param_name, &param)) {
            throw DataError(
                path, Place_(entry.first),
                fmt::format("prior parameter '{}': expected LA, PR, ST or JA", param_name));
          }
          const std::string target = entry.second.as<std::string>();
          TargetHint hint{};
          if (!ParseName(kTargetNames, target, &hint)) {
            throw DataError(path, Place_(entry.second),
                            fmt::format("prior target '{}' for {}: expected one of {}", target,
                                        param_name, ValidNames(kTargetNames)));
          }
          p.prior[static_cast<int>(param)] = ParamPrior{true, hint};
        }
      }
      if (inventory.Find(p.symbol) != nullptr) {
        throw DataError(
            path, Place_(node["symbol"]),
            fmt::format("symbol '{}' defined twice: expected unique symbols", p.symbol));
      }
      inventory.Add(std::move(p));
    }
  } catch (const YAML::Exception& e) {
    throw DataError(path, LinePlace(e.mark.line + 1), e.msg);
  }
  if (inventory.phonemes_.empty()) throw DataError(path, "", "no phonemes: expected at least one");
  return inventory;
}

const Phoneme* Inventory::Find(std::string_view symbol) const {
  const auto it = index_.find(symbol);
  return it == index_.end() ? nullptr : &phonemes_[static_cast<std::size_t>(it->second)];
}

const Phoneme& Inventory::Get(std::string_view symbol) const {
  const Phoneme* p = Find(symbol);
  if (p == nullptr) {
    throw DataError(file_, "",
                    fmt::format("symbol '{}' is not in the {} inventory", symbol, language_));
  }
  return *p;
}

int Inventory::Index(std::string_view symbol) const {
  const auto it = index_.find(symbol);
  return it == index_.end() ? -1 : it->second;
}

std::vector<const Phoneme*> Inventory::Select(const FeatureQuery& query) const {
  std::vector<const Phoneme*> selected;
  for (const Phoneme& p : phonemes_) {
    if (query.Matches(p)) selected.push_back(&p);
  }
  return selected;
}

std::vector<std::string> Inventory::SelectSymbols(const FeatureQuery& query) const {
  std::vector<std::string> symbols;
  for (const Phoneme* p : Select(query)) symbols.push_back(p->symbol);
  return symbols;
}

void Inventory::Add(Phoneme phoneme) {
  if (index_.count(phoneme.symbol) > 0) {
    throw DataError(file_, "", fmt::format("symbol '{}' defined twice", phoneme.symbol));
  }
  index_.emplace(phoneme.symbol, static_cast<int>(phonemes_.size()));
  phonemes_.push_back(std::move(phoneme));
}

void Inventory::CheckMap(const SymbolMap& map, const std::filesystem::path& map_file) const {
  for (const auto& symbol : map.TargetSymbols()) {
    if (Find(symbol) == nullptr) {
      throw DataError(map_file, "",
                      fmt::format("target '{}' is not in the {} inventory ({})", symbol, language_,
                                  file_.string()));
    }
  }
}

std::size_t PhoneSequence::num_phonemes() const {
  return static_cast<std::size_t>(
      std::count_if(phones.begin(), phones.end(), [](const Phone& p) { return !p.pause; }));
}

Tier PhoneSequence::ToTier(std::string name) const {
  Tier tier;
  tier.name = std::move(name);
  for (const Phone& phone : phones) {
    Interval interval;
    interval.start_s = phone.start_s;
    interval.end_s = phone.end_s;
    if (!phone.pause) interval.label = phone.symbol;
    tier.intervals.push_back(std::move(interval));
  }
  return tier;
}

std::string PhoneSequence::SymbolString() const {
  std::string out;
  for (const Phone& phone : phones) {
    if (!out.empty()) out += ' ';
    out += phone.symbol;
  }
  return out;
}

PhoneSequence MapTier(const Tier& tier, const Inventory& inventory, const SymbolMap& map,
                      MapReport* report) {
  PhoneSequence sequence;
  sequence.language = inventory.language();
  if (report != nullptr) *report = MapReport{};
  for (std::size_t i = 0; i < tier.intervals.size(); ++i) {
    const Interval& interval = tier.intervals[i];
    if (report != nullptr) ++report->num_intervals;
    std::string label = interval.label;
    // Trim surrounding white space: aligners sometimes leave it.
    const auto first = label.find_first_not_of(" \t\r\n");
    label = first == std::string::npos
                ? std::string()
                : label.substr(first, label.find_last_not_of(" \t\r\n") - first + 1);
    Phone phone;
    phone.start_s = interval.start_s;
    phone.end_s = interval.end_s;
    phone.label = interval.label;
    if (label.empty()) {
      phone.symbol = std::string(kPauseSymbol);
      phone.pause = true;
      sequence.phones.push_back(std::move(phone));
      if (report != nullptr) ++report->num_pauses;
      continue;
    }
    std::vector<std::string> symbols;
    if (inventory.Find(label) != nullptr) {
      symbols = {label};
    } else if (const SymbolTarget* target = map.Find(label); target != nullptr) {
      symbols = target->symbols;
    }
    bool known = !symbols.empty();
    for (const auto& s : symbols) {
      if (s != kPauseSymbol && inventory.Find(s) == nullptr) known = false;
    }
    if (!known) {
      if (report == nullptr) {
        const std::string place = interval.line > 0
                                      ? LinePlace(interval.line)
                                      : fmt::format("interval {} of tier \"{}\"", i + 1, tier.name);
        throw DataError(
            tier.source_file, place,
            symbols.empty()
                ? fmt::format("unknown symbol '{}' in tier \"{}\": expected a phoneme of the '{}' "
                              "inventory or a label of its symbol maps (map it with --map FILE)",
                              label, tier.name, inventory.language())
                : fmt::format("symbol '{}' maps to '{}', which is not in the '{}' inventory", label,
                              symbols.front(), inventory.language()));
      }
      ++report->unmapped[label];
      report->unmapped_first_line.emplace(label, interval.line);
      continue;
    }
    if (symbols.size() == 1 && symbols[0] == kPauseSymbol) {
      phone.symbol = std::string(kPauseSymbol);
      phone.pause = true;
      sequence.phones.push_back(std::move(phone));
      if (report != nullptr) ++report->num_pauses;
      continue;
    }
    // One label, several phonemes: share the interval equally.
    const double step = (interval.end_s - interval.start_s) / static_cast<double>(symbols.size());
    for (std::size_t k = 0; k < symbols.size(); ++k) {
      Phone part = phone;
      part.symbol = symbols[k];
      part.start_s = interval.start_s + step * static_cast<double>(k);
      part.end_s = k + 1 == symbols.size() ? interval.end_s : part.start_s + step;
      sequence.phones.push_back(std::move(part));
      if (report != nullptr) ++report->num_phonemes;
    }
  }
  return sequence;
}

}  // namespace labial
