#include "synthesis/evaluation.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/testing/options_map.h"
#include "core/testing/testing.h"
#include "synthesis/model_selection.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

TEST(EvaluationOptions, DefaultsAreValid) { EXPECT_TRUE(EvaluationOptions().Check()); }

// The evaluation's stamp (pipeline/run.cc) is its ToMap(): every option that changes a result
// must change its own entry, or an earlier evaluation would be reused after the option changed.
TEST(EvaluationOptions, ToMapChangesWithEachOption) {
  using O = EvaluationOptions;
  const std::vector<std::pair<std::string, std::function<void(O&)>>> changes = {
      {"run_baseline", [](O& o) { o.run_baseline = false; }},
      {"run_ablation", [](O& o) { o.run_ablation = false; }},
      {"plots", [](O& o) { o.plots = false; }},
      {"closure_tolerance_mm", [](O& o) { o.closure_tolerance_mm = 2.0; }},
      {"closed_frame_mm", [](O& o) { o.closed_frame_mm = 0.25; }},
      {"run_window", [](O& o) { o.run_window = false; }},
      {"run_auto", [](O& o) { o.run_auto = false; }},
      {"rest_mm.LA", [](O& o) { o.rest_mm[0] = 3.0; }},
      {"rest_mm.JA", [](O& o) { o.rest_mm[3] = 1.0; }},
      {"synthesis.speech_rate", [](O& o) { o.synthesis.speech_rate = 1.5; }},
      {"baseline.exponent", [](O& o) { o.baseline.exponent = 2.0; }},
      {"baseline.window_s", [](O& o) { o.baseline.window_s = 0.4; }},
      {"baseline.frame_stride", [](O& o) { o.baseline.frame_stride = 3; }},
      {"baseline.max_frames", [](O& o) { o.baseline.max_frames = 4000; }},
      {"baseline.max_iterations", [](O& o) { o.baseline.max_iterations = 10; }},
      {"baseline.prior_weight", [](O& o) { o.baseline.prior_weight = 0.1; }},
      {"baseline.resistance", [](O& o) { o.baseline.resistance = false; }},
      {"baseline.lip_contact", [](O& o) { o.baseline.lip_contact = false; }},
      {"baseline.contact_mm", [](O& o) { o.baseline.contact_mm = 1.0; }},
  };
  // Every entry but the synthesis's (SynthesisOptions has its own test) and two of the four
  // rest_mm is covered; the baseline's threads change nothing.
  testing::ExpectEachOptionChangesItsMap<O>(changes, {[](O& o) { o.baseline.num_threads = 2; }},
                                            {"synthesis.", "rest_mm."});
}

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
  // The speaker's own closures, against the closure training measures (the median of the
  // bilabials' lowest LA): 9 of its 10 test bilabials come within 1 mm.
  EXPECT_GE(s.closure_measured.fraction(), 0.9);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "summary.json"));
  EXPECT_NEAR(j["overall"]["rmse_percent"].get<double>(), s.labial.rmse_percent, 1e-9);
  EXPECT_NEAR(j["parameters"]["LA"]["r"].get<double>(), s.labial.params[0].r, 1e-9);
  ASSERT_EQ(j["items"].size(), 4u);
  EXPECT_EQ(j["items"][0]["id"], s.items[0].id);
  ASSERT_EQ(j["comparison"].size(), 5u);  // auto, labial, baseline, ablation, paper
  EXPECT_NEAR(j["comparison"][2]["rmse_percent"].get<double>(), s.baseline.rmse_percent, 1e-9);
  EXPECT_EQ(j["comparison"][4]["rmse_percent"].get<double>(), 11.66);
  // A set without a choice: auto is the paper's model.
  EXPECT_FALSE(s.baseline_from_set);
  EXPECT_EQ(s.automatic.rmse_percent, s.labial.rmse_percent);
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

// A synthetic speaker's corpus (*items) and its set holding the three models (no
// cross-validation: the middle candidates).
ReferenceSet SetWithEveryModel(const Inventory& inventory, std::vector<TrainingItem>* items) {
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(29);
  *items = speaker.Corpus(10, 3, &rng);
  ReferenceSet refset = speaker.Train(*items);
  ModelSelectionOptions models;
  models.dominance.max_frames = 2500;
  FitOtherModels(*items, inventory, TrainingOptions(), models, &refset);
  return refset;
}

// A set holding the three models: each is evaluated side by side from the set (the dominance model
// is not refitted), auto takes each parameter from its chosen model, and closed frames held are
// counted per model, in the table, the CSV and the JSON.
TEST(Evaluation, EveryStoredModelSideBySide) {
  const Inventory inventory = Inventory::Load("fr");
  std::vector<TrainingItem> items;
  ReferenceSet refset = SetWithEveryModel(inventory, &items);
  ASSERT_TRUE(refset.dominance.fitted && refset.window.fitted);
  ASSERT_TRUE(std::isfinite(refset.closure.la_mm));
  refset.choice.decided = true;
  refset.choice.mix = ModelMix::Single({SynthesisModel::kWindow, SynthesisModel::kDominance,
                                        SynthesisModel::kPaper, SynthesisModel::kPaper});
  refset.choice.mix.weight[3] = {0.25, 0.75, 0.0};  // JA: a blend of the paper's and dominance
  std::vector<TrainingItem> train, test;
  for (const TrainingItem& it : items) (it.split == Split::kTest ? test : train).push_back(it);
  EvaluationOptions options;
  options.plots = false;
  testing::TempDir dir;
  const EvaluationSummary s = Evaluate(refset, inventory, {}, test, options, dir.path());
  std::printf("%s\n%s", s.BriefReport().c_str(), s.Table().c_str());
  EXPECT_TRUE(s.baseline_from_set);
  ASSERT_TRUE(s.has_baseline && s.has_window && s.has_auto);
  EXPECT_EQ(s.baseline_fit.residuals[0], 0u);  // nothing fitted here
  EXPECT_EQ(s.automatic.params[0].rmse_mm, s.window.params[0].rmse_mm);
  EXPECT_EQ(s.automatic.params[1].rmse_mm, s.baseline.params[1].rmse_mm);
  EXPECT_EQ(s.automatic.params[2].rmse_mm, s.labial.params[2].rmse_mm);
  EXPECT_LT(s.window.rmse_percent, 15.0);  // middle candidates, no cross-validation
  // This speaker closes its lips at 0 mm: the closed frames exist, the paper's model holds them.
  EXPECT_NEAR(s.closure_labial.closure_value_mm, refset.closure.la_mm, 0.0);
  EXPECT_GT(s.held_labial.closed, 10u);
  EXPECT_EQ(s.held_labial.closed, s.held_window.closed);
  EXPECT_GT(s.held_labial.fraction(), 0.8);
  EXPECT_LE(s.held_window.held, s.held_window.closed);
  const std::string csv = ReadFile(dir / "table.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);  // header + 5 models
  EXPECT_NE(csv.find("closed_frames_held"), std::string::npos);
  EXPECT_NE(csv.find("\nwindow,"), std::string::npos);
  EXPECT_NE(csv.find(",window,dominance,paper,0.25 paper + 0.75 dominance\n"), std::string::npos)
      << csv;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / "summary.json"));
  EXPECT_EQ(j["auto"]["LA"]["model"], "window");
  EXPECT_EQ(j["auto"]["JA"]["model"], "dominance");
  EXPECT_DOUBLE_EQ(j["auto"]["JA"]["weights"]["paper"].get<double>(), 0.25);
  EXPECT_EQ(j["closed_frames_held"]["window"]["closed"].get<std::size_t>(), s.held_window.closed);
  EXPECT_NE(ReadFile(dir / "table.md").find("closed frames held"), std::string::npos);
  EXPECT_NE(ReadFile(dir / "index.html").find("Which model each parameter uses"),
            std::string::npos);
  const std::string item_csv = ReadFile(dir / s.items[0].tracks_csv);
  EXPECT_NE(item_csv.find("window_LA"), std::string::npos);
  EXPECT_NE(item_csv.find("auto_JA"), std::string::npos);
  // Auto's JA is the weighted sum of the two models' JA, frame by frame (the CSV's 4 decimals).
  const auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream in(text);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    return cells;
  };
  std::istringstream lines(item_csv);
  std::string line;
  std::getline(lines, line);
  const std::vector<std::string> header = split(line);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t paper_ja = column("labial_JA"), dominance_ja = column("baseline_JA"),
                    auto_ja = column("auto_JA");
  ASSERT_LT(std::max({paper_ja, dominance_ja, auto_ja}), header.size()) << line;
  std::size_t frames = 0;
  while (std::getline(lines, line)) {
    const std::vector<std::string> cells = split(line);
    const double expected =
        0.25 * std::stod(cells[paper_ja]) + 0.75 * std::stod(cells[dominance_ja]);
    EXPECT_NEAR(std::stod(cells[auto_ja]), expected, 1.5e-4) << line;
    ++frames;
  }
  EXPECT_GT(frames, 10u);
}

// Lip contact is a physical limit for every model, not only the paper's: what the dominance and
// window models predict below the speaker's closure is stopped there, and while the lips are in
// contact around a bilabial (the timing training measured) LA is at the closure, wherever they
// predict (ModelPredictor, the live stream, model selection's folds); nothing else changes.
TEST(ModelPredictor, EveryModelStopsLaAtTheSpeakersClosure) {
  const Inventory inventory = Inventory::Load("fr");
  std::vector<TrainingItem> items;
  const ReferenceSet refset = SetWithEveryModel(inventory, &items);
  ASSERT_TRUE(std::isfinite(refset.closure.la_mm));
  const double closure = refset.closure.la_mm;
  const ModelPredictor predictor(refset, inventory);
  const CohenMassaroModel dominance = CohenMassaroModel::FromData(refset.dominance);
  const WindowModel window(refset.window, inventory);
  ASSERT_FALSE(refset.closure.timing.empty());
  const ContactTiming& timing = refset.closure.timing;
  ASSERT_TRUE(std::isfinite(timing.closing_mm_per_s) && std::isfinite(timing.opening_mm_per_s));
  double raw_min = 1e300;
  std::size_t free = 0, in_contact = 0, opened = 0, bounded = 0;
  for (const TrainingItem& item : items) {
    const ParamTracks& m = item.params;
    const std::size_t n = m.num_frames();
    const ContactBounds bounds(ContactHolds(refset.closure, item.phones, inventory));
    for (SynthesisModel model : {SynthesisModel::kDominance, SynthesisModel::kWindow}) {
      const ParamTracks raw = model == SynthesisModel::kDominance
                                  ? dominance.Predict(item.phones, m.start_s, n, m.rate_hz)
                                  : window.Predict(item.phones, m.start_s, n, m.rate_hz);
      const ParamTracks held = predictor.Predict(model, item.phones, m.start_s, n, m.rate_hz);
      double raw_speed = 0.0, held_speed = 0.0;
      for (std::size_t f = 0; f < n; ++f) {
        const Eigen::Index i = static_cast<Eigen::Index>(f);
        const double opening = bounds.Opening(held.time(f));
        const double r = raw.values(i, 0), h = held.values(i, 0);
        raw_min = std::min(raw_min, r);
        EXPECT_GE(h, closure) << SynthesisModelName(model) << " " << item.id;
        if (!std::isfinite(opening)) {
          EXPECT_EQ(h, std::max(r, closure));
          ++free;
        } else if (opening == 0.0) {
          EXPECT_EQ(h, closure);
          ++in_contact;
          opened += r > closure + 0.5;
        } else {
          EXPECT_EQ(h, std::clamp(r, closure, closure + opening));
          bounded += r > closure + opening;
        }
        if (f > 0) {
          raw_speed = std::max(raw_speed, std::abs(r - raw.values(i - 1, 0)) * m.rate_hz);
          held_speed = std::max(held_speed, std::abs(h - held.values(i - 1, 0)) * m.rate_hz);
        }
        for (int p = 1; p < kNumLabialParams; ++p) EXPECT_EQ(held.values(i, p), raw.values(i, p));
      }
      // No snap: the lips move no faster than the model or the speaker's own lips.
      EXPECT_LE(held_speed,
                std::max({raw_speed, timing.closing_mm_per_s, timing.opening_mm_per_s}) + 1e-9);
    }
  }
  // The models do predict beyond contact here, open the lips during some contacts and faster
  // than the speaker around them, so every rule is exercised.
  EXPECT_LT(raw_min, closure - 0.1);
  EXPECT_GT(free, 100u);
  EXPECT_GT(in_contact, 20u);
  EXPECT_GT(opened, 0u);
  EXPECT_GT(bounded, 0u);
  // Without a measured closure, nothing is changed; a missing frame stays missing.
  ParamTracks t;
  t.rate_hz = 100;
  t.values = Eigen::MatrixXd::Constant(3, kNumLabialParams, -2.0);
  t.values(1, 0) = std::numeric_limits<double>::quiet_NaN();
  StopAtLipContact(ClosureMeasure(), &t);
  EXPECT_EQ(t.values(0, 0), -2.0);
  ClosureMeasure c;
  c.la_mm = 0.5;
  StopAtLipContact(c, &t);
  EXPECT_EQ(t.values(0, 0), 0.5);
  EXPECT_TRUE(std::isnan(t.values(1, 0)));
  EXPECT_EQ(t.values(2, 1), -2.0);
}

}  // namespace
}  // namespace labial
