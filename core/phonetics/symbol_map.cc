#include "core/phonetics/symbol_map.h"

#include <algorithm>
#include <system_error>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/annotation/internal.h"
#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"

namespace labial {
namespace {

// Built-in phone sets in the order AllBuiltin merges them (earlier wins).
constexpr const char* kBuiltinOrder[] = {"sppas", "sampa", "xsampa", "espeak", "ipa", "arpabet"};

std::string_view Trim(std::string_view s) {
  while (!s.empty() &&
         (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' || s.front() == '\n')) {
    s.remove_prefix(1);
  }
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) {
    s.remove_suffix(1);
  }
  return s;
}

std::filesystem::path BuiltinPath(std::string_view phone_set, std::string_view language) {
  return std::filesystem::path("phonetics") / "maps" /
         fmt::format("{}_{}.tsv", phone_set, language);
}

}  // namespace

SymbolMap SymbolMap::Builtin(std::string_view phone_set, std::string_view language) {
  const auto relative = BuiltinPath(phone_set, language);
  const auto path = DataDir() / relative;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    const auto sets = BuiltinSets(language);
    std::string names;
    for (const auto& s : sets) names += (names.empty() ? "" : ", ") + s;
    throw DataError(path, "",
                    fmt::format("no built-in '{}' symbol map for language '{}': expected one of {}",
                                phone_set, language, names.empty() ? "(none)" : names));
  }
  return LoadFile(path);
}

std::vector<std::string> SymbolMap::BuiltinSets(std::string_view language) {
  std::vector<std::string> sets;
  std::filesystem::path dir;
  try {
    dir = DataDir() / "phonetics" / "maps";
  } catch (const DataError&) {
    return sets;
  }
  for (const char* set : kBuiltinOrder) {
    std::error_code ec;
    if (std::filesystem::exists(dir / fmt::format("{}_{}.tsv", set, language), ec)) {
      sets.emplace_back(set);
    }
  }
  return sets;
}

SymbolMap SymbolMap::AllBuiltin(std::string_view language) {
  SymbolMap all;
  for (const auto& set : BuiltinSets(language)) all.MergeFallback(Builtin(set, language));
  return all;
}

SymbolMap SymbolMap::LoadFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path, "", "no such symbol map file");
  return Parse(ReadFile(path), path);
}

SymbolMap SymbolMap::Parse(std::string_view bytes, const std::filesystem::path& file) {
  const std::string text = DecodeTextToUtf8(bytes, file);
  SymbolMap map;
  std::map<std::string, std::size_t, std::less<>> first_line;
  const auto lines = internal::SplitLines(text);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::size_t line_number = n + 1;
    const std::string_view line = Trim(lines[n]);
    if (line.empty() || line.front() == '%') continue;
    const auto fields = internal::SplitFields(line);
    // Directives are '@' and a lower-case word; phone labels such as "@", "@@", "@-" are not.
    if (fields[0].size() > 1 && fields[0][0] == '@' && fields[0][1] >= 'a' && fields[0][1] <= 'z') {
      const bool ignore = fields[0] == "@ignore";
      if (!ignore && fields[0] != "@drop") {
        throw DataError(
            file, LinePlace(line_number),
            fmt::format("unknown directive '{}': expected '@ignore' or '@drop'", fields[0]));
      }
      if (fields.size() < 2) {
        throw DataError(file, LinePlace(line_number),
                        ignore ? "@ignore without characters: expected '@ignore C1 C2 ...'"
                               : "@drop without labels: expected '@drop L1 L2 ...'");
      }
      for (std::size_t k = 1; k < fields.size(); ++k) {
        const std::string item(fields[k]);
        if (ignore) {
          map.AddIgnored(item);
        } else if (map.entries_.count(item) > 0) {
          throw DataError(file, LinePlace(line_number),
                          fmt::format("label '{}' is both mapped and dropped: expected one of "
                                      "the two",
                                      item));
        } else {
          map.AddDropped(item);
        }
      }
      continue;
    }
    if (fields.size() < 2) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("'{}': expected 'LABEL TARGET [TARGET...]' (TARGET a canonical "
                                  "symbol or _ for a pause)",
                                  line));
    }
    std::vector<std::string> targets;
    for (std::size_t k = 1; k < fields.size(); ++k) targets.emplace_back(fields[k]);
    if (targets.size() > 1 &&
        std::find(targets.begin(), targets.end(), std::string(kPauseSymbol)) != targets.end()) {
      throw DataError(
          file, LinePlace(line_number),
          fmt::format("label '{}' maps to a pause among phonemes: expected '_' alone", fields[0]));
    }
    const std::string label(fields[0]);
    if (map.Drops(label)) {
      throw DataError(
          file, LinePlace(line_number),
          fmt::format("label '{}' is both dropped and mapped: expected one of the two", label));
    }
    if (const auto* existing = map.Find(label);
        existing != nullptr && first_line.count(label) > 0 && existing->symbols != targets) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("label '{}' is mapped again, differently (first on line {}): "
                                  "expected one target per label",
                                  label, first_line[label]));
    }
    first_line.emplace(label, line_number);
    map.Add(label, std::move(targets));
  }
  return map;
}

void SymbolMap::Add(std::string label, std::string target_symbol) {
  Add(std::move(label), std::vector<std::string>{std::move(target_symbol)});
}

void SymbolMap::Add(std::string label, std::vector<std::string> target_symbols) {
  entries_[std::move(label)] = SymbolTarget{std::move(target_symbols)};
}

void SymbolMap::AddIgnored(std::string utf8_character) {
  if (std::find(ignored_.begin(), ignored_.end(), utf8_character) == ignored_.end()) {
    ignored_.push_back(std::move(utf8_character));
  }
}

void SymbolMap::AddDropped(std::string label) {
  if (!Drops(label)) dropped_.push_back(std::move(label));
}

void SymbolMap::MergeOverriding(const SymbolMap& overrides) {
  for (const auto& [label, target] : overrides.entries_) {
    entries_[label] = target;
    std::erase(dropped_, label);
  }
  for (const auto& c : overrides.ignored_) AddIgnored(c);
  for (const auto& label : overrides.dropped_) {
    entries_.erase(label);
    AddDropped(label);
  }
}

void SymbolMap::MergeFallback(const SymbolMap& fallback) {
  for (const auto& [label, target] : fallback.entries_) {
    if (!Drops(label)) entries_.emplace(label, target);
  }
  for (const auto& c : fallback.ignored_) AddIgnored(c);
  for (const auto& label : fallback.dropped_) {
    if (entries_.count(label) == 0) AddDropped(label);
  }
}

bool SymbolMap::Drops(std::string_view label) const {
  label = Trim(label);
  return std::find(dropped_.begin(), dropped_.end(), label) != dropped_.end();
}

const SymbolTarget* SymbolMap::Find(std::string_view label) const {
  label = Trim(label);
  if (const auto it = entries_.find(label); it != entries_.end()) return &it->second;
  if (ignored_.empty()) return nullptr;
  std::string stripped(label);
  for (const auto& c : ignored_) {
    std::size_t pos = 0;
    while ((pos = stripped.find(c, pos)) != std::string::npos) stripped.erase(pos, c.size());
  }
  if (stripped.empty() || stripped == label) return nullptr;
  if (const auto it = entries_.find(stripped); it != entries_.end()) return &it->second;
  return nullptr;
}

std::vector<std::string> SymbolMap::TargetSymbols() const {
  std::vector<std::string> symbols;
  for (const auto& [label, target] : entries_) {
    if (target.is_pause()) continue;
    for (const auto& s : target.symbols) {
      if (std::find(symbols.begin(), symbols.end(), s) == symbols.end()) symbols.push_back(s);
    }
  }
  return symbols;
}

}  // namespace labial
