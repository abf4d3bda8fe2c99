#include "synthesis/window_model.h"

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/metrics.h"
#include "synthesis/model_choice.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

std::vector<const TrainingItem*> TrainSplit(const std::vector<TrainingItem>& items) {
  std::vector<const TrainingItem*> out;
  for (const TrainingItem& item : items) {
    if (item.split == Split::kTrain) out.push_back(&item);
  }
  return out;
}

// Pooled RMSE of `predict` over the test split, per parameter, mm.
template <typename F>
std::array<double, kNumLabialParams> TestRmse(const std::vector<TrainingItem>& items, F predict) {
  std::array<AgreementAccumulator, kNumLabialParams> acc;
  for (const TrainingItem& item : items) {
    if (item.split != Split::kTest) continue;
    const ParamTracks& m = item.params;
    const ParamTracks y = predict(item);
    for (int p = 0; p < kNumLabialParams; ++p) acc[p].Add(y.values.col(p), m.values.col(p));
  }
  std::array<double, kNumLabialParams> out{};
  for (int p = 0; p < kNumLabialParams; ++p) out[p] = acc[p].Result(1.0).rmse_mm;
  return out;
}

// Options of one candidate: context K, output L, ridge lambda.
WindowModelOptions OneCandidate(int k, int l, double ridge) {
  WindowModelOptions options;
  options.context_steps = {k};
  options.output_steps = {l};
  options.ridge = {ridge};
  return options;
}

TEST(WindowModelOptions, DefaultsAreValid) { EXPECT_TRUE(WindowModelOptions().Check()); }

TEST(WindowModelOptions, RejectsEmptyCandidatesAndNonPositiveRidge) {
  WindowModelOptions o;
  o.ridge = {0.0};
  EXPECT_FALSE(o.Check());
  o = WindowModelOptions();
  o.context_steps.clear();
  EXPECT_FALSE(o.Check());
  o = WindowModelOptions();
  o.step_s = 0.0;
  EXPECT_FALSE(o.Check());
}

// The features come from the inventory: /p/ is a voiceless bilabial plosive, /u/ a close back
// rounded vowel; a time outside the phones is a pause; the position runs across the phone.
TEST(WindowFeatures, FromTheInventory) {
  const Inventory inventory = Inventory::Load("fr");
  const WindowFeatures features(inventory);
  const std::vector<std::string> names = features.Names();
  ASSERT_EQ(names[WindowFeatures::kPosition], "position");
  ASSERT_EQ(names[WindowFeatures::kDuration], "duration");
  const auto index = [&](const std::string& name) {
    return static_cast<Eigen::Index>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const Eigen::MatrixXd& s = features.Static();
  const auto p = inventory.Index("p"), u = inventory.Index("u");
  EXPECT_EQ(s(p, index("place=bilabial")), 1.0);
  EXPECT_EQ(s(p, index("manner=plosive")), 1.0);
  EXPECT_EQ(s(p, index("voiced")), 0.0);
  EXPECT_EQ(s(p, index("consonant")), 1.0);
  EXPECT_EQ(s(u, index("rounded")), 1.0);
  EXPECT_EQ(s(u, index("openness")), 0.0);
  EXPECT_EQ(s(u, index("backness")), 1.0);
  EXPECT_EQ(s(inventory.Index("a"), index("openness")), 1.0);
  EXPECT_EQ(s(features.PauseCode(), index("pause")), 1.0);
  EXPECT_EQ(s(p, index("phoneme=p")), 1.0);
  EXPECT_EQ(s(p, index("phoneme=b")), 0.0);
  EXPECT_EQ(features.Size(), static_cast<int>(names.size()));

  std::vector<Phone> phones = {{0.1, 0.2, "a", false, "a"}, {0.2, 0.3, "p", false, "p"}};
  EXPECT_EQ(features.At(phones, 0.05).code, features.PauseCode());
  EXPECT_EQ(features.At(phones, 0.35).code, features.PauseCode());
  const WindowFeatures::Cell c = features.At(phones, 0.225);
  EXPECT_EQ(c.code, p);
  EXPECT_NEAR(c.position, 0.25, 1e-9);
  EXPECT_NEAR(c.duration, 1.0, 1e-9);
  phones[1].symbol = "not-a-phoneme";
  EXPECT_THROW(features.At(phones, 0.25), DataError);
}

TEST(ItemFolds, DealsSentencesRoundRobinByIdAndLeavesLogatomsOut) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(3);
  const std::vector<TrainingItem> items = speaker.Corpus(7, 0, &rng);
  const std::vector<const TrainingItem*> train = TrainSplit(items);
  const std::vector<int> folds = ItemFolds(train, 3);
  std::array<int, 3> count{};
  for (std::size_t i = 0; i < train.size(); ++i) {
    if (train[i]->category == ItemCategory::kSentence) {
      ASSERT_GE(folds[i], 0);
      ++count[folds[i]];
    } else {
      EXPECT_EQ(folds[i], -1) << train[i]->id;
    }
  }
  EXPECT_EQ(count, (std::array<int, 3>{3, 2, 2}));
}

// On a synthetic speaker, the model fitted on the training split predicts the held-out test
// sentences far better than the parameter's mean, and the cross-validation prefers context over
// none (coarticulation spans neighbouring phones).
TEST(WindowModel, LearnsCoarticulationAndPredictsHeldOutSentences) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(11);
  const std::vector<TrainingItem> items = speaker.Corpus(16, 4, &rng);
  const std::vector<const TrainingItem*> train = TrainSplit(items);
  WindowModelOptions options;
  options.context_steps = {0, 6};
  options.output_steps = {0, 2};
  options.ridge = {1e-4, 1e-2};
  WindowModelSummary summary;
  const WindowModelData data =
      FitWindowModel(train, ItemFolds(train, 3), 3, inventory, options, &summary);
  std::printf("%s", summary.BriefReport().c_str());
  ASSERT_TRUE(data.fitted);
  EXPECT_EQ(summary.candidates.size(), 8u);
  for (int p = 0; p < kNumLabialParams; ++p) {
    ASSERT_TRUE(data.params[p].fitted);
    EXPECT_EQ(data.params[p].context_steps, 6) << p;
    const WindowCandidate& chosen = summary.candidates[summary.chosen[p]];
    for (const WindowCandidate& c : summary.candidates) {
      EXPECT_LE(chosen.sse_mm2[p] / chosen.frames[p], c.sse_mm2[p] / c.frames[p] + 1e-12);
    }
  }
  const WindowModel model(data, inventory);
  const auto rmse = TestRmse(items, [&](const TrainingItem& item) {
    return model.Predict(item.phones, item.params.start_s, item.params.num_frames(),
                         item.params.rate_hz);
  });
  // The mean predictor: each parameter's training mean.
  const auto mean_rmse = TestRmse(items, [&](const TrainingItem& item) {
    ParamTracks y = item.params;
    for (int p = 0; p < kNumLabialParams; ++p) {
      y.values.col(p).setConstant(0.5 * (data.params[p].min_mm + data.params[p].max_mm));
    }
    return y;
  });
  for (int p = 0; p < kNumLabialParams; ++p) {
    std::printf("%s: window %.3f mm, constant %.3f mm\n",
                LabialParamName(static_cast<LabialParam>(p)), rmse[p], mean_rmse[p]);
    EXPECT_LT(rmse[p], 0.5 * mean_rmse[p]) << p;
  }
}

// The held-out LA stops at each fold's lip contact before its error is counted, as synthesis stops
// it; nothing else changes. With a contact far above every lip opening, each held-out LA frame is
// scored at the contact itself; the other parameters' errors are the same to the bit. The held-out
// predictions (for auto's weights) stay virtual.
TEST(WindowModel, HeldOutLaStopsAtEachFoldsLipContact) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(11);
  const std::vector<TrainingItem> items = speaker.Corpus(9, 0, &rng);
  const std::vector<const TrainingItem*> train = TrainSplit(items);
  const WindowModelOptions options = OneCandidate(2, 0, 1e-3);
  const std::vector<int> folds = ItemFolds(train, 3);
  WindowModelSummary free, stopped;
  std::vector<ParamTracks> free_held, stopped_held;
  FitWindowModel(train, folds, 3, inventory, options, &free, &free_held);
  FitWindowModel(train, folds, 3, inventory, options, &stopped, &stopped_held, {1e3, 1e3, 1e3});
  ASSERT_EQ(free.candidates.size(), 1u);
  const WindowCandidate &a = free.candidates[0], &b = stopped.candidates[0];
  double expected = 0.0;  // sum over the held-out frames of (1000 - measured LA)^2
  for (std::size_t i = 0; i < train.size(); ++i) {
    if (folds[i] < 0) continue;
    for (Eigen::Index f = 0; f < train[i]->params.values.rows(); ++f) {
      const double m = train[i]->params.values(f, 0);
      if (std::isfinite(m)) expected += (1e3 - m) * (1e3 - m);
    }
  }
  EXPECT_NEAR(b.sse_mm2[0], expected, 1e-9 * expected);
  EXPECT_GT(b.sse_mm2[0], 100.0 * a.sse_mm2[0]);
  for (int p = 1; p < kNumLabialParams; ++p) EXPECT_EQ(b.sse_mm2[p], a.sse_mm2[p]) << p;
  ASSERT_EQ(free_held.size(), stopped_held.size());
  for (std::size_t i = 0; i < free_held.size(); ++i) {
    EXPECT_TRUE(free_held[i].values == stopped_held[i].values) << i;
  }
  EXPECT_THROW(FitWindowModel(train, folds, 3, inventory, options, nullptr, nullptr, {0.0}),
               UsageError);
}

// The averaged window is one filter over time: at the training step it equals the explicit mean
// of the 2L + 1 windows that cover a frame, and it is the same function of time on any grid.
TEST(WindowModel, AveragesOverlappingWindowsOnAnyGrid) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(5);
  const std::vector<TrainingItem> items = speaker.Corpus(4, 0, &rng);
  const std::vector<const TrainingItem*> train = TrainSplit(items);
  const WindowModelOptions options = OneCandidate(2, 2, 1e-3);
  const WindowModelData data =
      FitWindowModel(train, std::vector<int>(train.size(), -1), 0, inventory, options);
  const WindowParamModel& m = data.params[1];  // PR
  ASSERT_EQ(m.output_steps, 2);
  const WindowModel model(data, inventory);
  const WindowFeatures features(inventory);
  const PhoneSequence phones = speaker.Phones({"a", "p", "u", "i", "S", "a"});
  // Off the phone boundaries, where times computed two ways may round to either side.
  const double step = data.step_s, start = phones.phones.front().start_s + 0.00137;
  const int n = 40;
  const ParamTracks fine = model.Predict(phones, start, 2 * n, 2.0 / step);
  const ParamTracks coarse = model.Predict(phones, start, n, 1.0 / step);
  const int f = features.Size(), k = m.context_steps, l_max = m.output_steps;
  for (int i = 0; i < n; ++i) {
    const double t = start + i * step;
    // The explicit mean of the windows centred at t - l step, output l.
    double sum = 0.0;
    for (int l = -l_max; l <= l_max; ++l) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero((2 * k + 1) * f + 1);
      for (int j = -k; j <= k; ++j) {
        const WindowFeatures::Cell c = features.At(phones.phones, t - l * step + j * step);
        x.segment((j + k) * f, f) = features.Static().row(c.code).transpose();
        x((j + k) * f + WindowFeatures::kPosition) = c.position;
        x((j + k) * f + WindowFeatures::kDuration) = c.duration;
      }
      x(x.size() - 1) = 1.0;
      sum += x.dot(m.weights.col(l + l_max));
    }
    const double expected = std::clamp(sum / (2 * l_max + 1), m.min_mm, m.max_mm);
    EXPECT_NEAR(coarse.values(i, 1), expected, 1e-9) << i;
    EXPECT_NEAR(fine.values(2 * i, 1), coarse.values(i, 1), 1e-12) << i;
  }
}

// Both stored models come back from the reference set's HDF5 predicting the very same values.
TEST(WindowModel, StoredModelsRoundTripThroughTheReferenceSet) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(9);
  const std::vector<TrainingItem> items = speaker.Corpus(6, 1, &rng);
  ReferenceSet set = speaker.Train(items);
  const std::vector<const TrainingItem*> train = TrainSplit(items);
  std::vector<TrainingItem> train_copies;
  for (const TrainingItem* item : train) train_copies.push_back(*item);
  const CohenMassaroModel dominance =
      CohenMassaroModel::Fit(train_copies, set, inventory, CohenMassaroOptions());
  set.dominance = dominance.ToData();
  set.window =
      FitWindowModel(train, std::vector<int>(train.size(), -1), 0, inventory, WindowModelOptions());
  set.choice.decided = true;
  set.choice.mix = ModelMix::Single({SynthesisModel::kWindow, SynthesisModel::kDominance,
                                     SynthesisModel::kPaper, SynthesisModel::kWindow});
  labial::testing::TempDir dir;
  WriteReferenceSet(dir / "s.h5", set);
  const ReferenceSet back = ReadReferenceSet(dir / "s.h5");
  ASSERT_TRUE(back.dominance.fitted);
  ASSERT_TRUE(back.window.fitted);
  EXPECT_EQ(back.choice.mix.weight, set.choice.mix.weight);
  const PhoneSequence phones = speaker.Phones({"a", "p", "u", "i", "m", "a"});
  const double start = phones.phones.front().start_s;
  const ModelPredictor before(set, inventory), after(back, inventory);
  for (ModelRequest r : {ModelRequest::kPaper, ModelRequest::kDominance, ModelRequest::kWindow,
                         ModelRequest::kAuto}) {
    const ParamTracks a = before.Predict(r, phones, start, 90, 120.0);
    const ParamTracks b = after.Predict(r, phones, start, 90, 120.0);
    ASSERT_EQ(a.values.size(), b.values.size());
    EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), sizeof(double) * a.values.size()), 0)
        << ModelRequestName(r);
  }
  // The dominance model from the set predicts as the fitted one (at lip contact, as every model's
  // prediction is).
  ParamTracks fitted = dominance.Predict(phones, start, 90, 120.0);
  ApplyLipContact(back.closure, phones, inventory, &fitted);
  const ParamTracks stored = after.Predict(SynthesisModel::kDominance, phones, start, 90, 120.0);
  EXPECT_TRUE(fitted.values.isApprox(stored.values, 0.0) || fitted.values == stored.values);
  // auto takes each parameter from its chosen model.
  const ParamTracks automatic = after.Predict(ModelRequest::kAuto, phones, start, 90, 120.0);
  const ParamTracks window = after.Predict(SynthesisModel::kWindow, phones, start, 90, 120.0);
  EXPECT_EQ(automatic.values.col(0), window.values.col(0));
  EXPECT_EQ(automatic.values.col(1), stored.values.col(1));

  // An older set (no models) synthesises with the paper's model under auto, and says it has no
  // window model when one is asked for.
  ReferenceSet old = set;
  old.dominance = DominanceModelData();
  old.window = WindowModelData();
  old.choice = ModelChoice();
  const ModelPredictor legacy(old, inventory);
  EXPECT_EQ(legacy.Resolve(ModelRequest::kAuto).weight,
            ModelMix::Single(SynthesisModel::kPaper).weight);
  EXPECT_THROW(legacy.Resolve(ModelRequest::kWindow), UsageError);
}

}  // namespace
}  // namespace labial
