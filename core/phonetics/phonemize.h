#ifndef LABIAL_CORE_PHONETICS_PHONEMIZE_H_
#define LABIAL_CORE_PHONETICS_PHONEMIZE_H_

// Text to timed phonemes through libespeak-ng's C API: espeak-ng synthesises the text (the audio
// is discarded) and reports a phoneme event, with its sample position, for every phoneme, and a
// word event for every word. Phoneme mnemonics are mapped onto the language's inventory with the
// built-in map data/phonetics/maps/espeak_<lang>.tsv (fr, en, de); times come from the sample
// positions. The map's @drop labels (espeak-ng's linking glide ';') give no phone: their time goes
// to the phone before them. When espeak-ng switches phoneme table for a foreign word (an event
// "(en)" before an English word in French text, "(fr)" after it), the word's mnemonics are looked
// up as "en:MNEMONIC"; a voice other than the language (en-us) looks up "en-us:MNEMONIC" first.
// The map's entries follow espeak-ng's own IPA (`espeak-ng -q --ipa`) through ipa_<lang>.tsv;
// phonemize_test.cc checks that on 100+ sentences per language (data/phonetics/README.md).
//
// A pronunciation lexicon overrides espeak-ng for the words it lists: the word's phonemes are
// replaced by the lexicon's, sharing the word's time span in proportion to their typical
// durations. Lexicon file (UTF-8): one entry per line, `WORD <tab or spaces> PHONEME...`, phonemes
// written as canonical symbols or in any phone set of the language's symbol maps (SAMPA, IPA...);
// '%' starts a comment line. Words match case-insensitively (ASCII and Latin-1 letters), with
// surrounding punctuation removed. Example (fr):
//   jouent   Z u
//   oignon   ɔ ɲ ɔ̃
//
// libespeak-ng keeps global state: calls are serialised with a mutex.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/phonetics/symbol_map.h"

namespace labial {

class PronunciationLexicon {
 public:
  // Loads a lexicon file; phonemes are mapped onto `inventory` through `map` (labels that are
  // canonical symbols map to themselves). Throws DataError naming the file, the line and the
  // unknown symbol or malformed entry.
  static PronunciationLexicon LoadFile(const std::filesystem::path& path,
                                       const Inventory& inventory, const SymbolMap& map);
  static PronunciationLexicon Parse(std::string_view text, const std::filesystem::path& file,
                                    const Inventory& inventory, const SymbolMap& map);

  void Add(std::string_view word, std::vector<std::string> phonemes);
  // The canonical phonemes of `word` (case-insensitive), or nullptr.
  const std::vector<std::string>* Find(std::string_view word) const;
  std::size_t size() const { return entries_.size(); }

  // Lower-cased (ASCII and Latin-1 letters) word without surrounding punctuation.
  static std::string NormalizeWord(std::string_view word);

 private:
  std::map<std::string, std::vector<std::string>, std::less<>> entries_;
};

struct PhonemizeOptions {
  // The inventory's language, "fr". Also the espeak-ng voice unless `voice` is set.
  std::string language = "fr";
  // espeak-ng voice name ("fr", "fr-be"); empty: `language`.
  std::string voice;
  // Speaking rate in words per minute (espeak-ng accepts 80..450).
  int rate_wpm = 175;
  // Keep pauses (espeak-ng's clause and sentence pauses) as pause phones; adjacent pauses merge.
  bool keep_pauses = true;
  // Pauses shorter than this are dropped (espeak-ng reports zero-length pause markers), s.
  double min_pause_s = 1e-3;
  // Keep espeak-ng's audio of the synthesis in PhonemizeSummary::audio (core/phonetics/
  // speech_audio.h speaks text with its lips this way: one synthesis, its own phone timings).
  bool keep_audio = false;

  bool Check() const;
};

struct PhonemizeSummary {
  std::size_t num_words = 0;
  std::size_t num_phonemes = 0;
  std::size_t num_lexicon_words = 0;          // words taken from the lexicon
  std::vector<std::string> espeak_mnemonics;  // every espeak-ng phoneme, in order (for checks)
  double duration_s = 0.0;
  // With PhonemizeOptions::keep_audio: espeak-ng's mono 16-bit samples, sample 0 at time 0 of
  // the phones, at `sample_rate` Hz.
  std::vector<std::int16_t> audio;
  int sample_rate = 0;
};

// Phonemizes `text` (UTF-8). `lexicon` may be null. The phones' times increase and cover
// [0, duration of espeak-ng's synthesis]. A lexicon word is the whitespace-delimited token
// where espeak-ng's word starts (so elided forms are entries of their own: "l'orée l o R e").
// Throws DataError when espeak-ng cannot be initialised, lacks the voice, or reports a phoneme that
// the espeak map does not know (naming it and its table), and UsageError when the options fail
// Check().
PhoneSequence Phonemize(std::string_view text, const Inventory& inventory,
                        const PhonemizeOptions& options,
                        const PronunciationLexicon* lexicon = nullptr,
                        PhonemizeSummary* summary = nullptr);

// The concatenated IPA of the non-pause phones (Phoneme::ipa), for comparison with
// `espeak-ng --ipa`.
std::string IpaString(const PhoneSequence& sequence, const Inventory& inventory);

}  // namespace labial

#endif  // LABIAL_CORE_PHONETICS_PHONEMIZE_H_
