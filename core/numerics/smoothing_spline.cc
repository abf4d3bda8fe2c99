#include "core/numerics/smoothing_spline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/LU>
#include <fmt/format.h>

#include "core/error.h"
#include "core/io/fingerprint.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// At most 3 x 3 (quintic): no heap allocation per knot.
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;

double Factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

// Gauss-Legendre nodes and weights on [0, 1], q = 1..3 points (exact for degree 2q - 1).
void GaussLegendre01(int q, double* nodes, double* weights) {
  switch (q) {
    case 1:
      nodes[0] = 0.5;
      weights[0] = 1.0;
      return;
    case 2: {
      const double a = 0.5 / std::sqrt(3.0);
      nodes[0] = 0.5 - a;
      nodes[1] = 0.5 + a;
      weights[0] = weights[1] = 0.5;
      return;
    }
    default: {
      const double a = 0.5 * std::sqrt(0.6);
      nodes[0] = 0.5 - a;
      nodes[1] = 0.5;
      nodes[2] = 0.5 + a;
      weights[0] = weights[2] = 5.0 / 18.0;
      weights[1] = 8.0 / 18.0;
      return;
    }
  }
}

// Normalised B-spline (partition of unity) of order j on knots t[0..j], at u strictly inside one
// knot interval.
double BSpline(const double* t, int j, double u) {
  if (j == 1) return (t[0] <= u && u < t[1]) ? 1.0 : 0.0;
  double value = 0.0;
  if (t[j - 1] > t[0]) value += (u - t[0]) / (t[j - 1] - t[0]) * BSpline(t, j - 1, u);
  if (t[j] > t[1]) value += (t[j] - u) / (t[j] - t[1]) * BSpline(t + 1, j - 1, u);
  return value;
}

// M_i: the B-spline of order m on knots u[i..i+m], scaled to unit integral.
double UnitBSpline(const std::vector<double>& u, int i, int m, double at) {
  return m / (u[i + m] - u[i]) * BSpline(&u[i], m, at);
}

// Symmetric positive definite band matrix, bandwidth p, factored as L D L^T. Reusable: Factor()
// keeps its buffers, so repeated GCV evaluations do not allocate.
class BandedLdlt {
 public:
  // a[i * (p + 1) + d] = A(i, i + d), d = 0..p. False when A is not positive definite.
  bool Factor(int n, int p, const std::vector<double>& a) {
    n_ = n;
    p_ = p;
    l_.assign(static_cast<std::size_t>(n) * p, 0.0);
    d_.resize(n);
    if (p == 2) return Factor2(n, a);
    for (int j = 0; j < n; ++j) {
      double dj = a[j * (p + 1)];
      for (int k = std::max(0, j - p); k < j; ++k) {
        const double ljk = L(j, k);
        dj -= ljk * ljk * d_[k];
      }
      if (!(dj > 0.0)) return false;
      d_[j] = dj;
      const int imax = std::min(n - 1, j + p);
      for (int i = j + 1; i <= imax; ++i) {
        double v = a[j * (p + 1) + (i - j)];
        for (int k = std::max(0, i - p); k < j; ++k) v -= L(i, k) * L(j, k) * d_[k];
        l_[j * p + (i - j - 1)] = v / dj;
      }
    }
    return true;
  }

  void Solve(std::vector<double>* b) const {
    std::vector<double>& x = *b;
    if (p_ == 2 && n_ >= 3) {
      const double* l = l_.data();
      if (n_ > 1) x[1] -= l[0] * x[0];
      for (int i = 2; i < n_; ++i)
        x[i] -= l[2 * (i - 1)] * x[i - 1] + l[2 * (i - 2) + 1] * x[i - 2];
      for (int i = 0; i < n_; ++i) x[i] /= d_[i];
      x[n_ - 2] -= l[2 * (n_ - 2)] * x[n_ - 1];
      for (int i = n_ - 3; i >= 0; --i) x[i] -= l[2 * i] * x[i + 1] + l[2 * i + 1] * x[i + 2];
      return;
    }
    for (int i = 0; i < n_; ++i) {
      for (int k = std::max(0, i - p_); k < i; ++k) x[i] -= L(i, k) * x[k];
    }
    for (int i = 0; i < n_; ++i) x[i] /= d_[i];
    for (int i = n_ - 1; i >= 0; --i) {
      const int kmax = std::min(n_ - 1, i + p_);
      for (int k = i + 1; k <= kmax; ++k) x[i] -= L(k, i) * x[k];
    }
  }

  // The band of the inverse (Hutchinson & de Hoog 1985): s[i * (p + 1) + d] = inv(A)(i, i + d).
  void InverseBand(std::vector<double>* out) const {
    const int w = p_ + 1;
    std::vector<double>& s = *out;
    s.assign(static_cast<std::size_t>(n_) * w, 0.0);
    if (p_ == 2 && n_ >= 3) {
      const double* l = l_.data();
      const int e = n_ - 1;
      s[e * 3] = 1.0 / d_[e];
      s[(e - 1) * 3 + 1] = -l[2 * (e - 1)] * s[e * 3];
      s[(e - 1) * 3] = 1.0 / d_[e - 1] - l[2 * (e - 1)] * s[(e - 1) * 3 + 1];
      for (int i = n_ - 3; i >= 0; --i) {
        const double l1 = l[2 * i], l2 = l[2 * i + 1];
        const double s02 = -(l1 * s[(i + 1) * 3 + 1] + l2 * s[(i + 2) * 3]);
        const double s01 = -(l1 * s[(i + 1) * 3] + l2 * s[(i + 1) * 3 + 1]);
        s[i * 3 + 2] = s02;
        s[i * 3 + 1] = s01;
        s[i * 3] = 1.0 / d_[i] - (l1 * s01 + l2 * s02);
      }
      return;
    }
    for (int i = n_ - 1; i >= 0; --i) {
      const int kmax = std::min(n_ - 1, i + p_);
      for (int j = kmax; j > i; --j) {
        double v = 0.0;
        for (int k = i + 1; k <= kmax; ++k) {
          v -= L(k, i) * (k <= j ? s[k * w + (j - k)] : s[j * w + (k - j)]);
        }
        s[i * w + (j - i)] = v;
      }
      double v = 1.0 / d_[i];
      for (int k = i + 1; k <= kmax; ++k) v -= L(k, i) * s[i * w + (k - i)];
      s[i * w] = v;
    }
  }

 private:
  // Bandwidth 2 (cubic splines): l_[2 j] = L(j + 1, j), l_[2 j + 1] = L(j + 2, j).
  bool Factor2(int n, const std::vector<double>& a) {
    double* l = l_.data();
    double* d = d_.data();
    for (int j = 0; j < n; ++j) {
      double dj = a[j * 3];
      double a1 = j + 1 < n ? a[j * 3 + 1] : 0.0;
      if (j >= 1) {
        dj -= l[2 * (j - 1)] * l[2 * (j - 1)] * d[j - 1];
        a1 -= l[2 * (j - 1) + 1] * l[2 * (j - 1)] * d[j - 1];
      }
      if (j >= 2) dj -= l[2 * (j - 2) + 1] * l[2 * (j - 2) + 1] * d[j - 2];
      if (!(dj > 0.0)) return false;
      d[j] = dj;
      if (j + 1 < n) l[2 * j] = a1 / dj;
      if (j + 2 < n) l[2 * j + 1] = a[j * 3 + 2] / dj;
    }
    return true;
  }
  double L(int i, int k) const { return l_[k * p_ + (i - k - 1)]; }  // 1 <= i - k <= p
  int n_ = 0, p_ = 0;
  std::vector<double> l_, d_;
};

// The fixed parts of the Reinsch system in normalised units (u: unit mean spacing, w: unit mean).
struct Problem {
  int m = 2;
  int n = 0;  // knots
  std::vector<double> u, y, w;
  std::vector<double> dmat;  // (n - m) x (m + 1): D(i, i + l) = dmat[i * (m + 1) + l]
  std::vector<double> r;     // band of R, (n - m) x (m + 1), entries d = 0..m-1 used
  std::vector<double> q;     // band of Q = D W^-1 D^T, (n - m) x (m + 1)
  std::vector<double> dy;    // D y

  int rows() const { return n - m; }

  void Build() {
    const int k = rows();
    const int w1 = m + 1;
    dmat.assign(static_cast<std::size_t>(k) * w1, 0.0);
    const double mfact = Factorial(m);
    for (int i = 0; i < k; ++i) {
      for (int l = 0; l <= m; ++l) {
        double prod = 1.0;
        for (int j = 0; j <= m; ++j) {
          if (j != l) prod *= u[i + l] - u[i + j];
        }
        dmat[i * w1 + l] = mfact / prod;
      }
    }
    // R(i, j) = integral of M_i M_j, by Gauss-Legendre on each knot interval (exact).
    r.assign(static_cast<std::size_t>(k) * w1, 0.0);
    double nodes[3], weights[3];
    GaussLegendre01(m, nodes, weights);
    std::vector<double> mv(m);
    for (int piece = 0; piece + 1 < n; ++piece) {
      const int lo = std::max(0, piece - m + 1), hi = std::min(piece, k - 1);
      if (lo > hi) continue;
      const double h = u[piece + 1] - u[piece];
      for (int g = 0; g < m; ++g) {
        const double at = u[piece] + nodes[g] * h;
        for (int i = lo; i <= hi; ++i) mv[i - lo] = UnitBSpline(u, i, m, at);
        for (int i = lo; i <= hi; ++i) {
          for (int j = i; j <= hi; ++j)
            r[i * w1 + (j - i)] += weights[g] * h * mv[i - lo] * mv[j - lo];
        }
      }
    }
    q.assign(static_cast<std::size_t>(k) * w1, 0.0);
    for (int i = 0; i < k; ++i) {
      for (int d = 0; d <= m && i + d < k; ++d) {
        double v = 0.0;
        // columns shared by rows i (i..i+m) and i+d (i+d..i+d+m)
        for (int c = i + d; c <= i + m; ++c)
          v += dmat[i * w1 + (c - i)] * dmat[(i + d) * w1 + (c - i - d)] / w[c];
        q[i * w1 + d] = v;
      }
    }
    dy.assign(k, 0.0);
    for (int i = 0; i < k; ++i) {
      for (int l = 0; l <= m; ++l) dy[i] += dmat[i * w1 + l] * y[i + l];
    }
  }
};

struct Solution {
  bool ok = false;
  std::vector<double> c;  // coefficients of f^(m) in the M_i basis
  std::vector<double> g;  // fitted values at the knots
  double gcv = kNaN;
  double trace_residual = 0.0;  // tr(I - A)
  double rss = 0.0;             // unweighted residual sum of squares
};

// Buffers reused across the evaluations of one fit.
struct Workspace {
  std::vector<double> b, dtc, inv;
  BandedLdlt ldlt;
};

// Solves for one lam into *s (its buffers reused). O(n).
void Solve(const Problem& p, double lam, bool want_gcv, Workspace* ws, Solution* s) {
  s->ok = false;
  s->gcv = kNaN;
  s->rss = 0.0;
  s->trace_residual = 0.0;
  const int k = p.rows();
  const int w1 = p.m + 1;
  ws->b.resize(static_cast<std::size_t>(k) * w1);
  for (std::size_t i = 0; i < ws->b.size(); ++i) ws->b[i] = p.r[i] + lam * p.q[i];
  if (!ws->ldlt.Factor(k, p.m, ws->b)) return;
  s->c = p.dy;
  ws->ldlt.Solve(&s->c);
  // D^T c
  ws->dtc.assign(p.n, 0.0);
  for (int i = 0; i < k; ++i) {
    for (int l = 0; l <= p.m; ++l) ws->dtc[i + l] += p.dmat[i * w1 + l] * s->c[i];
  }
  s->g.resize(p.n);
  for (int i = 0; i < p.n; ++i) {
    const double res = lam * ws->dtc[i] / p.w[i];
    s->g[i] = p.y[i] - res;
    s->rss += res * res;
  }
  if (want_gcv) {
    ws->ldlt.InverseBand(&ws->inv);
    const std::vector<double>& inv = ws->inv;
    double tr = 0.0;
    for (int i = 0; i < k; ++i) {
      tr += inv[i * w1] * p.q[i * w1];
      for (int d = 1; d <= p.m && i + d < k; ++d) tr += 2.0 * inv[i * w1 + d] * p.q[i * w1 + d];
    }
    s->trace_residual = lam * tr;
    const double nn = p.n;
    s->gcv = (s->rss / nn) / std::pow(s->trace_residual / nn, 2);
  }
  s->ok = true;
}

// Brent's bounded minimisation (as scipy.optimize.fminbound) of f on [a, b].
template <typename F>
double BrentMinimize(F&& f, double a, double b, double xtol, int* evaluations) {
  const double golden = 0.5 * (3.0 - std::sqrt(5.0));
  double x = a + golden * (b - a), w = x, v = x;
  double fx = f(x), fw = fx, fv = fx;
  ++*evaluations;
  double d = 0.0, e = 0.0;
  for (int iter = 0; iter < 500; ++iter) {
    const double xm = 0.5 * (a + b);
    const double tol1 = 1e-12 * std::abs(x) + xtol / 3.0, tol2 = 2.0 * tol1;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden_step = true;
    if (std::abs(e) > tol1) {
      double r = (x - w) * (fx - fv);
      double qq = (x - v) * (fx - fw);
      double pp = (x - v) * qq - (x - w) * r;
      qq = 2.0 * (qq - r);
      if (qq > 0.0) pp = -pp;
      qq = std::abs(qq);
      const double etemp = e;
      e = d;
      if (std::abs(pp) < std::abs(0.5 * qq * etemp) && pp > qq * (a - x) && pp < qq * (b - x)) {
        d = pp / qq;
        const double uu = x + d;
        if (uu - a < tol2 || b - uu < tol2) d = (xm >= x) ? tol1 : -tol1;
        golden_step = false;
      }
    }
    if (golden_step) {
      e = (x >= xm) ? a - x : b - x;
      d = golden * e;
    }
    const double uu = (std::abs(d) >= tol1) ? x + d : x + (d > 0 ? tol1 : -tol1);
    const double fu = f(uu);
    ++*evaluations;
    if (fu <= fx) {
      if (uu >= x)
        a = x;
      else
        b = x;
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = uu;
      fx = fu;
    } else {
      if (uu < x)
        a = uu;
      else
        b = uu;
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = uu;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = uu;
        fv = fu;
      }
    }
  }
  return x;
}

}  // namespace

bool SmoothingSplineOptions::Check() const {
  if (degree != 3 && degree != 5) return false;
  if (!(std::isfinite(lam) || lam < 0.0)) return false;
  if (!(gcv_log10_min < gcv_log10_max) || !std::isfinite(gcv_log10_min) ||
      !std::isfinite(gcv_log10_max))
    return false;
  if (!(gcv_grid_step > 0.0) || !(gcv_tolerance > 0.0)) return false;
  return true;
}

std::map<std::string, std::string> SmoothingSplineOptions::ToMap() const {
  return {{"degree", OptionValue(degree)},
          {"lam", OptionValue(lam)},
          {"gcv_log10_min", OptionValue(gcv_log10_min)},
          {"gcv_log10_max", OptionValue(gcv_log10_max)},
          {"gcv_grid_step", OptionValue(gcv_grid_step)},
          {"gcv_tolerance", OptionValue(gcv_tolerance)}};
}

bool ResampleOptions::Check() const { return spline.Check() && max_gap_s >= 0.0; }

std::map<std::string, std::string> ResampleOptions::ToMap() const {
  std::map<std::string, std::string> map = {{"max_gap_s", OptionValue(max_gap_s)}};
  for (const auto& [name, value] : spline.ToMap()) map.emplace("spline." + name, value);
  return map;
}

std::string SmoothingSplineSummary::BriefReport() const {
  return fmt::format(
      "smoothing spline: {} of {} samples used, lam {:.6g}{}, GCV {:.6g}, "
      "effective dof {:.4g}, residual RMS {:.4g} ({} GCV evaluations){}",
      num_used, num_samples, lam, lam_from_gcv ? " (GCV)" : " (given)", gcv, effective_dof,
      residual_rms, gcv_evaluations,
      gcv_interpolates ? "; GCV least at the interpolating end of its search: no noise found, "
                         "the samples are interpolated (a given lam smooths them)"
                       : "");
}

namespace {

// The samples a fit uses: finite values with a positive weight, times strictly increasing.
struct UsedSamples {
  std::vector<double> x, y, w;
};

UsedSamples SelectSamples(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                          const Eigen::VectorXd& w) {
  UsedSamples used;
  used.x.reserve(x.size());
  used.y.reserve(x.size());
  used.w.reserve(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double wi = w.size() ? w[i] : 1.0;
    if (!std::isfinite(wi) || wi < 0.0) {
      throw DataError("", fmt::format("sample {}", i),
                      fmt::format("weight {} is not a finite non-negative number", wi));
    }
    if (!std::isfinite(y[i]) || wi == 0.0) continue;
    if (!std::isfinite(x[i])) {
      throw DataError("", fmt::format("sample {}", i), "time is not finite");
    }
    if (!used.x.empty() && !(x[i] > used.x.back())) {
      throw DataError(
          "", fmt::format("sample {}", i),
          fmt::format("time {} is not after the previous sample's {}", x[i], used.x.back()));
    }
    used.x.push_back(x[i]);
    used.y.push_back(y[i]);
    used.w.push_back(wi);
  }
  if (used.x.empty())
    throw DataError("", "",
                    "smoothing spline: no sample with a finite value and a positive weight");
  return used;
}

// The problem in normalised units: times u = (x - x0) / scale (unit mean spacing), weights of
// mean 1; lam_to_normalised converts the caller's lam.
struct NormalisedProblem {
  Problem p;
  double scale = 1.0;
  double lam_to_normalised = 1.0;
};

NormalisedProblem Normalise(const UsedSamples& used, int m) {
  const int n = static_cast<int>(used.x.size());
  NormalisedProblem out;
  const double x0 = used.x.front();
  out.scale = n > 1 ? (used.x.back() - used.x.front()) / (n - 1) : 1.0;
  double wmean = 0.0;
  for (double v : used.w) wmean += v;
  wmean /= n;
  Problem& p = out.p;
  p.m = m;
  p.n = n;
  p.u.resize(n);
  p.w.resize(n);
  p.y = used.y;
  for (int i = 0; i < n; ++i) {
    p.u[i] = (used.x[i] - x0) / out.scale;
    p.w[i] = used.w[i] / wmean;
  }
  out.lam_to_normalised = std::pow(out.scale, 1 - 2 * m) / wmean;
  return out;
}

// GCV over a grid of log10(lam) (normalised), then Brent around the best grid point; the
// normalised lam, and in *interpolates whether it is the search's lower end.
double LamByGcv(const Problem& p, const SmoothingSplineOptions& options, Workspace* ws,
                int* evaluations, bool* interpolates) {
  const double lo = options.gcv_log10_min;
  const double hi = std::max(options.gcv_log10_max, 2.0 * p.m * std::log10(p.n) + 2.0);
  Solution trial;
  auto gcv = [&](double l10) {
    Solve(p, std::pow(10.0, l10), true, ws, &trial);
    return trial.ok && std::isfinite(trial.gcv) ? trial.gcv
                                                : std::numeric_limits<double>::infinity();
  };
  const int steps = static_cast<int>(std::ceil((hi - lo) / options.gcv_grid_step));
  std::vector<double> grid(steps + 1), vals(steps + 1);
  int best = 0;
  for (int i = 0; i <= steps; ++i) {
    grid[i] = lo + (hi - lo) * i / steps;
    vals[i] = gcv(grid[i]);
    ++*evaluations;
    if (vals[i] < vals[best]) best = i;
  }
  const double a0 = grid[std::max(0, best - 1)], b0 = grid[std::min(steps, best + 1)];
  double l10 = BrentMinimize(gcv, a0, b0, options.gcv_tolerance, evaluations);
  if (!(gcv(l10) <= vals[best])) l10 = grid[best];
  // Within a hundredth of a decade of the lower end (Brent stops within its tolerance of it).
  *interpolates = l10 < lo + 0.01;
  return std::pow(10.0, l10);
}

// Solves with the given lam or the GCV one into *sol; the normalised lam used.
double SolveForLam(const NormalisedProblem& np, const SmoothingSplineOptions& options,
                   Solution* sol, SmoothingSplineSummary* sum) {
  Workspace ws;
  double lam_n;
  if (options.lam >= 0.0) {
    lam_n = options.lam * np.lam_to_normalised;
  } else {
    lam_n = LamByGcv(np.p, options, &ws, &sum->gcv_evaluations, &sum->gcv_interpolates);
    sum->lam_from_gcv = true;
  }
  Solve(np.p, lam_n, true, &ws, sol);
  if (!sol->ok)
    throw DataError("", "", "smoothing spline: the banded system is not positive definite");
  const int n = np.p.n;
  sum->gcv = sol->gcv;
  sum->effective_dof = n - sol->trace_residual;
  sum->residual_rms = std::sqrt(sol->rss / n);
  return lam_n;
}

// f^(m) on each piece as a polynomial of degree m - 1 in v = u - u_k (through m points) into
// fm_poly, and the Taylor coefficients m..2m-1 it gives into a (nc per knot).
void MthDerivativePieces(const Problem& p, const Solution& sol, std::vector<double>* fm_poly,
                         std::vector<double>* a) {
  const int m = p.m, n = p.n, nc = 2 * m;
  const int k = p.rows();
  SmallMatrix vander(m, m);
  SmallVector rhs(m);
  for (int piece = 0; piece + 1 < n; ++piece) {
    const int lo = std::max(0, piece - m + 1), hi = std::min(piece, k - 1);
    const double h = p.u[piece + 1] - p.u[piece];
    for (int g = 0; g < m; ++g) {
      const double v = h * (g + 1.0) / (m + 1.0);
      double val = 0.0;
      for (int i = lo; i <= hi; ++i) val += sol.c[i] * UnitBSpline(p.u, i, m, p.u[piece] + v);
      double pw = 1.0;
      for (int j = 0; j < m; ++j, pw *= v) vander(g, j) = pw;
      rhs[g] = val;
    }
    const SmallVector coef = vander.partialPivLu().solve(rhs);
    for (int j = 0; j < m; ++j) {
      (*fm_poly)[piece * m + j] = coef[j];
      (*a)[piece * nc + m + j] = coef[j] * Factorial(j) / Factorial(m + j);
    }
  }
}

// The Taylor coefficients 0..m-1 at each knot but the last: the fitted value, and the lower
// derivatives from the values at the nearest knots less the part f^(m) accounts for,
// F_k(u_j) = integral from u_k to u_j of (u_j - s)^(m-1)/(m-1)! f^(m)(s) ds.
void LowerCoefficients(const Problem& p, const std::vector<double>& g,
                       const std::vector<double>& fm_poly, std::vector<double>* a) {
  const int m = p.m, n = p.n, nc = 2 * m;
  double nodes[3], weights[3];
  GaussLegendre01(m, nodes, weights);
  auto particular = [&](int k, int j) {
    if (n <= m) return 0.0;
    double total = 0.0;
    const int from = std::min(k, j), to = std::max(k, j);
    for (int piece = from; piece < to; ++piece) {
      const double h = p.u[piece + 1] - p.u[piece];
      for (int q = 0; q < m; ++q) {
        const double v = nodes[q] * h;
        double fm = 0.0, pw = 1.0;
        for (int l = 0; l < m; ++l, pw *= v) fm += fm_poly[piece * m + l] * pw;
        total += weights[q] * h * std::pow(p.u[j] - (p.u[piece] + v), m - 1) * fm;
      }
    }
    total /= Factorial(m - 1);
    return j > k ? total : -total;
  };
  const int unknowns = std::min(m - 1, n - 1);
  for (int k = 0; k < n; ++k) {
    (*a)[k * nc] = g[k];
    if (unknowns == 0) continue;
    if (k == n - 1 && n > 1) continue;  // filled from the last piece (RightEnd)
    int others[3];
    int found = 0;
    for (int dist = 1; found < unknowns; ++dist) {
      if (k + dist < n) others[found++] = k + dist;
      if (found < unknowns && k - dist >= 0) others[found++] = k - dist;
    }
    SmallMatrix mat(unknowns, unknowns);
    SmallVector rhs(unknowns);
    for (int e = 0; e < unknowns; ++e) {
      const int j = others[e];
      const double du = p.u[j] - p.u[k];
      double pw = du;
      for (int l = 1; l <= unknowns; ++l, pw *= du) mat(e, l - 1) = pw;
      rhs[e] = g[j] - g[k] - particular(k, j);
    }
    const SmallVector sol_l = mat.partialPivLu().solve(rhs);
    for (int l = 1; l <= unknowns; ++l) (*a)[k * nc + l] = sol_l[l - 1];
  }
}

// Right extrapolation: derivatives 0..m-1 of the last piece at its end.
void RightEnd(const Problem& p, const std::vector<double>& g, std::vector<double>* a) {
  const int m = p.m, n = p.n, nc = 2 * m;
  if (n <= 1) return;
  const int k = n - 2;
  const double h = p.u[n - 1] - p.u[k];
  for (int d = 0; d < m; ++d) {
    double v = 0.0;
    for (int j = d; j < nc; ++j)
      v += (*a)[k * nc + j] * Factorial(j) / Factorial(j - d) * std::pow(h, j - d);
    (*a)[(n - 1) * nc + d] = v / Factorial(d);
  }
  (*a)[(n - 1) * nc] = g[n - 1];
}

}  // namespace

SmoothingSpline SmoothingSpline::Fit(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                     const Eigen::VectorXd& w,
                                     const SmoothingSplineOptions& options,
                                     SmoothingSplineSummary* summary) {
  if (!options.Check()) throw UsageError("smoothing spline: invalid options");
  if (x.size() != y.size() || (w.size() != 0 && w.size() != x.size())) {
    throw UsageError(fmt::format("smoothing spline: {} times, {} values, {} weights", x.size(),
                                 y.size(), w.size()));
  }
  const int m = options.order();
  const UsedSamples used = SelectSamples(x, y, w);
  const int n = static_cast<int>(used.x.size());
  SmoothingSplineSummary sum;
  sum.num_samples = static_cast<std::size_t>(x.size());
  sum.num_used = static_cast<std::size_t>(n);
  sum.gcv = kNaN;
  NormalisedProblem np = Normalise(used, m);

  SmoothingSpline spline;
  spline.order_ = m;
  spline.knots_ = used.x;
  const int nc = 2 * m;
  // Normalised Taylor coefficients per knot, and f^(m) per piece.
  std::vector<double> a(static_cast<std::size_t>(n) * nc, 0.0);
  std::vector<double> fm_poly(static_cast<std::size_t>(std::max(n - 1, 0)) * m, 0.0);
  Solution sol;
  if (n > m) {
    np.p.Build();
    spline.lam_ = SolveForLam(np, options, &sol, &sum) / np.lam_to_normalised;
    MthDerivativePieces(np.p, sol, &fm_poly, &a);
  } else {
    // Too few samples to smooth: the polynomial through them.
    spline.lam_ = options.lam >= 0.0 ? options.lam : 0.0;
    sol.g = used.y;
    sum.effective_dof = n;
  }
  sum.lam = spline.lam_;
  LowerCoefficients(np.p, sol.g, fm_poly, &a);
  RightEnd(np.p, sol.g, &a);
  // Back to the caller's units.
  spline.coeffs_.resize(a.size());
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < nc; ++j) {
      spline.coeffs_[k * nc + j] = a[k * nc + j] / std::pow(np.scale, j);
    }
  }
  spline.left_.assign(spline.coeffs_.begin(), spline.coeffs_.begin() + m);
  if (summary) *summary = sum;
  return spline;
}

double SmoothingSpline::Evaluate(double t, int derivative) const {
  if (knots_.empty() || !std::isfinite(t)) return kNaN;
  const int nc = 2 * order_;
  const double* c;
  double v;
  int top;  // highest coefficient index in use
  if (t < knots_.front()) {
    c = left_.data();
    v = t - knots_.front();
    top = order_ - 1;
  } else {
    std::size_t k = static_cast<std::size_t>(std::upper_bound(knots_.begin(), knots_.end(), t) -
                                             knots_.begin()) -
                    1;
    c = &coeffs_[k * nc];
    v = t - knots_[k];
    top = (k + 1 == knots_.size()) ? order_ - 1 : nc - 1;
  }
  double value = 0.0;
  for (int j = top; j >= derivative; --j) {
    double coef = c[j];
    for (int q = 0; q < derivative; ++q) coef *= (j - q);
    value = value * v + coef;
  }
  return value;
}

Eigen::VectorXd SmoothingSpline::Evaluate(const Eigen::VectorXd& t, int derivative) const {
  Eigen::VectorXd out(t.size());
  for (Eigen::Index i = 0; i < t.size(); ++i) out[i] = Evaluate(t[i], derivative);
  return out;
}

std::vector<double> SmoothingSpline::KnotValues() const {
  std::vector<double> out(knots_.size());
  for (std::size_t k = 0; k < knots_.size(); ++k) out[k] = coeffs_[k * 2 * order_];
  return out;
}

Eigen::VectorXd SmoothUniform(const Eigen::VectorXd& values, double rate_hz,
                              const ResampleOptions& options, SmoothingSplineSummary* summary) {
  std::vector<SmoothingSplineSummary> s;
  const Eigen::MatrixXd out = Resample(values, rate_hz, rate_hz, options, &s);
  if (summary) *summary = s.front();
  return out.col(0);
}

Eigen::MatrixXd Resample(const Eigen::MatrixXd& values, double rate_hz, double new_rate_hz,
                         const ResampleOptions& options,
                         std::vector<SmoothingSplineSummary>* summaries) {
  if (!options.Check()) throw UsageError("resample: invalid options");
  if (!(rate_hz > 0.0) || !(new_rate_hz > 0.0))
    throw UsageError("resample: rates must be positive");
  const Eigen::Index frames = values.rows();
  const Eigen::Index new_frames =
      frames == 0
          ? 0
          : static_cast<Eigen::Index>(std::floor((frames - 1) / rate_hz * new_rate_hz + 1e-9)) + 1;
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(new_frames, values.cols(), kNaN);
  if (summaries) summaries->assign(values.cols(), SmoothingSplineSummary{});
  Eigen::VectorXd x(frames);
  for (Eigen::Index i = 0; i < frames; ++i) x[i] = i / rate_hz;
  for (Eigen::Index col = 0; col < values.cols(); ++col) {
    const Eigen::VectorXd y = values.col(col);
    // Indices of finite samples, to find the gap each output time falls in.
    std::vector<Eigen::Index> finite;
    for (Eigen::Index i = 0; i < frames; ++i) {
      if (std::isfinite(y[i])) finite.push_back(i);
    }
    if (finite.empty()) continue;
    SmoothingSplineSummary sum;
    const SmoothingSpline spline =
        SmoothingSpline::Fit(x, y, Eigen::VectorXd(), options.spline, &sum);
    if (summaries) (*summaries)[col] = sum;
    std::size_t next = 0;  // first finite index with time >= t
    for (Eigen::Index j = 0; j < new_frames; ++j) {
      const double t = j / new_rate_hz;
      while (next < finite.size() && x[finite[next]] < t - 1e-12 / new_rate_hz) ++next;
      if (next == finite.size()) break;
      const double tn = x[finite[next]];
      if (std::abs(tn - t) > 1e-9 / rate_hz) {
        if (next == 0) continue;  // before the first sample
        const double gap_s = (finite[next] - finite[next - 1] - 1) / rate_hz;
        if (gap_s > options.max_gap_s) continue;
      }
      out(j, col) = spline.Evaluate(t);
    }
  }
  return out;
}

}  // namespace labial
