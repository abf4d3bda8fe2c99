// The simulator's must-shows, measured over the paper preset's design with the shipped speakers:
// closures reach the speaker's closure value on bilabials, protrusion peaks on rounded vowels, and
// the look-ahead speaker starts the protrusion of /iCCy/ earlier than the time-locked one. Set
// LABIAL_FIGURES_DIR to keep the ground-truth plots.
#include "simulator/figures.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/testing/testing.h"
#include "simulator/articulation.h"
#include "simulator/corpus.h"

namespace labial::sim {
namespace {

struct Fixture {
  Inventory fr = Inventory::Load("fr");
  std::vector<CorpusItemSpec> items = DesignCorpus(fr, "paper", DataFile("corpus/fr_logatoms.yaml"),
                                                   DataFile("corpus/fr_sentences.tsv"));
  Speaker look = LoadSpeaker(DataFile("speakers/spk_lookahead.yaml"));
  Speaker locked = LoadSpeaker(DataFile("speakers/spk_timelocked.yaml"));

  std::vector<ArticulatorySegment> Segments(const std::vector<TimedPhone>& phones) const {
    std::vector<ArticulatorySegment> segs;
    for (const TimedPhone& p : phones) {
      segs.push_back({p.symbol, p.start_s, p.end_s,
                      p.pause ? PhoneClass::Silence() : PhoneClass::FromPhoneme(fr.Get(p.symbol))});
    }
    return segs;
  }
  std::vector<std::string> Symbols(const char* query) const {
    return fr.SelectSymbols(FeatureQuery::Parse(query));
  }
};

std::filesystem::path FiguresDir(const testing::TempDir& tmp) {
  const char* env = std::getenv("LABIAL_FIGURES_DIR");
  return env != nullptr ? std::filesystem::path(env) : tmp.path();
}

TEST(MustShow, ClosuresReachTheSpeakersClosureValueOnBilabials) {
  const Fixture fx;
  const auto bilabials = fx.Symbols("place=bilabial");
  for (const Speaker* speaker : {&fx.look, &fx.locked}) {
    std::size_t sentences = 0;
    double worst = 0.0;
    for (const CorpusItemSpec& item : fx.items) {
      if (item.category != ItemCategory::kSentence) continue;
      Rng rng = Rng::ForPart(1, item.id);
      const auto phones = TimeItem(item, fx.fr, *speaker, &rng);
      const Articulation a =
          Articulate(fx.Segments(phones), *speaker, ArticulationOptions(), rng.Next());
      const double w = WorstClosure(a.params, phones, bilabials, speaker->closure_mm);
      if (!std::isnan(w)) worst = std::max(worst, w);
      ++sentences;
    }
    std::printf("%s: worst LA minimum in /p b m/ over %zu sentences: closure + %.6f mm\n",
                speaker->id.c_str(), sentences, worst);
    EXPECT_EQ(worst, 0.0) << speaker->id;
  }
}

TEST(MustShow, ProtrusionPeaksOnRoundedVowels) {
  const Fixture fx;
  const auto rounded =
      fx.Symbols("class=vowel rounding=rounded height=close,close_mid");       // u y o 2
  auto protruders = fx.Symbols("class=consonant,semivowel rounding=rounded");  // S Z w H
  for (const auto& v : fx.Symbols("class=vowel rounding=rounded")) protruders.push_back(v);
  for (const Speaker* speaker : {&fx.look, &fx.locked}) {
    RoundingPeakCheck total;
    for (const CorpusItemSpec& item : fx.items) {
      if (item.category != ItemCategory::kSentence) continue;
      Rng rng = Rng::ForPart(1, item.id);
      const auto phones = TimeItem(item, fx.fr, *speaker, &rng);
      const Articulation a =
          Articulate(fx.Segments(phones), *speaker, ArticulationOptions(), rng.Next());
      const RoundingPeakCheck c = CheckRoundingPeaks(a.params, phones, rounded, protruders);
      total.tokens += c.tokens;
      total.peaks_in_vowel += c.peaks_in_vowel;
    }
    const double fraction =
        static_cast<double>(total.peaks_in_vowel) / static_cast<double>(total.tokens);
    std::printf(
        "%s: PR peak within the vowel for %zu of %zu close/close-mid rounded vowel tokens (%.1f "
        "%%)\n",
        speaker->id.c_str(), total.peaks_in_vowel, total.tokens, 100 * fraction);
    EXPECT_GT(total.tokens, 80u);
    EXPECT_GT(fraction, 0.8) << speaker->id;
  }
}

TEST(MustShow, LookAheadStartsIccyProtrusionEarlierThanTimeLocked) {
  const Fixture fx;
  const testing::TempDir tmp;
  const auto dir = FiguresDir(tmp);
  double sum_look = 0, sum_locked = 0;
  int n = 0;
  for (const CorpusItemSpec& item : fx.items) {
    if (item.category != ItemCategory::kVccv || item.tokens.front() != "i" ||
        item.tokens.back() != "y")
      continue;
    // Only clusters neutral for protrusion, as in the paper's /iCy/ study.
    bool neutral = true;
    for (std::size_t i = 1; i + 1 < item.tokens.size(); ++i) {
      if (fx.look.Targets(PhoneClass::FromPhoneme(fx.fr.Get(item.tokens[i])))[1].constrains)
        neutral = false;
    }
    if (!neutral) continue;
    // The same timing for both speakers, no token variability: only the strategy differs.
    Rng rng = Rng::ForPart(1, item.id);
    const auto phones = TimeItem(item, fx.fr, fx.look, &rng);
    ArticulationOptions options;
    options.variability = false;
    const Articulation a = Articulate(fx.Segments(phones), fx.look, options, 1);
    const Articulation b = Articulate(fx.Segments(phones), fx.locked, options, 1);
    const double ta = ProtrusionRiseOnset(a.params, phones),
                 tb = ProtrusionRiseOnset(b.params, phones);
    ASSERT_FALSE(std::isnan(ta)) << item.id;
    ASSERT_FALSE(std::isnan(tb)) << item.id;
    std::printf(
        "%s: PR rise onset relative to /y/ onset: look-ahead %.0f ms, time-locked %.0f ms\n",
        item.id.c_str(), 1000 * ta, 1000 * tb);
    EXPECT_LT(ta, tb) << item.id;
    sum_look += ta;
    sum_locked += tb;
    ++n;
    if (n == 1) {
      WriteTruthFigure(dir / (item.id + "_lookahead.png"), item.id + " (spk_lookahead)", a.params,
                       phones, fx.look);
      WriteTruthFigure(dir / (item.id + "_timelocked.png"), item.id + " (spk_timelocked)", b.params,
                       phones, fx.locked);
    }
  }
  ASSERT_GE(n, 8);
  const double diff_ms = 1000 * (sum_locked - sum_look) / n;
  std::printf(
      "over %d /iCCy/ items: mean PR rise onset look-ahead %.0f ms, time-locked %.0f ms: "
      "look-ahead earlier by %.0f ms\n",
      n, 1000 * sum_look / n, 1000 * sum_locked / n, diff_ms);
  EXPECT_GT(diff_ms, 40.0);
}

TEST(MustShow, SentencePlotIsWritten) {
  const Fixture fx;
  const testing::TempDir tmp;
  const auto dir = FiguresDir(tmp);
  for (const CorpusItemSpec& item : fx.items) {
    if (item.id != "s001") continue;
    for (const Speaker* speaker : {&fx.look, &fx.locked}) {
      Rng rng = Rng::ForPart(1, item.id);
      const auto phones = TimeItem(item, fx.fr, *speaker, &rng);
      const Articulation a =
          Articulate(fx.Segments(phones), *speaker, ArticulationOptions(), rng.Next());
      const auto png = dir / (item.id + "_" + speaker->id + ".png");
      WriteTruthFigure(png, item.id + " \"" + item.text + "\" (" + speaker->id + ")", a.params,
                       phones, *speaker);
      EXPECT_GT(std::filesystem::file_size(png), 10000u);
    }
  }
}

}  // namespace
}  // namespace labial::sim
