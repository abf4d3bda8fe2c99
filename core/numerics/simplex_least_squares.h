#ifndef LABIAL_CORE_NUMERICS_SIMPLEX_LEAST_SQUARES_H_
#define LABIAL_CORE_NUMERICS_SIMPLEX_LEAST_SQUARES_H_

// Least squares over the probability simplex, for a handful of variables:
//
//   minimise  w^T G w - 2 c^T w   subject to  w >= 0, sum(w) = 1,
//
// G = X^T X and c = X^T y for the problem |X w - y|^2 (so its normal equations can be
// accumulated over any number of rows without keeping them). It is solved EXACTLY by enumerating
// the supports: on each support S the equality-constrained minimum comes from the KKT system
// [2 G_SS 1; 1^T 0] [w; mu] = [2 c_S; 1] (a complete orthogonal decomposition, so a singular G_SS,
// collinear columns, still gives a minimiser); the feasible one of least cost wins, ties going to
// the smaller support, then to the earlier one. 2^k - 1 supports: meant for k <= 16 (the
// barycentric coordinates among anchor vowels, the weights of a few models' predictions). No
// Debian library solves this small a QP exactly (NLopt's SLSQP iterates to a tolerance).

#include <Eigen/Core>

namespace labial {

// The minimiser, k = c.size() entries. Throws std::invalid_argument when G is not k x k, k is 0
// or above 16, or an entry is not finite.
Eigen::VectorXd SimplexLeastSquares(const Eigen::MatrixXd& gram, const Eigen::VectorXd& cross);

// w^T G w - 2 c^T w (add y^T y for |X w - y|^2).
double SimplexLeastSquaresCost(const Eigen::MatrixXd& gram, const Eigen::VectorXd& cross,
                               const Eigen::VectorXd& w);

}  // namespace labial

#endif  // LABIAL_CORE_NUMERICS_SIMPLEX_LEAST_SQUARES_H_
