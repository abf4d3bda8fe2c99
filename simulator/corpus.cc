#include "simulator/corpus.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::sim {
namespace {

std::vector<std::string> SplitSpaces(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

// Symbols as id characters: letters and digits kept, '~' (nasal) -> 'N', '@' -> 'AT'.
std::string IdPart(const std::vector<std::string>& symbols) {
  std::string out;
  for (const std::string& s : symbols) {
    for (char c : s) {
      if (std::isalnum(static_cast<unsigned char>(c))) {
        out += c;
      } else if (c == '~') {
        out += 'N';
      } else if (c == '@') {
        out += "AT";
      } else {
        out += 'x';
      }
    }
  }
  return out;
}

std::string Line(const YAML::Node& node) {
  return LinePlace(static_cast<std::size_t>(std::max(0, node.Mark().line)) + 1);
}

// A list of symbols, or "all" (the symbols of `all`).
std::vector<std::string> SymbolList(const YAML::Node& node, const std::vector<std::string>& all,
                                    const Inventory& inventory, const std::string& file,
                                    const std::string& key) {
  if (!node) throw DataError(file, "", "preset is missing '" + key + "'");
  if (node.IsScalar() && node.as<std::string>() == "all") return all;
  if (!node.IsSequence())
    throw DataError(file, Line(node), key + ": expected \"all\" or a list of symbols");
  std::vector<std::string> out;
  for (const auto& n : node) {
    const std::string s = n.as<std::string>();
    if (inventory.Find(s) == nullptr) {
      throw DataError(
          file, Line(n),
          fmt::format("{}: '{}' is not in the {} inventory", key, s, inventory.language()));
    }
    out.push_back(s);
  }
  return out;
}

void CheckSymbols(const std::vector<std::string>& symbols, const Inventory& inventory,
                  const std::string& file, const std::string& what) {
  for (const auto& sym : symbols) {
    if (inventory.Find(sym) == nullptr) {
      throw DataError(file, "", fmt::format("{}: '{}' is not in the inventory", what, sym));
    }
  }
}

void AddSentences(const YAML::Node& p, const std::string& preset,
                  const std::filesystem::path& sentences_file, const Inventory& inventory,
                  std::vector<CorpusItemSpec>* items);

}  // namespace

std::vector<std::string> CorpusPresets(const std::filesystem::path& logatoms_file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(logatoms_file.string());
  } catch (const YAML::Exception& e) {
    throw DataError(logatoms_file,
                    LinePlace(static_cast<std::size_t>(std::max(0, e.mark.line)) + 1), e.msg);
  }
  std::vector<std::string> out;
  for (const auto& kv : root["presets"]) out.push_back(kv.first.as<std::string>());
  return out;
}

std::vector<CorpusItemSpec> DesignCorpus(const Inventory& inventory, const std::string& preset,
                                         const std::filesystem::path& logatoms_file,
                                         const std::filesystem::path& sentences_file) {
  const std::string file = logatoms_file.string();
  YAML::Node root;
  try {
    root = YAML::Load(ReadFile(logatoms_file));
  } catch (const YAML::Exception& e) {
    throw DataError(file, LinePlace(static_cast<std::size_t>(std::max(0, e.mark.line)) + 1), e.msg);
  }
  const YAML::Node presets = root["presets"];
  if (!presets || !presets[preset]) {
    std::string names;
    for (const auto& kv : presets)
      names += (names.empty() ? "" : ", ") + kv.first.as<std::string>();
    throw UsageError(fmt::format("unknown preset '{}' (defined in {}: {})", preset, file, names));
  }
  const YAML::Node p = presets[preset];

  std::vector<std::string> vowels_all, consonants_all;
  for (const Phoneme& ph : inventory.phonemes()) {
    if (ph.is_vowel()) vowels_all.push_back(ph.symbol);
    if (ph.is_consonant()) consonants_all.push_back(ph.symbol);
  }
  const std::vector<std::string> ref =
      SymbolList(root["reference_vowels"], vowels_all, inventory, file, "reference_vowels");
  const std::vector<std::string> vowels =
      SymbolList(p["vowels"], vowels_all, inventory, file, "vowels");
  const std::vector<std::string> cv_c =
      SymbolList(p["cv_consonants"], consonants_all, inventory, file, "cv_consonants");
  const std::vector<std::string> vcv_c =
      SymbolList(p["vcv_consonants"], consonants_all, inventory, file, "vcv_consonants");
  const std::string pairs = p["vcv_pairs"] ? p["vcv_pairs"].as<std::string>() : "same";
  if (pairs != "same" && pairs != "all")
    throw DataError(file, Line(p["vcv_pairs"]), "vcv_pairs: expected same or all");

  std::vector<CorpusItemSpec> items;
  auto add = [&](const std::string& prefix, ItemCategory cat, std::vector<std::string> symbols) {
    CorpusItemSpec item;
    item.id = prefix + "_" + IdPart(symbols);
    item.category = cat;
    item.split = Split::kTrain;
    item.tokens = std::move(symbols);
    items.push_back(std::move(item));
  };
  for (const auto& v : vowels) add("vowel", ItemCategory::kVowel, {v});
  for (const auto& v : ref) {
    for (const auto& c : cv_c) add("cv", ItemCategory::kCv, {c, v});
  }
  for (const auto& v1 : ref) {
    for (const auto& v2 : ref) {
      if (pairs == "same" && v1 != v2) continue;
      for (const auto& c : vcv_c) add("vcv", ItemCategory::kVcv, {v1, c, v2});
    }
  }
  // VCCV / VCCCV.
  std::vector<std::string> vccv_all;
  for (const auto& n : root["vccv"]) vccv_all.push_back(n.as<std::string>());
  std::vector<std::string> vccv;
  if (p["vccv"] && p["vccv"].IsScalar() && p["vccv"].as<std::string>() == "all") {
    vccv = vccv_all;
  } else {
    for (const auto& n : p["vccv"]) vccv.push_back(n.as<std::string>());
  }
  for (const std::string& s : vccv) {
    std::vector<std::string> symbols = SplitSpaces(s);
    if (symbols.size() < 4)
      throw DataError(file, "", fmt::format("vccv item '{}': expected V C C [C] V", s));
    CheckSymbols(symbols, inventory, file, "vccv item '" + s + "'");
    add("vccv", ItemCategory::kVccv, symbols);
  }
  // Explicit logatoms, named by their shape.
  for (const auto& n : p["logatoms"]) {
    const std::string s = n.as<std::string>();
    std::vector<std::string> symbols = SplitSpaces(s);
    if (symbols.size() < 2) {
      throw DataError(file, Line(n), fmt::format("logatom '{}': expected 2 or more symbols", s));
    }
    CheckSymbols(symbols, inventory, file, "logatom '" + s + "'");
    const bool cv = symbols.size() == 2 && !inventory.Get(symbols[0]).is_vowel();
    const ItemCategory category = cv                    ? ItemCategory::kCv
                                  : symbols.size() <= 3 ? ItemCategory::kVcv
                                                        : ItemCategory::kVccv;
    add(cv ? "cv" : symbols.size() <= 3 ? "vcv" : "vccv", category, symbols);
  }

  AddSentences(p, preset, sentences_file, inventory, &items);
  if (p["edge_silence_s"]) {
    const double silence = p["edge_silence_s"].as<double>();
    if (!(silence >= 0.1 && silence <= 2.0)) {
      throw DataError(file, Line(p["edge_silence_s"]), "edge_silence_s: expected 0.1 to 2 s");
    }
    for (CorpusItemSpec& item : items) item.edge_silence_s = silence;
  }
  // Ids must be unique (two symbol strings could spell the same id).
  std::vector<std::string> ids;
  for (const auto& it : items) ids.push_back(it.id);
  std::sort(ids.begin(), ids.end());
  const auto dup = std::adjacent_find(ids.begin(), ids.end());
  if (dup != ids.end()) throw DataError(file, "", "two items have the id " + *dup);
  return items;
}

namespace {

// The sentences of a preset: the first train_sentences and test_sentences of the file (in file
// order), or those that `sentences` lists by id.
void AddSentences(const YAML::Node& p, const std::string& preset,
                  const std::filesystem::path& sentences_file, const Inventory& inventory,
                  std::vector<CorpusItemSpec>* items) {
  const int want_train = p["train_sentences"] ? p["train_sentences"].as<int>() : 0;
  const int want_test = p["test_sentences"] ? p["test_sentences"].as<int>() : 0;
  std::vector<std::string> listed;
  for (const auto& n : p["sentences"]) listed.push_back(n.as<std::string>());
  if (want_train > 0 || want_test > 0 || !listed.empty()) {
    std::istringstream in(ReadFile(sentences_file));
    std::string line;
    std::size_t line_no = 0;
    int n_train = 0, n_test = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cols;
      std::size_t start = 0;
      for (;;) {
        const std::size_t tab = line.find('\t', start);
        cols.push_back(
            line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
        if (tab == std::string::npos) break;
        start = tab + 1;
      }
      if (cols.size() != 4) {
        throw DataError(sentences_file, LinePlace(line_no),
                        "expected 4 tab-separated columns: id, split, text, phonemes");
      }
      CorpusItemSpec item;
      item.id = cols[0];
      item.category = ItemCategory::kSentence;
      if (!ParseSplit(cols[1], &item.split)) {
        throw DataError(sentences_file, LinePlace(line_no),
                        "split must be train or test, not '" + cols[1] + "'");
      }
      item.text = cols[2];
      item.tokens = SplitSpaces(cols[3]);
      for (const auto& t : item.tokens) {
        if (t != "|" && t != "_" && inventory.Find(t) == nullptr) {
          throw DataError(sentences_file, LinePlace(line_no),
                          fmt::format("'{}' is not in the {} inventory", t, inventory.language()));
        }
      }
      const auto in_list = std::find(listed.begin(), listed.end(), item.id);
      if (in_list != listed.end()) {
        listed.erase(in_list);
        items->push_back(std::move(item));
      } else if (item.split == Split::kTrain && n_train < want_train) {
        ++n_train;
        items->push_back(std::move(item));
      } else if (item.split == Split::kTest && n_test < want_test) {
        ++n_test;
        items->push_back(std::move(item));
      }
    }
    if (n_train < want_train || n_test < want_test) {
      throw DataError(
          sentences_file, "",
          fmt::format("preset {} wants {} train and {} test sentences, the file has {} and {}",
                      preset, want_train, want_test, n_train, n_test));
    }
    if (!listed.empty()) {
      throw DataError(sentences_file, "",
                      fmt::format("preset {} lists sentence '{}', which the file lacks", preset,
                                  listed.front()));
    }
  }
}

}  // namespace

std::vector<TimedPhone> TimeItem(const CorpusItemSpec& item, const Inventory& inventory,
                                 const Speaker& speaker, Rng* rng) {
  const double rate = rng->Uniform(speaker.rate_min, speaker.rate_max);
  std::vector<TimedPhone> out;
  double t = 0.0;
  auto push = [&](const std::string& symbol, double dur, bool pause) {
    out.push_back({symbol, t, t + dur, pause});
    t += dur;
  };
  push("_", item.edge_silence_s + rng->Uniform(-0.05, 0.05), true);
  // Index of the last vowel of each word and of the utterance.
  std::vector<int> word_last_vowel(item.tokens.size(), 0);
  int last_vowel = -1;
  {
    int current = -1;
    for (std::size_t i = 0; i <= item.tokens.size(); ++i) {
      if (i == item.tokens.size() || item.tokens[i] == "|" || item.tokens[i] == "_") {
        if (current >= 0) word_last_vowel[static_cast<std::size_t>(current)] = 1;
        current = -1;
        continue;
      }
      const Phoneme* ph = inventory.Find(item.tokens[i]);
      if (ph != nullptr && ph->is_vowel() && ph->symbol != "@") current = static_cast<int>(i);
      if (ph != nullptr && ph->is_vowel()) last_vowel = static_cast<int>(i);
    }
  }
  for (std::size_t i = 0; i < item.tokens.size(); ++i) {
    const std::string& s = item.tokens[i];
    if (s == "|") continue;
    if (s == "_") {
      push("_", 0.18 * std::exp(speaker.duration_jitter * rng->Normal()) / rate, true);
      continue;
    }
    const Phoneme& ph = inventory.Get(s);
    double d = ph.typical_duration_s > 0 ? ph.typical_duration_s : 0.07;
    const int idx = static_cast<int>(i);
    switch (item.category) {
      case ItemCategory::kVowel:
        d = 0.45;
        break;
      case ItemCategory::kCv:
      case ItemCategory::kVcv:
      case ItemCategory::kVccv:
        d *= ph.is_vowel() ? (idx == last_vowel ? 1.9 : 1.6) : 1.15;
        break;
      case ItemCategory::kSentence:
        if (ph.is_vowel() && word_last_vowel[i]) d *= 1.25;
        if (idx == last_vowel) d *= word_last_vowel[i] ? 1.7 / 1.25 : 1.7;
        if (!ph.is_vowel() && last_vowel >= 0 && idx > last_vowel) d *= 1.3;
        break;
    }
    d = std::max(0.03, d * std::exp(speaker.duration_jitter * rng->Normal()) / rate);
    push(s, d, false);
  }
  push("_", item.edge_silence_s + rng->Uniform(-0.05, 0.05), true);
  return out;
}

}  // namespace labial::sim
