#include "core/phonetics/phonemize.h"

#include <cstdlib>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::HasSubstr;

// espeak-ng's own --ipa transcription without stress marks, reduction marks and spaces.
std::string EspeakIpa(const std::string& text) {
  std::string output;
  const int status =
      labial::testing::RunCommand("espeak-ng -v fr -q --ipa \"" + text + "\"", &output);
  if (status != 0) return {};
  std::string clean;
  for (const char* mark : {"ˈ", "ˌ"}) {
    std::size_t pos = 0;
    while ((pos = output.find(mark, pos)) != std::string::npos)
      output.erase(pos, std::string(mark).size());
  }
  for (const char c : output) {
    if (c != ' ' && c != '\n' && c != '-' && c != '_') clean += c;
  }
  return clean;
}

bool HaveEspeakProgram() { return std::system("command -v espeak-ng > /dev/null 2>&1") == 0; }

TEST(PhonemizeOptions, DefaultsPassCheck) { EXPECT_TRUE(PhonemizeOptions().Check()); }

TEST(PhonemizeOptions, RejectsBadRate) {
  PhonemizeOptions options;
  options.rate_wpm = 10;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(Phonemize("a", Inventory::Load("fr"), options), UsageError);
}

class PhonemizeMatchesEspeak : public ::testing::TestWithParam<const char*> {};

TEST_P(PhonemizeMatchesEspeak, SamePhonemesAsEspeakNgIpa) {
  if (!HaveEspeakProgram()) GTEST_SKIP() << "espeak-ng program not installed";
  const Inventory fr = Inventory::Load("fr");
  const PhoneSequence seq = Phonemize(GetParam(), fr, PhonemizeOptions());
  EXPECT_EQ(IpaString(seq, fr), EspeakIpa(GetParam())) << seq.SymbolString();
}

INSTANTIATE_TEST_SUITE_P(Sentences, PhonemizeMatchesEspeak,
                         ::testing::Values("Des lièvres jouent à l'orée du bois",
                                           "Le chien gagne un brun parfum",
                                           "Chaque jeune peuple fête les oiseaux"));

TEST(Phonemize, TimesIncreaseAndCoverTheUtterance) {
  const Inventory fr = Inventory::Load("fr");
  PhonemizeSummary summary;
  const PhoneSequence seq =
      Phonemize("Des lièvres jouent à l'orée du bois", fr, PhonemizeOptions(), nullptr, &summary);
  ASSERT_GT(seq.phones.size(), 20u);
  EXPECT_EQ(seq.phones.front().start_s, 0.0);
  for (std::size_t i = 0; i < seq.phones.size(); ++i) {
    EXPECT_GT(seq.phones[i].end_s, seq.phones[i].start_s) << i;
    if (i > 0) {
      EXPECT_GT(seq.phones[i].start_s, seq.phones[i - 1].start_s) << i;
      EXPECT_DOUBLE_EQ(seq.phones[i].start_s, seq.phones[i - 1].end_s) << i;
    }
  }
  EXPECT_NEAR(seq.phones.back().end_s, summary.duration_s, 1e-9);
  EXPECT_EQ(summary.num_words, 7u);
  EXPECT_GT(summary.duration_s, 0.8);
  EXPECT_LT(summary.duration_s, 3.0);
}

TEST(Phonemize, FasterRateGivesShorterUtterance) {
  const Inventory fr = Inventory::Load("fr");
  PhonemizeOptions slow;
  slow.rate_wpm = 120;
  PhonemizeOptions fast;
  fast.rate_wpm = 300;
  const auto a = Phonemize("Des lièvres jouent", fr, slow);
  const auto b = Phonemize("Des lièvres jouent", fr, fast);
  EXPECT_EQ(a.SymbolString(), b.SymbolString());
  EXPECT_LT(b.phones.back().end_s, 0.8 * a.phones.back().end_s);
}

TEST(Phonemize, LexiconCorrectsJouent) {
  const Inventory fr = Inventory::Load("fr");
  const std::string text = "Des lièvres jouent à l'orée du bois";
  const PhoneSequence plain = Phonemize(text, fr, PhonemizeOptions());
  EXPECT_THAT(IpaString(plain, fr), HasSubstr("ʒwt"));  // espeak-ng's mistake

  const PronunciationLexicon lexicon = PronunciationLexicon::Parse(
      "% corrections\nJouent\tZ u\n", "lexicon.tsv", fr, SymbolMap::AllBuiltin("fr"));
  PhonemizeSummary summary;
  const PhoneSequence fixed = Phonemize(text, fr, PhonemizeOptions(), &lexicon, &summary);
  EXPECT_EQ(IpaString(fixed, fr), "deljɛvʁʒualoʁedybwa");
  EXPECT_THAT(IpaString(fixed, fr), HasSubstr("vʁʒua"));
  EXPECT_EQ(summary.num_lexicon_words, 1u);
  // The corrected word keeps espeak-ng's time span for it, and times still increase.
  for (std::size_t i = 1; i < fixed.phones.size(); ++i) {
    EXPECT_GT(fixed.phones[i].start_s, fixed.phones[i - 1].start_s) << i;
  }
  // (espeak-ng's end of utterance varies by a few samples between calls.)
  EXPECT_NEAR(fixed.phones.back().end_s, plain.phones.back().end_s, 0.01);
}

TEST(Phonemize, LexiconAcceptsIpaAndNamesUnknownPhonemes) {
  const Inventory fr = Inventory::Load("fr");
  const SymbolMap maps = SymbolMap::AllBuiltin("fr");
  const auto lexicon = PronunciationLexicon::Parse("oignon ɔ ɲ ɔ̃\n", "ipa.tsv", fr, maps);
  ASSERT_NE(lexicon.Find("Oignon,"), nullptr);
  EXPECT_EQ(*lexicon.Find("oignon"), (std::vector<std::string>{"O", "J", "o~"}));
  try {
    PronunciationLexicon::Parse("% x\nbois b w QQ\n", "bad.tsv", fr, maps);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.tsv: line 2: unknown phoneme 'QQ'"));
  }
}

TEST(PronunciationLexicon, NormalizesCaseAndPunctuation) {
  EXPECT_EQ(PronunciationLexicon::NormalizeWord("«Élève»,"), "élève");
  EXPECT_EQ(PronunciationLexicon::NormalizeWord("L’orée."), "l'orée");
  EXPECT_EQ(PronunciationLexicon::NormalizeWord("ŒUVRE"), "œuvre");
}

}  // namespace
}  // namespace labial
