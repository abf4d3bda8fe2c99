#include "synthesis/amplitude_adaptation.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace labial {
namespace {

// The exact optimum of Eq. 2 on a small problem. The cost is convex and piecewise linear in the
// shifts, and the box |s_k| <= bound bounds it, so a minimum sits at a vertex of the arrangement of
// the hyperplanes where one term vanishes or one bound is active: enumerate every choice of n of
// them, solve the linear system, keep the feasible point of least cost.
struct Hyperplane {
  Eigen::VectorXd a;
  double b;  // a . s = b
};

std::vector<double> ExactOptimum(const AmplitudeProblem& problem, double ridge, double bound) {
  const int n = static_cast<int>(problem.sigmoids.size());
  std::vector<Hyperplane> planes;
  // Probe each term's affine form through AmplitudeCost on single-term problems is awkward; build
  // them the same way Eq. 2 reads, independently of the implementation under test.
  std::vector<std::vector<int>> starting_at(problem.nodes.size());
  for (int i = 0; i < n; ++i) starting_at[problem.sigmoids[i].start_node].push_back(i);
  for (int i = 0; i < n; ++i) {
    const AmplitudeSigmoid& s = problem.sigmoids[i];
    const AmplitudeNode& end = problem.nodes[s.end_node];
    const AmplitudeNode& start = problem.nodes[s.start_node];
    std::vector<int> next;
    for (int j : starting_at[s.end_node]) {
      if (j != i) next.push_back(j);
    }
    if (end.a1 > 0 && !next.empty()) {
      Hyperplane h{Eigen::VectorXd::Zero(n), 0.0};
      h.a[i] = 1.0;
      double mean = 0.0;
      for (int j : next) {
        h.a[j] -= 1.0 / next.size();
        mean += problem.sigmoids[j].start_value / next.size();
      }
      h.b = mean - s.end_value;
      planes.push_back(h);
    }
    if (start.a2 > 0 && start.has_target) {
      Hyperplane h{Eigen::VectorXd::Unit(n, i), start.target - s.start_value};
      planes.push_back(h);
    }
    if (end.a3 > 0 && end.has_target) {
      Hyperplane h{Eigen::VectorXd::Unit(n, i), end.target - s.end_value};
      planes.push_back(h);
    }
    if (ridge > 0) planes.push_back({Eigen::VectorXd::Unit(n, i), 0.0});
    planes.push_back({Eigen::VectorXd::Unit(n, i), bound});
    planes.push_back({Eigen::VectorXd::Unit(n, i), -bound});
  }
  const int m = static_cast<int>(planes.size());
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_s(n, 0.0);
  std::vector<int> choice(n);
  // Every n-subset of the m hyperplanes (n <= 3).
  std::function<void(int, int)> recurse = [&](int depth, int from) {
    if (depth == n) {
      Eigen::MatrixXd a(n, n);
      Eigen::VectorXd b(n);
      for (int r = 0; r < n; ++r) {
        a.row(r) = planes[choice[r]].a.transpose();
        b[r] = planes[choice[r]].b;
      }
      Eigen::FullPivLU<Eigen::MatrixXd> lu(a);
      if (lu.rank() < n) return;
      const Eigen::VectorXd s = lu.solve(b);
      if ((s.array().abs() > bound + 1e-9).any()) return;
      std::vector<double> sv(s.data(), s.data() + n);
      const double cost = AmplitudeCost(problem, sv, ridge);
      if (cost < best) {
        best = cost;
        best_s = sv;
      }
      return;
    }
    for (int k = from; k < m; ++k) {
      choice[depth] = k;
      recurse(depth + 1, k + 1);
    }
  };
  recurse(0, 0);
  return best_s;
}

// A chain of n sigmoids over n + 1 phonemes, vowels and closures alternating, with random values
// and weights (seeded); with `closure_limits`, the closures' targets are limits (lip contact).
AmplitudeProblem RandomChain(int n, std::mt19937* rng, bool closure_limits = false) {
  std::uniform_real_distribution<double> value(-10.0, 10.0), weight(0.2, 2.0);
  AmplitudeProblem p;
  for (int k = 0; k <= n; ++k) {
    AmplitudeNode node;
    const bool vowel = (k % 2 == 0);
    node.a1 = weight(*rng);
    node.a2 = vowel ? weight(*rng) : 0.0;
    node.a3 = weight(*rng);
    node.has_target = true;
    node.target = value(*rng);
    node.target_is_limit = closure_limits && !vowel;
    p.nodes.push_back(node);
  }
  for (int i = 0; i < n; ++i) p.sigmoids.push_back({value(*rng), value(*rng), i, i + 1});
  return p;
}

TEST(AmplitudeAdaptationOptions, DefaultsAreValid) {
  EXPECT_TRUE(AmplitudeAdaptationOptions().Check());
  AmplitudeAdaptationOptions bad;
  bad.max_shift_mm = 0.0;
  EXPECT_FALSE(bad.Check());
}

TEST(AmplitudeAdaptation, CostIsEquationTwo) {
  // Two sigmoids /a p a/: a -> p ends at 1 mm, p -> a starts at 0 mm; a1 at p = 2, a3 at p = 1
  // (closure value 0), a2 at the first /a/ = 1 (isolated 10, start 9), a3 at the last /a/ = 1.
  AmplitudeProblem p;
  p.nodes = {{0.0, 1.0, 0.0, 10.0, true}, {2.0, 0.0, 1.0, 0.0, true}, {0.0, 1.0, 1.0, 10.0, true}};
  p.sigmoids = {{9.0, 1.0, 0, 1}, {0.0, 12.0, 1, 2}};
  // 2|1 - 0| + 1|9 - 10| + 1|1 - 0| + 1|0 - ... a2 on node 1 is 0| + 1|12 - 10| = 2 + 1 + 1 + 2.
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {0.0, 0.0}, 0.0), 6.0);
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {0.0, 0.0}, 0.5), 6.0);
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {1.0, -2.0}, 0.0), 2 * 4.0 + 0.0 + 2.0 + 0.0);
}

// With and without closures whose targets are limits (one-sided terms).
TEST(AmplitudeAdaptation, MatchesExactOptimumOnSmallChains) {
  for (const bool limits : {false, true}) {
    for (AmplitudeAlgorithm algorithm :
         {AmplitudeAlgorithm::kExactChain, AmplitudeAlgorithm::kBobyqa}) {
      std::mt19937 rng(limits ? 61 : 59);
      for (int n = 1; n <= 3; ++n) {
        for (int trial = 0; trial < 30; ++trial) {
          const AmplitudeProblem p = RandomChain(n, &rng, limits);
          AmplitudeAdaptationOptions options;
          options.algorithm = algorithm;
          options.smoothing_mm = 1e-4;
          options.shift_tolerance_mm = 1e-7;
          const AmplitudeAdaptationSummary s = AdaptAmplitudes(p, options);
          const std::vector<double> exact = ExactOptimum(p, options.ridge, options.max_shift_mm);
          const double exact_cost = AmplitudeCost(p, exact, options.ridge);
          const double tolerance = algorithm == AmplitudeAlgorithm::kExactChain ? 1e-9 : 1e-4;
          ASSERT_LE(s.final_cost, exact_cost + tolerance * (1.0 + exact_cost))
              << "n=" << n << " trial=" << trial << " " << s.termination;
          EXPECT_LE(s.final_cost, s.initial_cost);
          for (int i = 0; i < n; ++i) EXPECT_NEAR(s.shifts[i], exact[i], 2e-3) << "n=" << n;
        }
      }
    }
  }
}

// A closure's target as a limit: the virtual sigmoids into and out of /p/ end beyond contact
// (0 mm); only a value above it costs.
TEST(AmplitudeAdaptation, ALimitTargetCostsOnlyAboveIt) {
  AmplitudeProblem p;
  p.nodes = {{0.0, 1.0, 0.0, 10.0, true}, {1.0, 2.0, 2.0, 0.0, true}, {0.0, 1.0, 1.0, 10.0, true}};
  p.sigmoids = {{10.0, -3.0, 0, 1}, {-3.0, 10.0, 1, 2}};
  AmplitudeAdaptationOptions options;
  options.ridge = 0.0;
  // Two-sided, 3 mm below the closure's target costs 2 * 3 at each end and is pulled up.
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {0.0, 0.0}, 0.0), 12.0);
  const AmplitudeAdaptationSummary pulled = AdaptAmplitudes(p, options);
  EXPECT_GT(pulled.shifts[0], 1.0);
  EXPECT_GT(pulled.shifts[1], 1.0);
  // As a limit, the same values cost nothing and stay where the references put them.
  p.nodes[1].target_is_limit = true;
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {0.0, 0.0}, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(AmplitudeCost(p, {4.0, 4.0}, 0.0), 2.0 * 1.0 + 2.0 * 1.0 + 4.0 + 4.0);
  const AmplitudeAdaptationSummary kept = AdaptAmplitudes(p, options);
  EXPECT_DOUBLE_EQ(kept.final_cost, 0.0);
  EXPECT_DOUBLE_EQ(kept.shifts[0], 0.0);
  EXPECT_DOUBLE_EQ(kept.shifts[1], 0.0);
  // Above the limit, it is pulled down to it, as a two-sided target would be.
  p.sigmoids = {{10.0, 3.0, 0, 1}, {3.0, 10.0, 1, 2}};
  const AmplitudeAdaptationSummary lowered = AdaptAmplitudes(p, options);
  EXPECT_NEAR(lowered.shifts[0], -3.0, 1e-9);
  EXPECT_NEAR(lowered.shifts[1], -3.0, 1e-9);
}

TEST(AmplitudeAdaptation, ExactChainIsOptimalOnLongChains) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2; ++trial) {
    const AmplitudeProblem p = RandomChain(24, &rng);
    AmplitudeAdaptationOptions exact_options;
    const AmplitudeAdaptationSummary exact = AdaptAmplitudes(p, exact_options);
    AmplitudeAdaptationOptions powell;
    powell.algorithm = AmplitudeAlgorithm::kBobyqa;
    powell.smoothing_mm = 1e-2;
    powell.shift_tolerance_mm = 1e-4;
    const AmplitudeAdaptationSummary bobyqa = AdaptAmplitudes(p, powell);
    EXPECT_LE(exact.final_cost, bobyqa.final_cost + 1e-9);
    // No single-coordinate move lowers the cost (a convex function: with the comparison above,
    // evidence of the global optimum).
    for (int i = 0; i < 24; ++i) {
      for (double step : {-1e-3, 1e-3, -0.1, 0.1}) {
        std::vector<double> moved = exact.shifts;
        moved[i] += step;
        EXPECT_GE(AmplitudeCost(p, moved, exact_options.ridge), exact.final_cost - 1e-9);
      }
    }
  }
}

TEST(AmplitudeAdaptation, NewuoaReachesTheExactOptimum) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 8; ++trial) {
    const AmplitudeProblem p = RandomChain(3, &rng);
    AmplitudeAdaptationOptions options;
    options.algorithm = AmplitudeAlgorithm::kNewuoa;
    options.smoothing_mm = 1e-4;
    options.shift_tolerance_mm = 1e-7;
    const AmplitudeAdaptationSummary s = AdaptAmplitudes(p, options);
    const double exact_cost =
        AmplitudeCost(p, ExactOptimum(p, options.ridge, options.max_shift_mm), options.ridge);
    EXPECT_LE(s.final_cost, exact_cost + 1e-3 * (1.0 + exact_cost)) << trial;
  }
}

// PRAXIS (Brent's Powell variant) stalls near the kinks of the piecewise-linear cost: it lowers
// the cost but stops within a few per cent of the optimum, which is why BOBYQA is the default.
TEST(AmplitudeAdaptation, PraxisGetsCloseToTheExactOptimum) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    const AmplitudeProblem p = RandomChain(3, &rng);
    AmplitudeAdaptationOptions options;
    options.algorithm = AmplitudeAlgorithm::kPraxis;
    const AmplitudeAdaptationSummary s = AdaptAmplitudes(p, options);
    const double exact_cost =
        AmplitudeCost(p, ExactOptimum(p, options.ridge, options.max_shift_mm), options.ridge);
    EXPECT_LE(s.final_cost, 1.05 * exact_cost + 1e-3) << trial;
    EXPECT_LT(s.final_cost, s.initial_cost) << trial;
  }
}

TEST(AmplitudeAdaptation, BranchingJunctionUsesMeanOfFollowers) {
  // Sigmoid 0 ends at node 1 where sigmoids 1 and 2 both start (overlapping units): only the
  // junction terms, so the optimum aligns the end with the mean start: s0 + 4 = (0 + s1 + 2 +
  // s2)/2.
  AmplitudeProblem p;
  p.nodes = {{0, 0, 0, 0, false}, {1.0, 0, 0, 0, false}, {0, 0, 0, 0, false}};
  p.sigmoids = {{0.0, 4.0, 0, 1}, {0.0, 1.0, 1, 2}, {2.0, 3.0, 1, 2}};
  AmplitudeAdaptationOptions options;
  options.ridge = 1e-3;
  const AmplitudeAdaptationSummary s = AdaptAmplitudes(p, options);
  EXPECT_NEAR(s.final_cost, AmplitudeCost(p, ExactOptimum(p, 1e-3, 20.0), 1e-3), 1e-5);
  EXPECT_NEAR(4.0 + s.shifts[0], 0.5 * (0.0 + s.shifts[1] + 2.0 + s.shifts[2]), 1e-2);
}

TEST(AmplitudeAdaptation, BobyqaLowersTheCostOfLongChains) {
  std::mt19937 rng(3);
  const AmplitudeProblem p = RandomChain(24, &rng);
  AmplitudeAdaptationOptions options;
  options.algorithm = AmplitudeAlgorithm::kBobyqa;
  options.smoothing_mm = 1e-2;
  options.shift_tolerance_mm = 1e-4;
  const AmplitudeAdaptationSummary s = AdaptAmplitudes(p, options);
  EXPECT_LT(s.final_cost, 0.7 * s.initial_cost);
}

TEST(AmplitudeAdaptation, RejectsBadNodeIndex) {
  AmplitudeProblem p;
  p.nodes.resize(1);
  p.sigmoids = {{0, 1, 0, 3}};
  EXPECT_THROW(AdaptAmplitudes(p, AmplitudeAdaptationOptions()), std::invalid_argument);
}

}  // namespace
}  // namespace labial
