#include "synthesis/cohen_massaro.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "synthesis/model_choice.h"
#include "synthesis/model_selection.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "training/training.h"

namespace labial {
namespace {

TEST(CohenMassaroOptions, DefaultsAreValid) {
  EXPECT_TRUE(CohenMassaroOptions().Check());
  CohenMassaroOptions bad;
  bad.max_frames = 0;
  EXPECT_FALSE(bad.Check());
}

// The fit's analytic Jacobian against central differences, on segments either side of t (both
// theta branches), with two resistant segments (the resistance products) and a shared centre.
TEST(CohenMassaro, AnalyticGradientMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double exponent : {1.0, 1.5}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<CohenMassaroSegment> segments;
      for (int s = 0; s < 6; ++s) {
        CohenMassaroSegment seg;
        seg.centre_s = 0.08 * s + 0.01 * u(rng);
        seg.phoneme.target = 10.0 * u(rng);
        seg.phoneme.log_alpha = 0.5 * u(rng);
        seg.phoneme.log_theta_anticipation = 3.0 + u(rng);
        seg.phoneme.log_theta_carryover = 3.0 + u(rng);
        seg.phoneme.offset_s = 0.02 * u(rng);
        seg.resistant = s == 1 || s == 4;
        seg.phoneme.resistance_logit = seg.resistant ? 2.0 * u(rng) : -20.0;
        segments.push_back(seg);
      }
      const double t = 0.2 + 0.03 * u(rng);
      std::vector<std::array<double, 6>> grad;
      CohenMassaroValue(segments, t, exponent, &grad);
      ASSERT_EQ(grad.size(), segments.size());
      for (std::size_t s = 0; s < segments.size(); ++s) {
        for (int k = 0; k < 6; ++k) {
          if (k == 5 && !segments[s].resistant) continue;
          auto field = [&](std::vector<CohenMassaroSegment>& v) -> double& {
            CohenMassaroPhoneme& p = v[s].phoneme;
            double* f[6] = {
                &p.target,   &p.log_alpha,       &p.log_theta_anticipation, &p.log_theta_carryover,
                &p.offset_s, &p.resistance_logit};
            return *f[k];
          };
          const double h = k == 4 ? 1e-7 : 1e-6;
          std::vector<CohenMassaroSegment> plus = segments, minus = segments;
          field(plus) += h;
          field(minus) -= h;
          const double numeric =
              (CohenMassaroValue(plus, t, exponent) - CohenMassaroValue(minus, t, exponent)) /
              (2.0 * h);
          EXPECT_NEAR(grad[s][k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
              << "segment " << s << " slot " << k << " exponent " << exponent;
        }
      }
    }
  }
}

// Blending alone cannot reach a closure between open vowels; the resistance term does.
TEST(CohenMassaro, ResistanceForcesTheClosure) {
  CohenMassaroPhoneme open;
  open.target = 15.0;
  CohenMassaroPhoneme closed;
  closed.target = 0.0;
  std::vector<CohenMassaroSegment> segments = {
      {0.0, open, false}, {0.1, closed, false}, {0.2, open, false}};
  const double blended = CohenMassaroValue(segments, 0.1, 1.0);
  segments[1].resistant = true;
  segments[1].phoneme.resistance_logit = 6.0;
  const double resisted = CohenMassaroValue(segments, 0.1, 1.0);
  EXPECT_GT(blended, 3.0);
  EXPECT_LT(resisted, 0.5);
}

// On a synthetic speaker's corpus the fit takes seconds at most, lowers the frame RMS, and the
// fitted model predicts held-out sentences with closures at the bilabials.
TEST(CohenMassaro, FitIsFastAndPredictsHeldOutSentences) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(31);
  const std::vector<TrainingItem> items = speaker.Corpus(16, 4, &rng);
  const ReferenceSet refset = speaker.Train(items);
  std::vector<TrainingItem> train, test;
  for (const TrainingItem& it : items) (it.split == Split::kTest ? test : train).push_back(it);
  CohenMassaroSummary summary;
  // CPU time of this process (the machine may be shared), one thread.
  const std::clock_t started = std::clock();
  const CohenMassaroModel model =
      CohenMassaroModel::Fit(train, refset, inventory, CohenMassaroOptions(), &summary);
  const double cpu_s = static_cast<double>(std::clock() - started) / CLOCKS_PER_SEC;
  std::printf("%s (%.2f s CPU)\n", summary.BriefReport().c_str(), cpu_s);
  EXPECT_LT(cpu_s, 10.0);
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_GT(summary.residuals[p], 100u);
    EXPECT_LT(summary.final_rms_mm[p], summary.initial_rms_mm[p]) << p;
  }
  EXPECT_TRUE(model.IsResistant(LabialParam::kLA, "p"));
  EXPECT_FALSE(model.IsResistant(LabialParam::kLA, "a"));
  double worst_closure = 0.0;
  int bilabials = 0;
  for (const TrainingItem& it : test) {
    const ParamTracks pred =
        model.Predict(it.phones, it.params.start_s, it.params.num_frames(), it.params.rate_hz);
    ASSERT_TRUE(pred.values.allFinite());
    for (const Phone& ph : it.phones.phones) {
      if (ph.pause || inventory.Get(ph.symbol).place != Place::kBilabial) continue;
      const auto f = static_cast<Eigen::Index>(
          std::lround((0.5 * (ph.start_s + ph.end_s) - pred.start_s) * pred.rate_hz));
      worst_closure =
          std::max(worst_closure, pred.values(f, 0) - speaker.Target(ph.symbol, LabialParam::kLA));
      ++bilabials;
    }
  }
  EXPECT_GT(bilabials, 0);
  EXPECT_LT(worst_closure, 4.0);
}

// The baseline starts from the phonemes' values on the measured clock: a set trained with lags
// (whose statistics are read each parameter's lag after the phones) and one trained without
// give the same dominance model, on a speaker whose movements come 40 ms after the phones.
TEST(CohenMassaro, TheFitDoesNotDependOnThePapersLag) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(31);
  std::vector<TrainingItem> items = speaker.Corpus(8, 2, &rng);
  for (TrainingItem& it : items) it.params = AdvanceTracks(it.params, {-0.04, -0.04, -0.04, -0.04});
  std::vector<TrainingItem> train;
  for (const TrainingItem& it : items) {
    if (it.split != Split::kTest) train.push_back(it);
  }
  TrainingOptions no_lag;
  no_lag.measure_lag = false;
  const ReferenceSet lagged =
      TrainReferenceSet(items, inventory, TrainingOptions(), {}, nullptr, nullptr);
  const ReferenceSet unlagged = TrainReferenceSet(items, inventory, no_lag, {}, nullptr, nullptr);
  ASSERT_GT(lagged.lag_s[1], 0.0);
  const PhonemeStats* a = lagged.FindStats("u", LabialParam::kPR);
  const PhonemeStats* b = unlagged.FindStats("u", LabialParam::kPR);
  ASSERT_TRUE(a != nullptr && b != nullptr);
  ASSERT_NE(a->all.centre_mean_mm, b->all.centre_mean_mm);  // the sets' statistics differ
  const DominanceModelData x =
      CohenMassaroModel::Fit(train, lagged, inventory, CohenMassaroOptions()).ToData();
  const DominanceModelData y =
      CohenMassaroModel::Fit(train, unlagged, inventory, CohenMassaroOptions()).ToData();
  for (int p = 0; p < kNumLabialParams; ++p) {
    ASSERT_EQ(x.phonemes[p].size(), y.phonemes[p].size());
    for (std::size_t k = 0; k < x.phonemes[p].size(); ++k) {
      EXPECT_EQ(x.phonemes[p][k].target_mm, y.phonemes[p][k].target_mm)
          << p << " " << x.phonemes[p][k].phoneme;
    }
  }
}

// Lip contact in the fit, on lips that meet before their aim (the synthetic speaker's LA 5 mm
// lower, stopped at its closure: every closure a plateau, as painted lips give). Fitted as the
// model stopped at contact, the training frames' error of the prediction stopped at contact
// (StopAtLipContact, as every prediction is) is lower than the plain fit's, held-out sentences
// hold their closed frames at contact more often, a bilabial's target lies beyond contact, and
// the other parameters are fitted as before.
TEST(CohenMassaro, LipContactInTheFitHoldsClosedLips) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(31);
  std::vector<TrainingItem> items = speaker.Corpus(16, 4, &rng);
  double lowest = std::numeric_limits<double>::infinity();
  for (const TrainingItem& it : items)
    lowest = std::min(lowest, it.params.values.col(0).minCoeff());
  for (TrainingItem& it : items) {
    it.params.values.col(0) = (it.params.values.col(0).array() - 5.0).max(lowest);
  }
  ReferenceSet refset = speaker.Train(items);
  std::vector<TrainingItem> train, test;
  for (const TrainingItem& it : items) (it.split == Split::kTest ? test : train).push_back(it);
  std::vector<const TrainingItem*> train_items;
  for (const TrainingItem& it : train) train_items.push_back(&it);
  refset.closure = MeasureClosure(train_items, inventory);
  ASSERT_TRUE(std::isfinite(refset.closure.la_mm));
  const double closure = refset.closure.la_mm;

  CohenMassaroOptions off;
  off.lip_contact = false;
  const CohenMassaroModel plain = CohenMassaroModel::Fit(train, refset, inventory, off);
  const CohenMassaroModel contact =
      CohenMassaroModel::Fit(train, refset, inventory, CohenMassaroOptions());

  // Over `set`: the RMS of LA stopped at contact, and the share of the closed frames (measured
  // within 0.5 mm of the closure) predicted within 0.1 mm.
  struct Scores {
    double rms_mm = 0.0;
    double held = 0.0;
  };
  const auto score = [&](const CohenMassaroModel& model, const std::vector<TrainingItem>& set) {
    double sse = 0.0;
    int frames = 0, closed = 0, held = 0;
    for (const TrainingItem& it : set) {
      ParamTracks pred =
          model.Predict(it.phones, it.params.start_s, it.params.num_frames(), it.params.rate_hz);
      StopAtLipContact(refset.closure, &pred);
      for (Eigen::Index f = 0; f < pred.values.rows(); ++f) {
        const double m = it.params.values(f, 0);
        if (!std::isfinite(m)) continue;
        const double e = pred.values(f, 0) - m;
        sse += e * e;
        ++frames;
        if (m > closure + 0.5) continue;
        ++closed;
        held += std::abs(e) <= 0.1 ? 1 : 0;
      }
    }
    const Scores out{std::sqrt(sse / std::max(frames, 1)),
                     static_cast<double>(held) / std::max(closed, 1)};
    std::printf("LA stopped at contact: rms %.3f mm, closed frames held %d of %d\n", out.rms_mm,
                held, closed);
    return out;
  };
  EXPECT_LT(score(contact, train).rms_mm, 0.8 * score(plain, train).rms_mm);
  EXPECT_GT(score(contact, test).held, score(plain, test).held + 0.05);

  double lowest_target = std::numeric_limits<double>::infinity();
  for (const char* bilabial : {"p", "b", "m"}) {
    const CohenMassaroPhoneme* ph = contact.Find(LabialParam::kLA, bilabial);
    if (ph != nullptr) lowest_target = std::min(lowest_target, ph->target);
  }
  EXPECT_LT(lowest_target, closure - 1.0);
  for (LabialParam p : {LabialParam::kPR, LabialParam::kST, LabialParam::kJA}) {
    for (const char* symbol : {"p", "a", "i", "u", "s", "l"}) {
      const CohenMassaroPhoneme* a = plain.Find(p, symbol);
      const CohenMassaroPhoneme* b = contact.Find(p, symbol);
      ASSERT_TRUE(a != nullptr && b != nullptr) << symbol;
      EXPECT_EQ(a->target, b->target) << symbol;
    }
  }
  EXPECT_NE(CohenMassaroOptions().ToMap(), off.ToMap());
}
}  // namespace
}  // namespace labial
