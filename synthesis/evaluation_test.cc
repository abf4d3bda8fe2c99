#include "synthesis/evaluation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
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

// On a synthetic speaker (ground-truth tracks of held-out sentences): labial's figures, the
// baseline fitted on the training split and the ablation side by side; closures at the bilabials;
// summary.json readable by scripts; the HTML page self-contained.
TEST(Evaluation, SyntheticSpeakerHeldOutSentences) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(23);
  const std::vector<TrainingItem> items = speaker.Corpus(14, 4, &rng);
  const ReferenceSet refset = speaker.Train(items);
  std::vector<TrainingItem> train, test;
  for (const TrainingItem& it : items) (it.split == Split::kTest ? test : train).push_back(it);
  EvaluationOptions options;
  options.baseline.max_frames = 2500;  // the full-size fit is CohenMassaro.FitIsFast...'s
  testing::TempDir dir;
  const EvaluationSummary s = Evaluate(refset, inventory, train, test, options, dir.path());
  std::printf("%s\n%s", s.BriefReport().c_str(), s.Table().c_str());
  EXPECT_EQ(s.items.size(), 4u);
  EXPECT_LT(s.labial.rmse_percent, 8.0);
  EXPECT_GT(s.labial.r, 0.95);
  EXPECT_GT(s.closure_labial.fraction(), 0.9);
  ASSERT_TRUE(s.has_baseline);
  ASSERT_TRUE(s.has_ablation);
  EXPECT_GT(s.baseline_fit.residuals[0], 0u);
  EXPECT_TRUE(std::isfinite(s.baseline.rmse_percent));
  // This speaker is made of per-phoneme targets, the baseline's own model: its fit must be close.
  EXPECT_LT(s.baseline.rmse_percent, 5.0);
  // The amplitude adaptation is what holds the closures.
  EXPECT_GE(s.closure_labial.fraction(), s.closure_ablation.fraction());
  EXPECT_GT(s.closure_measured.fraction(), 0.9);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "summary.json"));
  EXPECT_NEAR(j["overall"]["rmse_percent"].get<double>(), s.labial.rmse_percent, 1e-9);
  EXPECT_NEAR(j["parameters"]["LA"]["r"].get<double>(), s.labial.params[0].r, 1e-9);
  ASSERT_EQ(j["items"].size(), 4u);
  EXPECT_EQ(j["items"][0]["id"], s.items[0].id);
  ASSERT_EQ(j["comparison"].size(), 4u);  // labial, baseline, ablation, paper
  EXPECT_NEAR(j["comparison"][1]["rmse_percent"].get<double>(), s.baseline.rmse_percent, 1e-9);
  EXPECT_EQ(j["comparison"][3]["rmse_percent"].get<double>(), 11.66);
  const std::string html = ReadFile(dir / "index.html");
  EXPECT_NE(html.find("Cohen &amp; Massaro"), std::string::npos);
  EXPECT_NE(html.find("11.66"), std::string::npos);
  for (const ItemEvaluation& it : s.items) {
    EXPECT_NE(html.find("id=\"" + it.id + "\""), std::string::npos) << it.id;
  }
  // Every plot is embedded, none referenced by path.
  EXPECT_TRUE(std::filesystem::exists(dir / s.items[0].plot));
  std::size_t embedded = 0;
  for (std::size_t at = html.find("data:image/png;base64,iVBORw0KGgo"); at != std::string::npos;
       at = html.find("data:image/png;base64,iVBORw0KGgo", at + 1)) {
    ++embedded;
  }
  EXPECT_EQ(embedded, s.items.size());
  EXPECT_EQ(html.find("src=\"items/"), std::string::npos);
}

}  // namespace
}  // namespace labial
