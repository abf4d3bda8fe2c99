#include "core/numerics/simplex_least_squares.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

namespace labial {

double SimplexLeastSquaresCost(const Eigen::MatrixXd& gram, const Eigen::VectorXd& cross,
                               const Eigen::VectorXd& w) {
  return w.dot(gram * w) - 2.0 * cross.dot(w);
}

Eigen::VectorXd SimplexLeastSquares(const Eigen::MatrixXd& gram, const Eigen::VectorXd& cross) {
  const Eigen::Index k = cross.size();
  if (k == 0 || k > 16 || gram.rows() != k || gram.cols() != k) {
    throw std::invalid_argument(
        "SimplexLeastSquares: G must be k x k and c of size k, 1 <= k <= 16");
  }
  if (!gram.allFinite() || !cross.allFinite()) {
    throw std::invalid_argument("SimplexLeastSquares: G and c must be finite");
  }
  // A cost tie within this relative tolerance goes to the smaller (then earlier) support.
  const double scale = std::max(1.0, gram.cwiseAbs().maxCoeff() + cross.cwiseAbs().maxCoeff());
  const double tie = 1e-12 * scale;
  double best = std::numeric_limits<double>::infinity();
  Eigen::Index best_size = k + 1;
  Eigen::VectorXd best_w;
  std::vector<Eigen::Index> support;
  for (unsigned mask = 1; mask < (1u << k); ++mask) {
    support.clear();
    for (Eigen::Index c = 0; c < k; ++c) {
      if (mask & (1u << c)) support.push_back(c);
    }
    const Eigen::Index s = static_cast<Eigen::Index>(support.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(s + 1, s + 1);
    Eigen::VectorXd rhs(s + 1);
    for (Eigen::Index i = 0; i < s; ++i) {
      for (Eigen::Index j = 0; j < s; ++j) kkt(i, j) = 2.0 * gram(support[i], support[j]);
      kkt(i, s) = kkt(s, i) = 1.0;
      rhs[i] = 2.0 * cross[support[i]];
    }
    rhs[s] = 1.0;
    const Eigen::VectorXd sol = kkt.completeOrthogonalDecomposition().solve(rhs);
    Eigen::VectorXd w = sol.head(s);
    if (!w.allFinite() || (w.array() < -1e-12).any() || std::abs(w.sum() - 1.0) > 1e-6) continue;
    w = w.cwiseMax(0.0);
    w /= w.sum();
    Eigen::VectorXd full = Eigen::VectorXd::Zero(k);
    for (Eigen::Index i = 0; i < s; ++i) full[support[i]] = w[i];
    const double cost = SimplexLeastSquaresCost(gram, cross, full);
    if (cost < best - tie || (cost < best + tie && s < best_size)) {
      best = cost;
      best_size = s;
      best_w = std::move(full);
    }
  }
  // A single vertex is always feasible, so a minimiser was found.
  return best_w;
}

}  // namespace labial
