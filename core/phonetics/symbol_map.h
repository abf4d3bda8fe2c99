#ifndef LABIAL_CORE_PHONETICS_SYMBOL_MAP_H_
#define LABIAL_CORE_PHONETICS_SYMBOL_MAP_H_

// Symbol maps: annotation labels in some phone set -> canonical symbols of one language's
// inventory (core/phonetics/inventory.h), or pauses.
//
// Built-in maps are data files data/phonetics/maps/<set>_<language>.tsv, for the sets
//   fr: sampa, xsampa, ipa, espeak, sppas      (SPPAS: archiphonemes A/ O/ E/ U~/, fillers and
//                                               silences fp # + euh sil _ dummy noise laugh ->
//                                               pause)
//   en: arpabet (stress digits ignored), ipa
//   de: sampa (the German SAMPA of EMU/BAS), ipa
//
// Map file format (the same for built-in and user files), UTF-8 text, one entry per line:
//   LABEL <tab or spaces> TARGET [TARGET...]
// TARGET is a canonical symbol of the language's inventory, or `_` for a pause (silence, filler,
// noise). Several targets split one label into a sequence (espeak's "dZ" -> "d Z"); MapTier shares
// the interval's duration equally among them. A label may be anything without whitespace, including
// '#'. Lines starting with '%' are comments; blank lines are ignored. Directives:
//   @ignore C1 C2 ...   characters (UTF-8) removed from a label before a second lookup when the
//                       label itself is not in the map (e.g. ARPAbet stress digits 0 1 2, IPA
//                       length mark ː). MapTier maps canonical symbols to themselves first.
//   @drop L1 L2 ...     labels that are no phone and are removed where they occur, their time going
//                       to the phone before them (espeak-ng's linking glide ';'). Only the readers
//                       that consult Drops() remove them (Phonemize, the espeak-ng checks);
//                       MapTier still reports a dropped label in an annotation as unknown.
// A label "TABLE:LABEL" is LABEL in espeak-ng's phoneme table TABLE ("en:eI" in espeak_fr.tsv: the
// English phoneme of an English word in French text; "en-us:A@": the voice en-us's own vowel).
// Example user map (my_labels.tsv):
//   % my aligner's labels
//   aa    a
//   SIL   _
//   @ignore '

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace labial {

// The target of a pause label, and the canonical symbol of pauses in phone sequences.
inline constexpr std::string_view kPauseSymbol = "_";

struct SymbolTarget {
  // Canonical inventory symbols (usually one), or the single kPauseSymbol for a pause.
  std::vector<std::string> symbols;
  bool is_pause() const { return symbols.size() == 1 && symbols[0] == kPauseSymbol; }
};

class SymbolMap {
 public:
  SymbolMap() = default;

  // The built-in map data/phonetics/maps/<phone_set>_<language>.tsv (DataFile()). Throws
  // DataError when there is none (naming the file looked for).
  static SymbolMap Builtin(std::string_view phone_set, std::string_view language);
  // Every built-in map of the language merged, earlier sets winning on conflicts, in the order
  // sppas, sampa, xsampa, espeak, ipa, arpabet (those that exist for the language). This is what
  // `labial annotation check --lang fr` uses, so that SPPAS, SAMPA, IPA and espeak labels all map.
  static SymbolMap AllBuiltin(std::string_view language);
  // The built-in phone sets available for a language ("sampa", "ipa", ...).
  static std::vector<std::string> BuiltinSets(std::string_view language);
  // A user map file (format above). Throws DataError naming the file and line of a malformed
  // entry, a duplicate label with a different target, or an unknown directive.
  static SymbolMap LoadFile(const std::filesystem::path& path);
  static SymbolMap Parse(std::string_view text, const std::filesystem::path& file);

  // Adds or replaces an entry (one target symbol, or several).
  void Add(std::string label, std::string target_symbol);
  void Add(std::string label, std::vector<std::string> target_symbols);
  // Adds characters that are removed from labels on a second lookup.
  void AddIgnored(std::string utf8_character);
  // Adds a label that is removed where it occurs (@drop).
  void AddDropped(std::string label);
  // Entries of `overrides` replace ours (a user map over the built-in ones).
  void MergeOverriding(const SymbolMap& overrides);
  // Entries of `fallback` are added only when we have no entry for the label.
  void MergeFallback(const SymbolMap& fallback);

  // The target of `label` (surrounding whitespace trimmed), or nullptr. Tries the label, then the
  // label with ignored characters removed.
  const SymbolTarget* Find(std::string_view label) const;
  // Whether `label` (surrounding whitespace trimmed) is dropped (@drop).
  bool Drops(std::string_view label) const;

  std::size_t size() const { return entries_.size(); }
  const std::map<std::string, SymbolTarget, std::less<>>& entries() const { return entries_; }
  // Every target symbol that is not a pause, for checking a map against an inventory.
  std::vector<std::string> TargetSymbols() const;
  // The characters removed on a second lookup (@ignore) and the dropped labels (@drop).
  const std::vector<std::string>& ignored() const { return ignored_; }
  const std::vector<std::string>& dropped() const { return dropped_; }

 private:
  std::map<std::string, SymbolTarget, std::less<>> entries_;
  std::vector<std::string> ignored_;
  std::vector<std::string> dropped_;
};

}  // namespace labial

#endif  // LABIAL_CORE_PHONETICS_SYMBOL_MAP_H_
