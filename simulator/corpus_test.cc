#include "simulator/corpus.h"

#include <map>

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

}  // namespace
}  // namespace labial::sim
