#ifndef LABIAL_TRAINING_SIGMOID_COST_H_
#define LABIAL_TRAINING_SIGMOID_COST_H_

// Internal to labial_training (includes Ceres): the residual of one sample against the paper's
// Eq. 1, with analytic derivatives (checked by ceres::GradientChecker in sigmoid_fit_test.cc).

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>

namespace labial {
namespace internal {

// The logistic 1 / (1 + exp(-x)) without overflow for large |x|.
inline double Logistic(double x) {
  if (x >= 0.0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

// Residual r = Vi + (Vf - Vi) s(c (t - t0)) - v over one parameter block [Vi, Vf, c, t0].
//   dr/dVi = 1 - s, dr/dVf = s, dr/dc = (Vf - Vi) s (1 - s) (t - t0), dr/dt0 = -(Vf - Vi) s (1 - s)
//   c.
// With a floor (lip contact), the sample is of max(Sig(t), floor): the sigmoid is the virtual
// movement that contact stops, so where Sig(t) < floor the residual is floor - v and does not
// depend on the parameters (zero Jacobian).
class SigmoidResidual final : public ceres::SizedCostFunction<1, 4> {
 public:
  SigmoidResidual(double t, double v, double floor) : t_(t), v_(v), floor_(floor) {}

  // The caller (usually ceres::Problem) takes ownership. floor: -infinity for none.
  static ceres::CostFunction* Create(double t, double v, double floor) {
    return new SigmoidResidual(t, v, floor);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* p = parameters[0];
    const double vi = p[0], vf = p[1], c = p[2], t0 = p[3];
    const double dt = t_ - t0;
    const double s = Logistic(c * dt);
    const double sig = vi + (vf - vi) * s;
    if (sig < floor_) {
      residuals[0] = floor_ - v_;
      if (jacobians != nullptr && jacobians[0] != nullptr)
        std::fill(jacobians[0], jacobians[0] + 4, 0.0);
      return true;
    }
    residuals[0] = sig - v_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      const double one_minus_s = Logistic(-c * dt);  // exact where s saturates, unlike 1 - s
      const double ds = s * one_minus_s;
      double* j = jacobians[0];
      j[0] = one_minus_s;
      j[1] = s;
      j[2] = (vf - vi) * ds * dt;
      j[3] = -(vf - vi) * ds * c;
    }
    return true;
  }

 private:
  const double t_;
  const double v_;
  const double floor_;
};

}  // namespace internal
}  // namespace labial

#endif  // LABIAL_TRAINING_SIGMOID_COST_H_
