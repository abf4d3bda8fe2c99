#include "tracking/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace labial {

std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden,
                                 double unassigned_cost) {
  const int rows = static_cast<int>(cost.rows());
  const int cols = static_cast<int>(cost.cols());
  std::vector<int> result(rows, -1);
  if (rows == 0 || cols == 0) return result;
  // Square problem of size n = rows + cols: each row may also go to its own "unassigned" dummy
  // column at cost `big`, and each column to a dummy row, so that forbidden pairs are never used
  // and the number of real pairs is maximal (big exceeds any sum of allowed costs).
  double max_allowed = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = cost(r, c);
      if (std::isfinite(v) && v < forbidden) max_allowed = std::max(max_allowed, std::abs(v));
    }
  }
  const int n = rows + cols;
  const double big = unassigned_cost >= 0 ? unassigned_cost : (max_allowed + 1.0) * (n + 1);
  const double inf = std::numeric_limits<double>::infinity();
  auto a = [&](int i, int j) -> double {  // 0-based
    if (i < rows && j < cols) {
      const double v = cost(i, j);
      return (std::isfinite(v) && v < forbidden) ? v : inf;
    }
    if (i < rows) return (j - cols == i) ? big : inf;  // row i -> its dummy column
    if (j < cols) return (i - rows == j) ? big : inf;  // dummy row for column j
    return 0.0;                                        // dummy to dummy
  };
  // e-maxx Hungarian with potentials, 1-based.
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<char> used(n + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double c = a(i0 - 1, j - 1);
        const double cur = c == inf ? inf : c - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      if (j1 == 0 || delta == inf) break;  // cannot happen: dummies keep it feasible
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  for (int j = 1; j <= cols; ++j) {
    const int i = p[j] - 1;
    if (i >= 0 && i < rows) result[i] = j - 1;
  }
  return result;
}

}  // namespace labial
