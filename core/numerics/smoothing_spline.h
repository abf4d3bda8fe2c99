#ifndef LABIAL_CORE_NUMERICS_SMOOTHING_SPLINE_H_
#define LABIAL_CORE_NUMERICS_SMOOTHING_SPLINE_H_

// Regularising (smoothing) splines, Reinsch style, in O(n) time and memory.
//
// The spline f of odd degree 2m-1 (cubic m = 2, quintic m = 3) minimises
//
//   sum_i w_i (y_i - f(x_i))^2 + lam * integral_{x_1}^{x_n} (f^(m)(u))^2 du,
//
// the objective of scipy.interpolate.make_smoothing_spline (cubic): f is the natural spline with
// knots at the samples. Samples with NaN value or zero weight are skipped (gaps): they do not
// constrain f, which bridges them smoothly. When lam is not given it minimises the generalised
// cross-validation criterion of scipy 1.10 (Wahba; Hutchinson & de Hoog 1985):
//
//   GCV(lam) = (1/n) sum_i (y_i - f(x_i))^2 / (1 - tr(A(lam)) / n)^2,
//
// n the number of samples used, A the hat matrix (f(x) = A y). The residuals are unweighted, as in
// scipy. The trace uses the band of the inverse of the banded system (Hutchinson & de Hoog), so
// every evaluation of GCV costs O(n). The search runs over log10(lam) (a grid, then Brent), so it
// finds lam at any scale of x and y (scipy searches lam in (0, n) only, to an absolute 1e-5: on
// the Haskins EMA sample's lip aperture it stops at 4.5e-6, where GCV is 200 times its value at
// the interpolating end that this search reaches).

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace labial {

struct SmoothingSplineOptions {
  // Spline degree: 3 (cubic, penalty on f'') or 5 (quintic, penalty on f''').
  int degree = 3;
  // Smoothing weight in units of y^2 / x^(2m-1) per unit weight (x^-3 for cubic when y is
  // dimensionless). Negative: chosen by GCV. 0: interpolation.
  double lam = -1.0;
  // GCV search range, in decades of the scale-free smoothing lam / (mean(w) * h^(2m-1)), h the mean
  // sample spacing. The default spans interpolation (-6) to a near-polynomial fit; the upper end
  // is raised to 2m * log10(n) + 2 when that is larger.
  double gcv_log10_min = -6.0;
  double gcv_log10_max = 10.0;
  // Grid step of the first pass (decades), then Brent refines to this tolerance (decades).
  double gcv_grid_step = 1.0;
  double gcv_tolerance = 1e-7;

  int order() const { return (degree + 1) / 2; }  // m
  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

struct SmoothingSplineSummary {
  std::size_t num_samples = 0;  // samples given
  std::size_t num_used = 0;     // samples with a finite value and a positive weight
  double lam = 0.0;             // the smoothing used, in the caller's units
  bool lam_from_gcv = false;
  // GCV fell all the way to the interpolating end of its search (gcv_log10_min): the samples show
  // no noise that it can tell from the signal (pre-filtered or noiseless recordings, such as real
  // EMA), so they are interpolated; a given lam smooths them.
  bool gcv_interpolates = false;
  double gcv = 0.0;                 // GCV at lam (NaN when not computed)
  double effective_dof = 0.0;       // tr(A)
  double residual_rms = 0.0;        // unweighted RMS of y - f over the used samples
  int gcv_evaluations = 0;          // number of O(n) GCV evaluations
  std::string BriefReport() const;  // one line
};

// A fitted spline. Cheap to copy (vectors of per-knot coefficients). Evaluation is O(log n) per
// point (binary search), O(1) amortised for sorted query vectors.
class SmoothingSpline {
 public:
  SmoothingSpline() = default;

  // Fits the spline to (x, y) with weights w (empty: all 1). x must be finite and strictly
  // increasing over the used samples; weights non-negative and finite. At least one sample must be
  // used. Throws DataError (with `place` naming the sample) for bad input, UsageError when the
  // options fail Check(). With fewer than m + 1 used samples the fit is the interpolating
  // polynomial of degree (used - 1).
  static SmoothingSpline Fit(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                             const Eigen::VectorXd& w, const SmoothingSplineOptions& options,
                             SmoothingSplineSummary* summary = nullptr);

  // Value (derivative 0) or derivative of order `derivative` (0 .. degree) at t. Outside
  // [x_first, x_last] the natural spline continues as a polynomial of degree m - 1.
  double Evaluate(double t, int derivative = 0) const;
  Eigen::VectorXd Evaluate(const Eigen::VectorXd& t, int derivative = 0) const;

  // The fitted values at the used knots and the knots themselves.
  const std::vector<double>& knots() const { return knots_; }
  std::vector<double> KnotValues() const;
  double lam() const { return lam_; }
  int degree() const { return 2 * order_ - 1; }
  bool empty() const { return knots_.empty(); }
  double first_knot() const { return knots_.front(); }
  double last_knot() const { return knots_.back(); }

 private:
  int order_ = 2;
  double lam_ = 0.0;
  std::vector<double> knots_;
  // Taylor coefficients at knot k of the piece [knots_[k], knots_[k+1]]: f(knot_k + u) =
  // sum_j coeffs_[k * (degree + 1) + j] * u^j. The last knot holds the piece to the right.
  std::vector<double> coeffs_;
  // Coefficients of the left extrapolation polynomial (degree m - 1) about knots_[0].
  std::vector<double> left_;
};

// Smooths one uniformly sampled channel (NaN gaps) and returns the smoothed samples on the same
// frames. Gaps are filled by the spline when shorter than `max_gap_s`, else left NaN. Frames
// before the first / after the last finite sample stay NaN.
struct ResampleOptions {
  SmoothingSplineOptions spline;
  // Gaps (runs of NaN) longer than this (s) stay NaN in the output; infinity fills every gap.
  double max_gap_s = 0.25;
  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

Eigen::VectorXd SmoothUniform(const Eigen::VectorXd& values, double rate_hz,
                              const ResampleOptions& options,
                              SmoothingSplineSummary* summary = nullptr);

// Smooths each column of `values` (frames x channels, sampled at rate_hz from start_s, NaN gaps)
// and samples the splines at new_rate_hz over the same time span, from start_s. Returns
// new frames x channels. An all-NaN column stays all NaN. `summaries`, if given, gets one entry
// per column.
Eigen::MatrixXd Resample(const Eigen::MatrixXd& values, double rate_hz, double new_rate_hz,
                         const ResampleOptions& options,
                         std::vector<SmoothingSplineSummary>* summaries = nullptr);

}  // namespace labial

#endif  // LABIAL_CORE_NUMERICS_SMOOTHING_SPLINE_H_
