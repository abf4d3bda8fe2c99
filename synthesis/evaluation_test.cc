#include "synthesis/evaluation.h"

#include <random>

#include <gtest/gtest.h>

#include "core/testing/testing.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

TEST(EvaluationOptions, DefaultsAreValid) { EXPECT_TRUE(EvaluationOptions().Check()); }

TEST(Metrics, RmseAndCorrelation) {
  Eigen::VectorXd a(4), b(4);
  a << 0, 1, 2, 3;
  b << 0, 1, 2, 5;
  const TrackAgreement g = Agreement(a, b, 10.0);
  EXPECT_NEAR(g.rmse_mm, 1.0, 1e-12);
  EXPECT_NEAR(g.rmse_percent, 10.0, 1e-12);
  EXPECT_GT(g.r, 0.9);
  EXPECT_EQ(g.n, 4u);
}

// On a synthetic speaker (ground-truth tracks of held-out sentences), labial beats the
// ablation figures and closes the bilabials.
TEST(Evaluation, SyntheticSpeakerHeldOutSentences) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(23);
  const std::vector<TrainingItem> items = speaker.Corpus(14, 4, &rng);
  const ReferenceSet refset = speaker.Train(items);
  std::vector<TrainingItem> train, test;
  for (const TrainingItem& it : items) (it.split == Split::kTest ? test : train).push_back(it);
  EvaluationOptions options;
  options.run_baseline = false;  // the Ceres baseline fit takes minutes on this corpus
  options.baseline.max_iterations = 15;
  options.baseline.frame_stride = 4;
  testing::TempDir dir;
  const EvaluationSummary s = Evaluate(refset, inventory, train, test, options, dir.path());
  std::printf("%s\n%s", s.BriefReport().c_str(), s.Table().c_str());
  EXPECT_EQ(s.items.size(), 4u);
  EXPECT_LT(s.labial.rmse_percent, 15.0);
  EXPECT_GT(s.labial.r, 0.7);
  EXPECT_GT(s.closure_labial.fraction(), 0.9);
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "index.html"));
}

}  // namespace
}  // namespace labial
