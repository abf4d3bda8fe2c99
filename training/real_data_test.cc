// Training on real EMA recordings with their own phone labels in their own language: the Haskins
// IEEE F01 sample (English, ARPAbet) and the EMU demo bundle (German, SAMPA). Evidence that
// sigmoids describe real lip and jaw movements.
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "core/testing/testing.h"
#include "training/training.h"
#include "training/training_items.h"

namespace labial {
namespace {

namespace fs = std::filesystem;

struct Trained {
  ReferenceSet set;
  TrainingSummary summary;
};

Trained TrainOne(const testing::TempDir& dir, const std::string& language, const std::string& file,
                 double rate_hz) {
  const fs::path manifest_path = dir / "manifest.yaml";
  std::ofstream(manifest_path) << "labial_manifest: 1\n"
                               << "speaker: {id: real, language: " << language << "}\n"
                               << "rate_hz: " << rate_hz << "\n"
                               << "items:\n"
                               << "  - id: sentence\n"
                               << "    category: sentence\n"
                               << "    split: train\n"
                               << "    recording: {tracks: "
                               << (testing::SharedDataDir() / file).string() << "}\n";
  const Manifest manifest = LoadManifest(manifest_path);
  const Inventory inventory = Inventory::Load(language);
  const std::vector<TrainingItem> items =
      LoadTrainingItems(manifest, inventory, TrainingItemsOptions(), nullptr);
  Trained t;
  t.set = TrainReferenceSet(items, inventory, TrainingOptions(), MetadataFor(manifest), nullptr,
                            &t.summary);
  // Each parameter's lag behind the labels (MeasureLag): a real speaker's movements are within
  // the lags tried, not at the search's end.
  std::printf("%s lag: LA %.0f, PR %.0f, ST %.0f, JA %.0f ms\n", language.c_str(),
              1e3 * t.set.lag_s[0], 1e3 * t.set.lag_s[1], 1e3 * t.set.lag_s[2],
              1e3 * t.set.lag_s[3]);
  for (double lag : t.set.lag_s) EXPECT_LT(lag, TrainingOptions().max_lag_s);
  return t;
}

void ExpectSigmoidsDescribeMovements(const Trained& t, LabialParam p) {
  const ParamTrainingSummary& s = t.summary.params[static_cast<int>(p)];
  SCOPED_TRACE(LabialParamName(p));
  ASSERT_TRUE(s.available);
  std::printf(
      "%s %s: %zu transitions, %zu fitted; fit error %% of range: median %.2f, p90 %.2f, "
      "max %.2f\n",
      t.set.metadata.language.c_str(), LabialParamName(p), s.transitions_found,
      s.transitions_fitted, s.FitErrorPercentile(50), s.FitErrorPercentile(90),
      s.FitErrorPercentile(100));
  EXPECT_GE(s.transitions_found, 8u);
  // Most real transitions between phonemes are sigmoids, with small errors. Those out of and back
  // to rest (a "_" end) are kept to the same criteria but not counted here: in a real recording
  // the silence around speech holds breathing and preparatory movements as well.
  std::size_t between = 0, between_fitted = 0;
  for (const TransitionRecord& r : t.summary.transitions) {
    if (r.key.param != p) continue;
    const bool pause_end = r.key.phonemes.front() == "_" || r.key.phonemes.back() == "_";
    if (!pause_end) ++between, between_fitted += r.accepted ? 1 : 0;
    if (pause_end) std::printf("  %s: %s\n", r.key.ToString().c_str(), r.reason.c_str());
  }
  EXPECT_GE(between, 8u);
  EXPECT_GE(between_fitted * 10, between * 8);
  EXPECT_LT(s.FitErrorPercentile(50), 3.0);
  EXPECT_LT(s.FitErrorPercentile(90), 6.0);
  for (const TransitionRecord& r : t.summary.transitions) {
    if (r.key.param == p) {
      EXPECT_EQ(r.accepted, r.reason.empty()) << r.key.ToString();
    }
  }
}

TEST(TrainingOnRealEma, HaskinsF01LipAndJawTransitionsAreSigmoids) {
  LABIAL_REQUIRE_SHARED_DATA("ema/haskins_F01_B01_S01_R01_N.mat");
  testing::TempDir dir;
  const Trained t = TrainOne(dir, "en", "ema/haskins_F01_B01_S01_R01_N.mat", 100);
  ExpectSigmoidsDescribeMovements(t, LabialParam::kLA);
  ExpectSigmoidsDescribeMovements(t, LabialParam::kJA);
  // "The birch canoe": LA closes for /B/ of birch then opens for ER.
  const ReferenceSigmoid* b_er = t.set.Find(LabialParam::kLA, "B ER");
  ASSERT_NE(b_er, nullptr);
  EXPECT_GT(b_er->vf - b_er->vi, 0.2 * t.set.ranges[0].span_mm());
  EXPECT_EQ(t.set.metadata.language, "en");
  // The lips' contact on real lips: measured around the sentence's bilabials (/B/, /M/, /P/),
  // its edges near the segments' and the lips' speeds those of speech (a glitch would give
  // metres per second).
  const ContactTiming& contact = t.set.closure.timing;
  ASSERT_FALSE(contact.empty());
  const ContactTiming::Median& onset = contact.onset.at("*");
  const ContactTiming::Median& release = contact.release.at("*");
  std::printf(
      "en contact: %zu bilabials, onset %+.0f ms, release %+.0f ms; closing %.0f, "
      "opening %.0f mm/s\n",
      onset.count, 1000.0 * onset.s, 1000.0 * release.s, contact.closing_mm_per_s,
      contact.opening_mm_per_s);
  EXPECT_GE(onset.count, 2u);
  EXPECT_LT(std::abs(onset.s), 0.1);
  EXPECT_LT(std::abs(release.s), 0.1);
  for (const double speed : {contact.closing_mm_per_s, contact.opening_mm_per_s}) {
    EXPECT_GT(speed, 20.0);
    EXPECT_LT(speed, 1000.0);
  }
}

TEST(TrainingOnRealEma, EmuGermanLipAndJawTransitionsAreSigmoids) {
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  testing::TempDir dir;
  const Trained t = TrainOne(dir, "de", "ema/emu_dfgspp_mo1_prosody_0020_bndl.json", 200);
  ExpectSigmoidsDescribeMovements(t, LabialParam::kLA);
  ExpectSigmoidsDescribeMovements(t, LabialParam::kJA);
  // No mouth-corner sensor: ST is unavailable, never fitted.
  EXPECT_FALSE(t.summary.params[static_cast<int>(LabialParam::kST)].available);
  EXPECT_FALSE(t.set.ranges[static_cast<int>(LabialParam::kST)].available);
  EXPECT_TRUE(t.set.SigmoidsOf(LabialParam::kST).empty());
  EXPECT_FALSE(t.set.constraints.st_on_pr.used);
}

}  // namespace
}  // namespace labial
