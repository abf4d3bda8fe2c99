#include "core/numerics/smoothing_spline.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Data {
  Eigen::VectorXd x, y, w;
};

// Non-uniform abscissae on [0, span], a smooth signal plus seeded noise, weights in [0.5, 2].
Data MakeData(int n, double span, unsigned seed, bool weights) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  Data d;
  d.x.resize(n);
  d.y.resize(n);
  d.w = Eigen::VectorXd::Ones(n);
  double t = 0.0;
  for (int i = 0; i < n; ++i) {
    t += 0.3 + uni(rng);
    d.x[i] = t;
  }
  d.x *= span / t;
  for (int i = 0; i < n; ++i) {
    const double u = d.x[i] * 20.0 / span;
    d.y[i] = std::sin(u) + 0.5 * std::cos(2.3 * u) + noise(rng);
    if (weights) d.w[i] = 0.5 + 1.5 * uni(rng);
  }
  return d;
}

// Smoothed results are fingerprinted with ToMap() (pipeline stamps): every option shows in it.
TEST(ResampleOptions, ToMapChangesWithEachOption) {
  const std::map<std::string, std::string> reference = ResampleOptions().ToMap();
  const std::vector<std::pair<std::string, std::function<void(ResampleOptions&)>>> changes = {
      {"max_gap_s", [](ResampleOptions& o) { o.max_gap_s = 0.5; }},
      {"spline.degree", [](ResampleOptions& o) { o.spline.degree = 5; }},
      {"spline.lam", [](ResampleOptions& o) { o.spline.lam = 1e-3; }},
      {"spline.gcv_log10_min", [](ResampleOptions& o) { o.spline.gcv_log10_min = -5; }},
      {"spline.gcv_log10_max", [](ResampleOptions& o) { o.spline.gcv_log10_max = 9; }},
      {"spline.gcv_grid_step", [](ResampleOptions& o) { o.spline.gcv_grid_step = 0.5; }},
      {"spline.gcv_tolerance", [](ResampleOptions& o) { o.spline.gcv_tolerance = 1e-6; }},
  };
  ASSERT_EQ(changes.size(), reference.size());
  for (const auto& [key, change] : changes) {
    ResampleOptions options;
    change(options);
    ASSERT_TRUE(reference.count(key)) << key;
    EXPECT_NE(options.ToMap().at(key), reference.at(key)) << key;
  }
}

TEST(SmoothingSplineOptions, DefaultsAreValid) {
  EXPECT_TRUE(SmoothingSplineOptions().Check());
  EXPECT_TRUE(ResampleOptions().Check());
  SmoothingSplineOptions bad;
  bad.degree = 4;
  EXPECT_FALSE(bad.Check());
  bad = SmoothingSplineOptions();
  bad.gcv_grid_step = 0.0;
  EXPECT_FALSE(bad.Check());
}

class BothDegrees : public ::testing::TestWithParam<int> {};

TEST_P(BothDegrees, ReproducesPolynomialsOfDegreeBelowOrder) {
  SmoothingSplineOptions options;
  options.degree = GetParam();
  const int m = options.order();
  Data d = MakeData(60, 5.0, 1, true);
  for (int i = 0; i < d.x.size(); ++i) {
    const double t = d.x[i];
    d.y[i] = m == 2 ? 2.0 - 3.0 * t : 1.0 + 0.5 * t - 0.25 * t * t;
  }
  for (double lam : {0.0, 1e-3, 1.0, 1e6}) {
    options.lam = lam;
    const SmoothingSpline s = SmoothingSpline::Fit(d.x, d.y, d.w, options);
    for (double t : {-1.0, 0.1, 2.345, 4.9, 6.0}) {
      const double expect = m == 2 ? 2.0 - 3.0 * t : 1.0 + 0.5 * t - 0.25 * t * t;
      EXPECT_NEAR(s.Evaluate(t), expect, 1e-8) << "lam " << lam << " t " << t;
    }
  }
}

TEST_P(BothDegrees, InterpolatesWhenLamIsZero) {
  SmoothingSplineOptions options;
  options.degree = GetParam();
  options.lam = 0.0;
  const Data d = MakeData(50, 3.0, 2, false);
  const SmoothingSpline s = SmoothingSpline::Fit(d.x, d.y, d.w, options);
  for (int i = 0; i < d.x.size(); ++i) EXPECT_NEAR(s.Evaluate(d.x[i]), d.y[i], 1e-9);
}

// The optimality conditions of the penalised problem, checked on the evaluated spline (an
// independent check of the banded solve): f is C^(2m-2) at the knots, the jump of f^(2m-1) at
// knot i is (-1)^m w_i (y_i - f(x_i)) / lam, and f^(j), j = m .. 2m-1, vanish beyond the ends.
TEST_P(BothDegrees, SatisfiesTheOptimalityConditions) {
  SmoothingSplineOptions options;
  options.degree = GetParam();
  const int m = options.order();
  options.lam = m == 2 ? 0.05 : 0.02;
  const Data d = MakeData(40, 4.0, 3, true);
  const SmoothingSpline s = SmoothingSpline::Fit(d.x, d.y, d.w, options);
  const int top = 2 * m - 1;
  double max_jump = 0.0;
  for (int i = 1; i + 1 < d.x.size(); ++i) {
    const double left = 0.5 * (d.x[i - 1] + d.x[i]), right = 0.5 * (d.x[i] + d.x[i + 1]);
    // One-sided limits: the pieces are polynomials, so Taylor-extend each to the knot.
    for (int j = 0; j < top; ++j) {
      double from_left = 0.0;
      const double hl = d.x[i] - left;
      for (int q = j; q <= top; ++q) {
        from_left += s.Evaluate(left, q) * std::pow(hl, q - j) / std::tgamma(q - j + 1.0);
      }
      EXPECT_NEAR(from_left, s.Evaluate(d.x[i], j), 1e-6 * (1.0 + std::abs(from_left)))
          << "derivative " << j << " at knot " << i;
    }
    const double jump = s.Evaluate(right, top) - s.Evaluate(left, top);
    const double expect =
        (m % 2 ? -1.0 : 1.0) * d.w[i] * (d.y[i] - s.Evaluate(d.x[i])) / options.lam;
    EXPECT_NEAR(jump, expect, 1e-6 * (1.0 + std::abs(expect))) << "knot " << i;
    max_jump = std::max(max_jump, std::abs(jump));
  }
  EXPECT_GT(max_jump, 1.0);  // the data are noisy: the conditions are not trivially met
  for (int j = m; j <= top; ++j) {
    EXPECT_NEAR(s.Evaluate(d.x[0] - 1.0, j), 0.0, 1e-12);
    EXPECT_NEAR(s.Evaluate(d.x[d.x.size() - 1] + 1.0, j), 0.0, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(CubicAndQuintic, BothDegrees, ::testing::Values(3, 5));

TEST(SmoothingSpline, GapsAndZeroWeightsAreSkipped) {
  const Data d = MakeData(80, 8.0, 4, false);
  SmoothingSplineOptions options;
  options.lam = 0.01;
  Eigen::VectorXd y_gaps = d.y, w_zero = d.w;
  std::vector<int> keep;
  for (int i = 0; i < d.x.size(); ++i) {
    if (i % 7 == 3) {
      y_gaps[i] = kNaN;
    } else if (i % 11 == 5) {
      w_zero[i] = 0.0;
    } else {
      keep.push_back(i);
    }
  }
  Eigen::VectorXd xk(keep.size()), yk(keep.size());
  for (std::size_t i = 0; i < keep.size(); ++i) {
    xk[i] = d.x[keep[i]];
    yk[i] = d.y[keep[i]];
  }
  SmoothingSplineSummary summary;
  const SmoothingSpline with_gaps = SmoothingSpline::Fit(d.x, y_gaps, w_zero, options, &summary);
  const SmoothingSpline without = SmoothingSpline::Fit(xk, yk, Eigen::VectorXd(), options);
  EXPECT_EQ(summary.num_used, keep.size());
  for (double t = 0.0; t < 8.0; t += 0.173) {
    EXPECT_NEAR(with_gaps.Evaluate(t), without.Evaluate(t), 1e-10);
    EXPECT_NEAR(with_gaps.Evaluate(t, 1), without.Evaluate(t, 1), 1e-8);
  }
}

TEST(SmoothingSpline, GcvRecoversASmoothSignal) {
  // A smooth signal with noise: GCV must smooth (residual near the noise level) without
  // flattening the signal.
  const Data d = MakeData(400, 20.0, 5, false);
  SmoothingSplineSummary summary;
  const SmoothingSpline s = SmoothingSpline::Fit(d.x, d.y, d.w, SmoothingSplineOptions(), &summary);
  EXPECT_TRUE(summary.lam_from_gcv);
  EXPECT_NEAR(summary.residual_rms, 0.3, 0.05);
  double err = 0.0;
  for (int i = 0; i < d.x.size(); ++i) {
    const double truth = std::sin(d.x[i]) + 0.5 * std::cos(2.3 * d.x[i]);
    err += std::pow(s.Evaluate(d.x[i]) - truth, 2);
  }
  EXPECT_LT(std::sqrt(err / d.x.size()), 0.12);
  EXPECT_GT(summary.effective_dof, 5.0);
  EXPECT_LT(summary.effective_dof, 100.0);
  EXPECT_FALSE(summary.gcv_interpolates);
}

TEST(SmoothingSpline, GcvSaysWhenItFindsNoNoise) {
  // The same signal without noise: GCV falls all the way to the interpolating end of its search,
  // and the summary says so (pre-filtered recordings such as real EMA look like this).
  Data d = MakeData(400, 20.0, 5, false);
  for (int i = 0; i < d.x.size(); ++i) {
    const double u = d.x[i];
    d.y[i] = std::sin(u) + 0.5 * std::cos(2.3 * u);
  }
  SmoothingSplineSummary summary;
  const SmoothingSpline s = SmoothingSpline::Fit(d.x, d.y, d.w, SmoothingSplineOptions(), &summary);
  EXPECT_TRUE(summary.lam_from_gcv);
  EXPECT_TRUE(summary.gcv_interpolates);
  EXPECT_GT(summary.effective_dof, 399.0);
  EXPECT_LT(summary.residual_rms, 1e-6);
  EXPECT_NE(summary.BriefReport().find("no noise found"), std::string::npos)
      << summary.BriefReport();
  // A given lam is never reported as GCV's.
  SmoothingSplineOptions given;
  given.lam = 1e-3;
  SmoothingSpline::Fit(d.x, d.y, d.w, given, &summary);
  EXPECT_FALSE(summary.gcv_interpolates);
  EXPECT_EQ(summary.BriefReport().find("no noise found"), std::string::npos);
}

TEST(SmoothingSpline, RejectsTimesThatDoNotIncrease) {
  Eigen::VectorXd x(4), y(4);
  x << 0.0, 1.0, 1.0, 2.0;
  y << 1.0, 2.0, 3.0, 4.0;
  try {
    SmoothingSpline::Fit(x, y, Eigen::VectorXd(), SmoothingSplineOptions());
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.place(), "sample 2");
  }
}

TEST(SmoothingSpline, FewSamplesGiveTheInterpolatingPolynomial) {
  Eigen::VectorXd x(2), y(2);
  x << 1.0, 3.0;
  y << 2.0, 6.0;
  SmoothingSplineOptions options;
  options.degree = 5;
  const SmoothingSpline s = SmoothingSpline::Fit(x, y, Eigen::VectorXd(), options);
  EXPECT_NEAR(s.Evaluate(2.0), 4.0, 1e-12);
  EXPECT_NEAR(s.Evaluate(2.0, 1), 2.0, 1e-12);
  Eigen::VectorXd x1(1), y1(1);
  x1 << 0.5;
  y1 << 7.0;
  EXPECT_NEAR(SmoothingSpline::Fit(x1, y1, Eigen::VectorXd(), options).Evaluate(9.0), 7.0, 0.0);
}

TEST(Resample, FillsShortGapsLeavesLongOnesAndChangesRate) {
  const int frames = 240;  // 2 s at 120 Hz
  Eigen::MatrixXd v(frames, 2);
  for (int i = 0; i < frames; ++i) {
    const double t = i / 120.0;
    v(i, 0) = 10.0 * std::sin(2.0 * M_PI * t);
    v(i, 1) = kNaN;
  }
  for (int i = 30; i < 35; ++i) v(i, 0) = kNaN;    // 42 ms: filled
  for (int i = 100; i < 160; ++i) v(i, 0) = kNaN;  // 0.5 s: left as a gap
  ResampleOptions options;
  options.spline.lam = 1e-9;
  options.max_gap_s = 0.25;
  const Eigen::MatrixXd out = Resample(v, 120.0, 200.0, options);
  ASSERT_EQ(out.rows(), 399);  // 0 .. 239/120 s at 200 Hz
  for (int j = 0; j < out.rows(); ++j) {
    const double t = j / 200.0;
    EXPECT_TRUE(std::isnan(out(j, 1)));
    if (t > 99.0 / 120.0 + 1e-9 && t < 160.0 / 120.0 - 1e-9) {  // between the finite frames 99, 160
      EXPECT_TRUE(std::isnan(out(j, 0))) << t;
    } else {
      EXPECT_NEAR(out(j, 0), 10.0 * std::sin(2.0 * M_PI * t), 1e-3) << t;
    }
  }
  const Eigen::VectorXd same = SmoothUniform(v.col(0), 120.0, options);
  EXPECT_NEAR(same[32], 10.0 * std::sin(2.0 * M_PI * 32 / 120.0), 1e-3);
  EXPECT_TRUE(std::isnan(same[120]));
}

// scipy.interpolate.make_smoothing_spline (Debian python3-scipy) on the same data. All runs of a
// test go to one Python process (its start-up with scipy costs about a second).
struct ScipyJob {
  Data data;
  double lam = kNaN;  // NaN: GCV
  Eigen::VectorXd grid;
  // Filled by RunScipy:
  double scipy_lam = kNaN;
  Eigen::VectorXd values;
};

class ScipyAgreement : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string out;
    if (testing::RunCommand("/usr/bin/python3 -c 'import scipy.interpolate' 2>&1", &out) != 0) {
      GTEST_SKIP()
          << "/usr/bin/python3 with scipy is not installed (apt-get install python3-scipy)";
    }
  }

  void RunScipy(std::vector<ScipyJob>* jobs) {
    const std::filesystem::path script = dir_ / "run.py";
    for (std::size_t j = 0; j < jobs->size(); ++j) {
      const ScipyJob& job = (*jobs)[j];
      std::ofstream f(dir_ / ("data" + std::to_string(j) + ".csv"));
      f.precision(17);
      for (int i = 0; i < job.data.x.size(); ++i) {
        f << job.data.x[i] << "," << job.data.y[i] << "," << job.data.w[i] << "\n";
      }
      std::ofstream g(dir_ / ("grid" + std::to_string(j) + ".csv"));
      g.precision(17);
      for (int i = 0; i < job.grid.size(); ++i) g << job.grid[i] << "\n";
      std::ofstream l(dir_ / ("lam" + std::to_string(j) + ".txt"));
      l.precision(17);
      l << (std::isnan(job.lam) ? std::string("nan") : std::to_string(job.lam)) << "\n";
    }
    {
      std::ofstream py(script);
      // The lam scipy's GCV picks is read from its minimize_scalar result.
      py << "import sys, os, numpy as np\n"
            "from scipy.interpolate import _bsplines, make_smoothing_spline\n"
            "orig = _bsplines.minimize_scalar; found = {}\n"
            "def spy(*a, **k):\n"
            "    r = orig(*a, **k); found['lam'] = r.x; return r\n"
            "_bsplines.minimize_scalar = spy\n"
            "d0 = sys.argv[1]\n"
            "for j in range(int(sys.argv[2])):\n"
            "    d = np.loadtxt(os.path.join(d0, f'data{j}.csv'), delimiter=',')\n"
            "    g = np.loadtxt(os.path.join(d0, f'grid{j}.csv'))\n"
            "    lam = float(open(os.path.join(d0, f'lam{j}.txt')).read()); found.clear()\n"
            "    s = make_smoothing_spline(d[:,0], d[:,1], w=d[:,2], "
            "lam=None if np.isnan(lam) else lam)\n"
            "    print(repr(found.get('lam', lam)))\n"
            "    for v in s(g): print(repr(float(v)))\n";
    }
    std::string out;
    ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + script.string() + " " + dir_.string() +
                                      " " + std::to_string(jobs->size()),
                                  &out),
              0)
        << out;
    std::istringstream in(out);
    for (ScipyJob& job : *jobs) {
      in >> job.scipy_lam;
      job.values.resize(job.grid.size());
      for (int i = 0; i < job.grid.size(); ++i) in >> job.values[i];
    }
    ASSERT_FALSE(in.fail()) << out;
  }

  testing::TempDir tmp_;
  std::filesystem::path dir_ = tmp_.path();
};

Eigen::VectorXd Grid(const Data& d, int points) {
  return Eigen::VectorXd::LinSpaced(points, d.x[0], d.x[d.x.size() - 1]);
}

TEST_F(ScipyAgreement, SameLamGivesTheSameCurve) {
  std::vector<ScipyJob> jobs;
  for (bool weights : {false, true}) {
    for (double lam : {0.05, 3.0, 200.0}) {
      ScipyJob job;
      job.data = MakeData(300, 100.0, 11, weights);
      job.lam = lam;
      job.grid = Grid(job.data, 1001);
      jobs.push_back(std::move(job));
    }
  }
  RunScipy(&jobs);
  for (const ScipyJob& job : jobs) {
    SmoothingSplineOptions options;
    options.lam = job.lam;
    const Eigen::VectorXd ours =
        SmoothingSpline::Fit(job.data.x, job.data.y, job.data.w, options).Evaluate(job.grid);
    double max_rel = 0.0;
    for (int i = 0; i < job.grid.size(); ++i) {
      max_rel = std::max(
          max_rel, std::abs(ours[i] - job.values[i]) / std::max(std::abs(job.values[i]), 1e-3));
    }
    const bool weights = job.data.w.minCoeff() != 1.0;
    EXPECT_LT(max_rel, 1e-6) << "lam " << job.lam << " weights " << weights;
    std::printf("scipy same lam %g weights %d: max relative difference %.3g\n", job.lam, weights,
                max_rel);
  }
}

TEST_F(ScipyAgreement, GcvPicksTheSameLamAndCurve) {
  std::vector<ScipyJob> jobs;
  for (unsigned seed : {21u, 22u, 23u}) {
    ScipyJob job;
    job.data = MakeData(300, 100.0, seed, seed == 23u);
    job.grid = Grid(job.data, 1001);
    jobs.push_back(std::move(job));
  }
  RunScipy(&jobs);
  for (const ScipyJob& job : jobs) {
    SmoothingSplineSummary summary;
    const SmoothingSpline s = SmoothingSpline::Fit(job.data.x, job.data.y, job.data.w,
                                                   SmoothingSplineOptions(), &summary);
    const double range = job.values.maxCoeff() - job.values.minCoeff();
    const double max_diff = (s.Evaluate(job.grid) - job.values).cwiseAbs().maxCoeff() / range;
    const double lam_rel = std::abs(summary.lam - job.scipy_lam) / job.scipy_lam;
    EXPECT_TRUE(summary.lam_from_gcv);
    EXPECT_LT(lam_rel, 1e-3) << "ours " << summary.lam << " scipy " << job.scipy_lam;
    EXPECT_LT(max_diff, 1e-6);
    std::printf("scipy GCV: lam ours %.9g scipy %.9g (relative %.3g), curves %.3g of range\n",
                summary.lam, job.scipy_lam, lam_rel, max_diff);
  }
}

}  // namespace
}  // namespace labial
