#include "simulator/corpus.h"

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::sim {
namespace {

std::vector<CorpusItemSpec> Design(const std::string& preset) {
  return DesignCorpus(Inventory::Load("fr"), preset, DataFile("corpus/fr_logatoms.yaml"),
                      DataFile("corpus/fr_sentences.tsv"));
}

TEST(Corpus, PaperPresetFollowsThePapersDesign) {
  const auto items = Design("paper");
  std::map<ItemCategory, int> count;
  int train = 0, test = 0;
  for (const auto& item : items) {
    ++count[item.category];
    if (item.category == ItemCategory::kSentence) (item.split == Split::kTrain ? train : test)++;
  }
  const Inventory fr = Inventory::Load("fr");
  const int vowels = static_cast<int>(fr.Select(FeatureQuery::Parse("class=vowel")).size());
  const int consonants = static_cast<int>(fr.Select(FeatureQuery::Parse("class=consonant")).size());
  EXPECT_EQ(count[ItemCategory::kVowel], vowels);
  EXPECT_EQ(count[ItemCategory::kCv], 4 * consonants);
  EXPECT_EQ(count[ItemCategory::kVcv], 16 * consonants);
  EXPECT_EQ(count[ItemCategory::kVccv], 70);
  EXPECT_EQ(train, 70);
  EXPECT_EQ(test, 30);
}

TEST(Corpus, PresetsExistAndUnknownOneIsAUsageError) {
  const auto presets = CorpusPresets(DataFile("corpus/fr_logatoms.yaml"));
  EXPECT_EQ(presets, (std::vector<std::string>{"tiny", "demo", "paper"}));
  EXPECT_THROW(Design("huge"), UsageError);
  EXPECT_LT(Design("tiny").size(), Design("demo").size());
}

TEST(Corpus, TimingIsContiguousWithSilencesAndJitteredPerToken) {
  const Inventory fr = Inventory::Load("fr");
  const auto items = Design("tiny");
  Speaker speaker;
  for (const auto& item : items) {
    Rng rng(1);
    const auto phones = TimeItem(item, fr, speaker, &rng);
    ASSERT_GE(phones.size(), 3u);
    EXPECT_TRUE(phones.front().pause);
    EXPECT_TRUE(phones.back().pause);
    EXPECT_DOUBLE_EQ(phones.front().start_s, 0.0);
    for (std::size_t i = 1; i < phones.size(); ++i) {
      EXPECT_DOUBLE_EQ(phones[i].start_s, phones[i - 1].end_s);
      EXPECT_GE(phones[i].end_s - phones[i].start_s, 0.03);
    }
  }
  Rng a(1), b(2);
  const auto pa = TimeItem(items.back(), fr, speaker, &a);
  const auto pb = TimeItem(items.back(), fr, speaker, &b);
  EXPECT_NE(pa.back().end_s, pb.back().end_s);
}

TEST(Corpus, BadSentenceFileNamesTheLine) {
  const testing::TempDir dir;
  const auto path = dir.path() / "s.tsv";
  WriteFileAtomically(path, "# comment\ns1\ttrain\tBonjour.\tb o~ Z u R\ns2\ttrain\tX\tb Q\n");
  try {
    DesignCorpus(Inventory::Load("fr"), "tiny", DataFile("corpus/fr_logatoms.yaml"), path);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: 'Q' is not in the fr inventory"),
              std::string::npos)
        << e.what();
  }
}

// The phone string of an item as training sees it: its silences, inner pauses, no word marks.
std::vector<std::string> PhoneString(const CorpusItemSpec& item) {
  std::vector<std::string> out = {"_"};
  for (const std::string& t : item.tokens) {
    if (t != "|") out.push_back(t);
  }
  out.push_back("_");
  return out;
}

// Every relevant transition of `phones` (after the inventory's prior): per parameter, the string
// from one phoneme that constrains it to the next, and from and to the pauses around them.
std::vector<std::vector<std::string>> PriorTransitions(const std::vector<std::string>& phones,
                                                       const Inventory& inventory) {
  std::vector<std::vector<std::string>> out;
  for (const LabialParam param : kAllLabialParams) {
    int previous = -1;
    for (int k = 0; k < static_cast<int>(phones.size()); ++k) {
      const bool pause = phones[k] == "_";
      if (!pause && !inventory.Get(phones[k]).Constrains(param)) continue;
      if (previous >= 0 && !(pause && phones[previous] == "_")) {
        out.emplace_back(phones.begin() + previous, phones.begin() + k + 1);
      }
      previous = k;
    }
  }
  return out;
}

bool Contains(const std::vector<std::string>& phones, const std::vector<std::string>& part) {
  return std::search(phones.begin(), phones.end(), part.begin(), part.end()) != phones.end();
}

TEST(Corpus, DemoPresetRecordsEveryTransitionItsTestSentenceNeeds) {
  const Inventory fr = Inventory::Load("fr");
  const auto items = Design("demo");
  std::vector<const CorpusItemSpec*> train, test;
  int train_sentences = 0, vowels = 0;
  for (const auto& item : items) {
    (item.split == Split::kTrain ? train : test).push_back(&item);
    train_sentences += item.split == Split::kTrain && item.category == ItemCategory::kSentence;
    vowels += item.category == ItemCategory::kVowel;
    EXPECT_DOUBLE_EQ(item.edge_silence_s, 0.25);
  }
  ASSERT_EQ(test.size(), 1u);
  EXPECT_EQ(test[0]->id, "s003");
  EXPECT_GE(train_sentences, 4);  // the model selection's four folds
  EXPECT_EQ(vowels, 4);           // the reference vowels a i u y
  int transitions = 0;
  for (const auto& key : PriorTransitions(PhoneString(*test[0]), fr)) {
    ++transitions;
    bool found = false;
    for (const CorpusItemSpec* item : train) found |= Contains(PhoneString(*item), key);
    std::string text;
    for (const auto& s : key) text += s + " ";
    EXPECT_TRUE(found) << "no training item holds " << text;
  }
  EXPECT_GT(transitions, 40);
}

TEST(Corpus, PresetLogatomsSentenceIdsAndEdgeSilence) {
  const testing::TempDir dir;
  const auto logatoms = dir.path() / "l.yaml";
  WriteFileAtomically(logatoms,
                      "language: fr\nreference_vowels: [a, i, u, y]\nvccv: []\npresets:\n"
                      "  p:\n    vowels: [a]\n    cv_consonants: []\n    vcv_consonants: []\n"
                      "    vccv: []\n    logatoms: [\"m o~\", \"o~ p E\", \"a p l a~\"]\n"
                      "    sentences: [s003, s001]\n    edge_silence_s: 0.2\n"
                      "  bad_id:\n    vowels: [a]\n    cv_consonants: []\n    vcv_consonants: []\n"
                      "    sentences: [s999]\n"
                      "  bad_symbol:\n    vowels: [a]\n    cv_consonants: []\n"
                      "    vcv_consonants: []\n    logatoms: [\"a Q a\"]\n");
  const Inventory fr = Inventory::Load("fr");
  const auto items = DesignCorpus(fr, "p", logatoms, DataFile("corpus/fr_sentences.tsv"));
  std::vector<std::string> ids;
  for (const auto& item : items) ids.push_back(item.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"vowel_a", "cv_moN", "vcv_oNpE", "vccv_aplaN", "s001",
                                           "s003"}));
  EXPECT_EQ(items[1].category, ItemCategory::kCv);
  EXPECT_EQ(items[2].category, ItemCategory::kVcv);
  EXPECT_EQ(items[3].category, ItemCategory::kVccv);
  EXPECT_EQ(items[4].split, Split::kTrain);
  EXPECT_EQ(items[5].split, Split::kTest);
  Speaker speaker;
  Rng rng(3);
  const auto phones = TimeItem(items[1], fr, speaker, &rng);
  EXPECT_NEAR(phones.front().end_s, 0.2, 0.05 + 1e-12);
  EXPECT_NEAR(phones.back().end_s - phones.back().start_s, 0.2, 0.05 + 1e-12);
  try {
    DesignCorpus(fr, "bad_id", logatoms, DataFile("corpus/fr_sentences.tsv"));
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("lists sentence 's999', which the file lacks"),
              std::string::npos)
        << e.what();
  }
  try {
    DesignCorpus(fr, "bad_symbol", logatoms, DataFile("corpus/fr_sentences.tsv"));
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("logatom 'a Q a': 'Q' is not in the inventory"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace labial::sim
