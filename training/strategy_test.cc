// Two simulated speakers that differ only in their anticipation strategy (the paper's Figure 1)
// give reference sets whose learnt protrusion sigmoids of /iCCy/ differ in the expected direction:
// the look-ahead speaker starts rounding during the consonants, so its sigmoid sits earlier in the
// /i/-to-/y/ gap (smaller t0 fraction) and rises more slowly (smaller c) than the time-locked
// speaker's, who rounds just before /y/. The whole path runs: simulated 3D markers (head motion
// included), the four parameters from the markers, training.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "core/testing/testing.h"
#include "simulator/simulate.h"
#include "training/training.h"
#include "training/training_items.h"

namespace labial {
namespace {

// The paper's /iCCy/ design with non-labial clusters (nothing else constrains protrusion inside),
// isolated vowels for the vowel references.
const char* kLogatoms = R"(language: fr
reference_vowels: [a, i, u, y]
vccv: ["i s t y", "i k t y", "i k s y", "i t R y", "i s k y", "i k l y", "i g R y", "i s t R y"]
presets:
  iccy:
    vowels: [a, i, u, y]
    cv_consonants: []
    vcv_consonants: []
    vcv_pairs: same
    vccv: all
    train_sentences: 0
    test_sentences: 0
)";

struct Learnt {
  double c = 0.0;            // mean rate of the i..y protrusion sigmoids, 1/s
  double t0_fraction = 0.0;  // mean position of t0 in the gap between /i/ and /y/
  int keys = 0;
};

Learnt TrainSpeaker(const std::string& speaker_file, const testing::TempDir& dir) {
  const std::string name = std::filesystem::path(speaker_file).stem().string();
  sim::SimulateOptions so;
  so.preset = "iccy";
  so.logatoms_file = dir / "logatoms.yaml";
  so.speaker_file = DataFile(speaker_file);
  so.seed = 3;
  so.out_dir = dir / name;
  so.render = false;
  sim::Simulate(so, nullptr);
  const Manifest manifest = LoadManifest(so.out_dir / "manifest.yaml");
  const Inventory fr = Inventory::Load("fr");
  TrainingItemsOptions item_options;  // parameters from the simulated markers
  item_options.train_split_only = false;
  const std::vector<TrainingItem> items = LoadTrainingItems(manifest, fr, item_options, nullptr);
  TrainingOptions options;
  options.train_split_only = false;
  TrainingSummary summary;
  const ReferenceSet set =
      TrainReferenceSet(items, fr, options, MetadataFor(manifest), nullptr, &summary);
  Learnt l;
  for (const ReferenceSigmoid* s : set.SigmoidsOf(LabialParam::kPR)) {
    const auto& ph = s->key.phonemes;
    if (ph.size() < 4 || ph.front() != "i" || ph.back() != "y") continue;
    l.c += s->c;
    l.t0_fraction += s->t0.t0_fraction;
    ++l.keys;
  }
  if (l.keys > 0) {
    l.c /= l.keys;
    l.t0_fraction /= l.keys;
  }
  std::printf("%s: %d i..y protrusion sigmoids, mean c %.1f /s, mean t0 fraction %.2f\n",
              name.c_str(), l.keys, l.c, l.t0_fraction);
  return l;
}

TEST(AnticipationStrategy, LookAheadLearnsEarlierAndSlowerRoundingThanTimeLocked) {
  testing::TempDir dir;
  WriteFileAtomically(dir / "logatoms.yaml", kLogatoms);
  const Learnt look = TrainSpeaker("speakers/spk_lookahead.yaml", dir);
  const Learnt locked = TrainSpeaker("speakers/spk_timelocked.yaml", dir);
  // Most of the eight keys must give a sigmoid for each speaker (some fits are rejected when
  // the movement leaves the window).
  ASSERT_GE(look.keys, 5);
  ASSERT_GE(locked.keys, 5);
  EXPECT_LT(look.t0_fraction + 0.15, locked.t0_fraction);
  EXPECT_LT(look.c * 1.2, locked.c);
}

}  // namespace
}  // namespace labial
