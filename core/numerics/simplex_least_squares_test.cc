#include "core/numerics/simplex_least_squares.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace labial {
namespace {

// |X w - y|^2 through its normal equations.
struct Problem {
  Eigen::MatrixXd gram;
  Eigen::VectorXd cross;
};
Problem Normal(const Eigen::MatrixXd& x, const Eigen::VectorXd& y) {
  return {x.transpose() * x, x.transpose() * y};
}

TEST(SimplexLeastSquares, InteriorOptimumIsTheConstrainedLeastSquares) {
  // y is exactly 0.3 a + 0.7 b: the weights are recovered.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd x(200, 2);
  for (Eigen::Index r = 0; r < x.rows(); ++r) x(r, 0) = n(rng), x(r, 1) = n(rng);
  const Eigen::VectorXd y = 0.3 * x.col(0) + 0.7 * x.col(1);
  const Problem p = Normal(x, y);
  const Eigen::VectorXd w = SimplexLeastSquares(p.gram, p.cross);
  EXPECT_NEAR(w[0], 0.3, 1e-9);
  EXPECT_NEAR(w[1], 0.7, 1e-9);
}

TEST(SimplexLeastSquares, OptimumOutsideTheSimplexLandsOnItsFace) {
  // y = 1.5 a - 0.5 b: the unconstrained weights leave the simplex; the best feasible point is
  // the vertex a (on the line w_a + w_b = 1 the cost is convex with its minimum at w_a = 1.5).
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd x(300, 3);
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (Eigen::Index c = 0; c < 3; ++c) x(r, c) = n(rng);
  }
  const Eigen::VectorXd y = 1.5 * x.col(0) - 0.5 * x.col(1);
  const Problem p = Normal(x, y);
  const Eigen::VectorXd w = SimplexLeastSquares(p.gram, p.cross);
  EXPECT_NEAR(w.sum(), 1.0, 1e-12);
  EXPECT_TRUE((w.array() >= 0.0).all());
  // No feasible point on a fine grid does better.
  const double best = SimplexLeastSquaresCost(p.gram, p.cross, w);
  for (int i = 0; i <= 50; ++i) {
    for (int j = 0; i + j <= 50; ++j) {
      const Eigen::Vector3d v(i / 50.0, j / 50.0, (50 - i - j) / 50.0);
      EXPECT_GE(SimplexLeastSquaresCost(p.gram, p.cross, v), best - 1e-9);
    }
  }
}

TEST(SimplexLeastSquares, CollinearColumnsTieToTheSmallerEarlierSupport) {
  // Two identical columns: every split between them costs the same; the first vertex is taken.
  Eigen::MatrixXd x(50, 2);
  for (Eigen::Index r = 0; r < x.rows(); ++r) x(r, 0) = x(r, 1) = std::sin(0.3 * r);
  const Problem p = Normal(x, x.col(0));
  const Eigen::VectorXd w = SimplexLeastSquares(p.gram, p.cross);
  EXPECT_DOUBLE_EQ(w[0], 1.0);
  EXPECT_DOUBLE_EQ(w[1], 0.0);
}

TEST(SimplexLeastSquares, RefusesWrongSizesAndNonFiniteEntries) {
  EXPECT_THROW(SimplexLeastSquares(Eigen::MatrixXd(0, 0), Eigen::VectorXd(0)),
               std::invalid_argument);
  EXPECT_THROW(SimplexLeastSquares(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(3)),
               std::invalid_argument);
  Eigen::MatrixXd g = Eigen::MatrixXd::Identity(2, 2);
  g(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SimplexLeastSquares(g, Eigen::VectorXd::Ones(2)), std::invalid_argument);
}

}  // namespace
}  // namespace labial
