#include "training/sigmoid_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "training/sigmoid_cost.h"

namespace labial {
namespace {

TransitionSamples Generate(const Sigmoid& s, double w0, double w1, double rate_hz, double noise_mm,
                           std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, noise_mm);
  TransitionSamples out;
  out.window_begin_s = w0;
  out.window_end_s = w1;
  for (double t = w0; t <= w1 + 1e-12; t += 1.0 / rate_hz) {
    out.t.push_back(t);
    out.v.push_back(s.Eval(t) + (noise_mm > 0 ? noise(*rng) : 0.0));
  }
  return out;
}

// Relative Jacobian tolerance: Ridders' numeric derivatives of saturated terms (s ~ 1e-7) carry
// relative errors near 1e-6; a wrong derivative is off by far more.
constexpr double kTolerance = 1e-5;

TEST(SigmoidFitOptions, DefaultsAreValid) { EXPECT_TRUE(SigmoidFitOptions().Check()); }

TEST(SigmoidFitOptions, RejectsNonPositiveRate) {
  SigmoidFitOptions o;
  o.min_c_per_s = 0.0;
  EXPECT_FALSE(o.Check());
}

TEST(Sigmoid, EvalMatchesEquationOne) {
  const Sigmoid s{2.0, 10.0, 50.0, 0.3};
  EXPECT_DOUBLE_EQ(s.Eval(0.3), 6.0);
  EXPECT_NEAR(s.Eval(-10.0), 2.0, 1e-9);
  EXPECT_NEAR(s.Eval(10.0), 10.0, 1e-9);
  EXPECT_NEAR(s.Eval(0.32), 2.0 + 8.0 / (1.0 + std::exp(-1.0)), 1e-12);
  // Derivative against a central difference.
  const double h = 1e-6;
  EXPECT_NEAR(s.Derivative(0.31), (s.Eval(0.31 + h) - s.Eval(0.31 - h)) / (2 * h), 1e-4);
}

TEST(SigmoidResidual, GradientCheckerAcceptsAnalyticJacobian) {
  std::mt19937 rng(59);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // GradientChecker differentiates with Ridders' method; its default first step (1 % of the
  // parameter) spans most of a fast sigmoid's rise (1/c ~ 10 ms), so start it well below 1/c.
  ceres::NumericDiffOptions numeric;
  numeric.ridders_relative_initial_step_size = 1e-4;
  for (int trial = 0; trial < 50; ++trial) {
    const double t = 0.5 + 0.2 * u(rng), v = 5.0 * u(rng);
    std::unique_ptr<ceres::CostFunction> cost(
        internal::SigmoidResidual::Create(t, v, -std::numeric_limits<double>::infinity()));
    double p[4] = {3.0 * u(rng), 8.0 + 3.0 * u(rng), 60.0 + 50.0 * u(rng), 0.5 + 0.05 * u(rng)};
    const double* params[1] = {p};
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(cost.get(), no_manifolds, numeric);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kTolerance, &results)) << results.error_log;
  }
}

TEST(SigmoidResidual, GradientCheckerRejectsWrongJacobian) {
  // The check itself can fail: a residual whose c derivative is off by 10 % is refused.
  class Wrong final : public ceres::SizedCostFunction<1, 4> {
   public:
    bool Evaluate(double const* const* p, double* r, double** j) const override {
      internal::SigmoidResidual good(0.52, 3.0, -std::numeric_limits<double>::infinity());
      if (!good.Evaluate(p, r, j)) return false;
      if (j != nullptr && j[0] != nullptr) j[0][2] *= 1.1;
      return true;
    }
  } wrong;
  double p[4] = {1.0, 9.0, 60.0, 0.5};
  const double* params[1] = {p};
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(&wrong, no_manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  EXPECT_FALSE(checker.Probe(params, kTolerance, &results));
}

TEST(FitSigmoid, RecoversParametersUnderNoise) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double range = 20.0;
  for (int trial = 0; trial < 40; ++trial) {
    const double w0 = 0.1, w1 = 0.1 + 0.15 + 0.25 * u(rng);
    Sigmoid truth{2.0 + 4.0 * u(rng), 12.0 + 6.0 * u(rng), 30.0 + 120.0 * u(rng),
                  w0 + (0.3 + 0.4 * u(rng)) * (w1 - w0)};
    if (trial % 2 == 1) std::swap(truth.vi, truth.vf);  // falling transitions too
    const TransitionSamples samples = Generate(truth, w0, w1, 120.0, 0.1, &rng);
    const SigmoidFit fit = FitSigmoid(samples, range, SigmoidFitOptions());
    ASSERT_TRUE(fit.accepted) << fit.reason;
    EXPECT_FALSE(fit.flat);
    EXPECT_NEAR(fit.sigmoid.vi, truth.vi, 0.3) << trial;
    EXPECT_NEAR(fit.sigmoid.vf, truth.vf, 0.3) << trial;
    EXPECT_NEAR(fit.sigmoid.c, truth.c, 0.15 * truth.c) << trial;
    EXPECT_NEAR(fit.sigmoid.t0, truth.t0, 0.004) << trial;
    EXPECT_LT(fit.rms_mm, 0.15);  // the noise level
    EXPECT_NEAR(fit.rms_percent, 100.0 * fit.rms_mm / range, 1e-9);
  }
}

// A release from a closure whose virtual movement starts beyond lip contact (0 mm): the samples
// are max(Sig, 0). With the floor, the fit recovers the virtual sigmoid, which the stopped samples
// fit better; fitted as they are, the levels stay at contact.
TEST(FitSigmoid, AFloorFitsTheVirtualMovementThatContactStops) {
  std::mt19937 rng(13);
  const double range = 20.0, w0 = 0.1, w1 = 0.3;
  for (int trial = 0; trial < 10; ++trial) {
    const Sigmoid truth{-3.0 - 0.2 * trial, 10.0, 60.0 + 4.0 * trial, 0.19 + 0.002 * trial};
    TransitionSamples samples = Generate(truth, w0, w1, 120.0, 0.0, &rng);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (double& v : samples.v) v = std::max(v, 0.0) + noise(rng);
    const SigmoidFit plain = FitSigmoid(samples, range, SigmoidFitOptions());
    samples.floor_mm = 0.0;
    const SigmoidFit virtual_fit = FitSigmoid(samples, range, SigmoidFitOptions());
    ASSERT_TRUE(plain.accepted) << plain.reason;
    ASSERT_TRUE(virtual_fit.accepted) << virtual_fit.reason;
    // The depth beyond contact is the least determined level (the samples there are stopped).
    EXPECT_NEAR(virtual_fit.sigmoid.vi, truth.vi, 1.5) << trial;
    EXPECT_GT(plain.sigmoid.vi, -1.0) << trial;
    EXPECT_NEAR(virtual_fit.sigmoid.vf, truth.vf, 0.2) << trial;
    EXPECT_NEAR(virtual_fit.sigmoid.c, truth.c, 0.3 * truth.c) << trial;
    EXPECT_NEAR(virtual_fit.sigmoid.t0, truth.t0, 0.006) << trial;
    EXPECT_LT(virtual_fit.rms_mm, 0.08) << trial;  // the noise level, stopped at contact
    EXPECT_GT(plain.rms_mm, 1.5 * virtual_fit.rms_mm) << trial;
  }
  // The virtual depth is bounded (SigmoidFitOptions::max_virtual_percent of range below it).
  SigmoidFitOptions shallow;
  shallow.max_virtual_percent = 5.0;
  TransitionSamples samples = Generate({-8.0, 10.0, 60.0, 0.2}, w0, w1, 120.0, 0.0, &rng);
  for (double& v : samples.v) v = std::max(v, 0.0);
  samples.floor_mm = 0.0;
  const SigmoidFit bounded = FitSigmoid(samples, range, shallow);
  ASSERT_TRUE(bounded.accepted) << bounded.reason;
  EXPECT_GE(bounded.sigmoid.vi, -1.0 - 1e-9);
}

TEST(FitSigmoid, RobustLossResistsOutliers) {
  std::mt19937 rng(11);
  const Sigmoid truth{0.0, 10.0, 80.0, 0.3};
  TransitionSamples samples = Generate(truth, 0.15, 0.45, 120.0, 0.05, &rng);
  // Three samples of a sensor glitch, 8 mm off.
  samples.v[10] += 8.0;
  samples.v[11] += 8.0;
  samples.v[25] -= 8.0;
  SigmoidFitOptions options;
  options.max_rms_percent = 50.0;
  const SigmoidFit robust = FitSigmoid(samples, 20.0, options);
  options.loss = RobustLoss::kNone;
  const SigmoidFit plain = FitSigmoid(samples, 20.0, options);
  ASSERT_TRUE(robust.accepted) << robust.reason;
  ASSERT_TRUE(plain.accepted) << plain.reason;
  EXPECT_NEAR(robust.sigmoid.t0, truth.t0, 0.003);
  EXPECT_NEAR(robust.sigmoid.vf, truth.vf, 0.2);
  EXPECT_LT(std::abs(robust.sigmoid.c - truth.c), std::abs(plain.sigmoid.c - truth.c));
}

TEST(FitSigmoid, FlatTransitionKeepsLevelsAndHoldsRate) {
  std::mt19937 rng(3);
  TransitionSamples samples = Generate(Sigmoid{5.0, 5.1, 50.0, 0.2}, 0.1, 0.3, 120.0, 0.05, &rng);
  const SigmoidFit fit = FitSigmoid(samples, 20.0, SigmoidFitOptions());
  ASSERT_TRUE(fit.accepted) << fit.reason;
  EXPECT_TRUE(fit.flat);
  EXPECT_NEAR(fit.sigmoid.vi, 5.0, 0.15);
  EXPECT_NEAR(fit.sigmoid.vf, 5.1, 0.15);
  EXPECT_DOUBLE_EQ(fit.sigmoid.c, SigmoidFitOptions().flat_c_per_s);
  EXPECT_DOUBLE_EQ(fit.sigmoid.t0, 0.2);
}

TEST(FitSigmoid, RejectsPoorFitWithReason) {
  // A dip-and-return (a gesture on top of a flat vowel-to-vowel transition) is not a sigmoid.
  TransitionSamples samples;
  samples.window_begin_s = 0.0;
  samples.window_end_s = 0.3;
  for (int i = 0; i <= 36; ++i) {
    const double t = i / 120.0;
    samples.t.push_back(t);
    samples.v.push_back(10.0 - 9.0 * std::exp(-std::pow((t - 0.15) / 0.04, 2)) +
                        (t > 0.2 ? 4.0 : 0.0));
  }
  const SigmoidFit fit = FitSigmoid(samples, 10.0, SigmoidFitOptions());
  EXPECT_FALSE(fit.accepted);
  EXPECT_NE(fit.reason.find("RMS fit error"), std::string::npos) << fit.reason;
}

TEST(FitSigmoid, RejectsTooFewSamplesAndGaps) {
  TransitionSamples few;
  few.window_begin_s = 0.0;
  few.window_end_s = 0.02;
  few.t = {0.0, 0.01, 0.02};
  few.v = {1.0, 2.0, 3.0};
  SigmoidFit fit = FitSigmoid(few, 10.0, SigmoidFitOptions());
  EXPECT_FALSE(fit.accepted);
  EXPECT_NE(fit.reason.find("fewer than"), std::string::npos) << fit.reason;

  std::mt19937 rng(1);
  TransitionSamples gappy = Generate(Sigmoid{0, 10, 60, 0.2}, 0.1, 0.3, 120.0, 0.0, &rng);
  for (std::size_t i = 0; i < gappy.v.size() * 3 / 4; ++i) gappy.v[i] = std::nan("");
  fit = FitSigmoid(gappy, 10.0, SigmoidFitOptions());
  EXPECT_FALSE(fit.accepted);
  EXPECT_NE(fit.reason.find("gaps"), std::string::npos) << fit.reason;
}

TEST(FitSigmoid, RejectsMovementOutsideWindowWhenAskedTo) {
  // The movement happens after the window: the data in the window rise only at its very end.
  std::mt19937 rng(5);
  TransitionSamples s = Generate(Sigmoid{0.0, 10.0, 100.0, 0.39}, 0.1, 0.38, 120.0, 0.02, &rng);
  SigmoidFitOptions options;
  options.edge_fits_as_flat = false;
  const SigmoidFit fit = FitSigmoid(s, 10.0, options);
  EXPECT_FALSE(fit.accepted);
  EXPECT_FALSE(fit.at_edge);
  EXPECT_NE(fit.reason.find("edge"), std::string::npos) << fit.reason;
}

TEST(FitSigmoid, AMovementCentredOutsideTheWindowKeepsItsLevelsAsAFlatFit) {
  // A vowel still being approached at its centre (the window's start): the window holds the
  // decaying tail of a movement centred before it, as a V C V logatom's PR does on a damped
  // speaker. The free fit's t0 falls at the window's start; the data say where the transition
  // starts and ends, not its c or t0.
  TransitionSamples s;
  s.window_begin_s = 0.30;
  s.window_end_s = 0.52;
  for (int i = 0; i <= 26; ++i) {
    const double t = 0.30 + i / 120.0;
    s.t.push_back(t);
    s.v.push_back(-1.14 + 0.64 * std::exp(-(t - 0.30) / 0.04));
  }
  const double range_mm = 12.0;
  const SigmoidFit fit = FitSigmoid(s, range_mm, SigmoidFitOptions());
  ASSERT_TRUE(fit.accepted) << fit.reason;
  EXPECT_TRUE(fit.flat);
  EXPECT_TRUE(fit.at_edge);
  EXPECT_DOUBLE_EQ(fit.sigmoid.c, SigmoidFitOptions().flat_c_per_s);
  EXPECT_DOUBLE_EQ(fit.sigmoid.t0, 0.41);
  // The levels are those of the window's two halves: the end at the approached value, the
  // start above it, towards where the movement came from.
  EXPECT_NEAR(fit.sigmoid.vf, -1.14, 0.05);
  EXPECT_GT(fit.sigmoid.vi, -1.0);
  EXPECT_LT(fit.sigmoid.vi, -0.5);
  EXPECT_LT(fit.rms_percent, SigmoidFitOptions().max_rms_percent);

  // The same data rejected, as before, when asked to.
  SigmoidFitOptions reject;
  reject.edge_fits_as_flat = false;
  const SigmoidFit rejected = FitSigmoid(s, range_mm, reject);
  EXPECT_FALSE(rejected.accepted);
  EXPECT_NE(rejected.reason.find("edge"), std::string::npos) << rejected.reason;

  // A flat fit for its small amplitude is not at the edge.
  std::mt19937 rng(3);
  const SigmoidFit small =
      FitSigmoid(Generate(Sigmoid{5.0, 5.1, 50.0, 0.2}, 0.1, 0.3, 120.0, 0.05, &rng), 20.0,
                 SigmoidFitOptions());
  EXPECT_TRUE(small.flat);
  EXPECT_FALSE(small.at_edge);
}

TEST(MergeFits, MeansAndSpreadOfRelativeT0) {
  ReferenceKey key{LabialParam::kPR, {"i", "k", "y"}};
  std::vector<KeyedFit> fits(2);
  fits[0].item_id = "vcv_iky_1";
  fits[0].fit.accepted = true;
  fits[0].fit.sigmoid = Sigmoid{1.0, 9.0, 40.0, 0.25};  // A = 0.2, B = 0.3: fraction 0.5
  fits[0].fit.num_samples = 30;
  fits[0].fit.rms_percent = 1.0;
  fits[0].end_of_first_s = 0.2;
  fits[0].onset_of_last_s = 0.3;
  fits[1].item_id = "vcv_iky_2";
  fits[1].fit.accepted = true;
  fits[1].fit.sigmoid = Sigmoid{3.0, 11.0, 60.0, 1.16};  // A = 1.1, B = 1.3: fraction 0.3
  fits[1].fit.num_samples = 40;
  fits[1].fit.rms_percent = 2.0;
  fits[1].end_of_first_s = 1.1;
  fits[1].onset_of_last_s = 1.3;
  const ReferenceSigmoid ref = MergeFits(key, fits);
  EXPECT_DOUBLE_EQ(ref.vi, 2.0);
  EXPECT_DOUBLE_EQ(ref.vf, 10.0);
  EXPECT_DOUBLE_EQ(ref.c, 50.0);
  EXPECT_NEAR(ref.t0.t0_fraction, 0.4, 1e-12);
  EXPECT_NEAR(ref.t0.t0_offset_s, 0.055, 1e-12);
  EXPECT_NEAR(ref.t0.gap_s, 0.15, 1e-12);
  EXPECT_NEAR(ref.vi_sd, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(ref.c_sd, std::sqrt(200.0), 1e-12);
  EXPECT_NEAR(ref.t0_fraction_sd, std::sqrt(0.02), 1e-12);
  EXPECT_EQ(ref.num_samples, 70u);
  EXPECT_EQ(ref.num_recordings(), 2u);
  EXPECT_DOUBLE_EQ(ref.rms_percent, 1.5);
  EXPECT_DOUBLE_EQ(ref.max_rms_percent, 2.0);
  // Temporal adaptation: the centre keeps its relative place in a sentence.
  const Sigmoid placed = ref.ToSigmoid(2.0, 2.5);
  EXPECT_NEAR(placed.t0, 2.2, 1e-12);
}

}  // namespace
}  // namespace labial
