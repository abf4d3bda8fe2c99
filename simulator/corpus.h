#ifndef LABIAL_SIMULATOR_CORPUS_H_
#define LABIAL_SIMULATOR_CORPUS_H_

#include <filesystem>
#include <string>
#include <vector>

#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "simulator/random.h"
#include "simulator/speaker.h"

namespace labial::sim {

// One item of the corpus design, before timing.
struct CorpusItemSpec {
  std::string id;  // "vowel_a", "cv_pa", "vcv_apa", "vccv_istry", "s001"
  ItemCategory category = ItemCategory::kSentence;
  Split split = Split::kTrain;
  std::string text;  // sentences: the orthographic text
  // Canonical symbols of the inventory; "_" is a pause inside the utterance, "|" a word boundary.
  // The leading and trailing silences are not listed (the timing adds them).
  std::vector<std::string> tokens;
  // Silence before and after the utterance (s, each jittered by +-50 ms): the preset's
  // edge_silence_s.
  double edge_silence_s = 0.3;
};

// The paper's corpus design for one preset, from the language's logatom and sentence files
// (data/corpus/<language>_logatoms.yaml and <language>_sentences.tsv). A preset gives the
// systematic part (vowels, cv_consonants, vcv_consonants x vcv_pairs, vccv) and the sentences
// (train_sentences and test_sentences: the first of each split in file order; or sentences: a
// list of ids, each in its file's split), and may add explicit logatoms (logatoms: "V C V", "C V",
// "V C C V", ...) and set edge_silence_s. Throws DataError naming the file and line for a
// malformed file, a symbol the inventory lacks or an unknown sentence id; UsageError for an
// unknown preset (listing those defined).
std::vector<CorpusItemSpec> DesignCorpus(const Inventory& inventory, const std::string& preset,
                                         const std::filesystem::path& logatoms_file,
                                         const std::filesystem::path& sentences_file);

// The presets a logatom file defines ("tiny", "demo", "paper").
std::vector<std::string> CorpusPresets(const std::filesystem::path& logatoms_file);

// A timed phone of an item (pauses and the silences around the utterance have symbol "_").
struct TimedPhone {
  std::string symbol;
  double start_s = 0.0;
  double end_s = 0.0;
  bool pause = false;
};

// The stated duration model. Each phone lasts the inventory's typical duration (70 ms when it
// has none) times a context factor, times exp(duration_jitter * N(0, 1)), divided by the item's
// speech-rate factor (uniform in [rate_min, rate_max]); at least 30 ms. Context factors:
// isolated vowels last 450 ms; in logatoms vowels x1.6, the final vowel x1.9, consonants x1.15;
// in sentences the last vowel of each word x1.25 (French final accent; schwa excepted), the
// last word's final vowel x1.7 and consonants after it x1.3, inner pauses 180 ms. Utterances
// have item.edge_silence_s (300 ms unless the preset says otherwise; +-50 ms) of silence before and
// after.
std::vector<TimedPhone> TimeItem(const CorpusItemSpec& item, const Inventory& inventory,
                                 const Speaker& speaker, Rng* rng);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_CORPUS_H_
