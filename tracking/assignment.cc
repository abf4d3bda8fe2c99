#include "tracking/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace labial {

namespace {

std::vector<int> SolveDense(const Eigen::MatrixXd& cost, double forbidden, double unassigned_cost);

}  // namespace

// Splits the problem into the connected components of the graph of allowed pairs (most are one
// row and one column in practice) and solves each densely: the optimum is the union of theirs.
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden,
                                 double unassigned_cost) {
  const int rows = static_cast<int>(cost.rows());
  const int cols = static_cast<int>(cost.cols());
  std::vector<int> result(rows, -1);
  if (rows == 0 || cols == 0) return result;
  std::vector<int> parent(rows + cols);
  for (int i = 0; i < rows + cols; ++i) parent[i] = i;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto allowed = [&](int r, int c) {
    const double v = cost(r, c);
    return std::isfinite(v) && v < forbidden;
  };
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (allowed(r, c)) parent[find(r)] = find(rows + c);
    }
  }
  std::vector<std::vector<int>> comp_rows(rows + cols), comp_cols(rows + cols);
  for (int r = 0; r < rows; ++r) comp_rows[find(r)].push_back(r);
  for (int c = 0; c < cols; ++c) comp_cols[find(rows + c)].push_back(c);
  for (int k = 0; k < rows + cols; ++k) {
    const auto& cr = comp_rows[k];
    const auto& cc = comp_cols[k];
    if (cr.empty() || cc.empty()) continue;
    if (cr.size() == 1 && cc.size() == 1) {
      // One allowed pair: used unless leaving both unassigned is cheaper.
      const double v = cost(cr[0], cc[0]);
      if (unassigned_cost < 0 || v <= 2 * unassigned_cost) result[cr[0]] = cc[0];
      continue;
    }
    Eigen::MatrixXd sub(cr.size(), cc.size());
    for (std::size_t i = 0; i < cr.size(); ++i) {
      for (std::size_t j = 0; j < cc.size(); ++j) sub(i, j) = cost(cr[i], cc[j]);
    }
    const std::vector<int> s = SolveDense(sub, forbidden, unassigned_cost);
    for (std::size_t i = 0; i < cr.size(); ++i) {
      if (s[i] >= 0) result[cr[i]] = cc[s[i]];
    }
  }
  return result;
}

namespace {

std::vector<int> SolveDense(const Eigen::MatrixXd& cost, double forbidden, double unassigned_cost) {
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

}  // namespace
}  // namespace labial
