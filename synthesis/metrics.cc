#include "synthesis/metrics.h"

#include <cmath>
#include <limits>

namespace labial {

void AgreementAccumulator::Add(double p, double m) {
  if (!std::isfinite(p) || !std::isfinite(m)) return;
  ++n_;
  sp_ += p;
  sm_ += m;
  spp_ += p * p;
  smm_ += m * m;
  spm_ += p * m;
  see_ += (p - m) * (p - m);
}

void AgreementAccumulator::Add(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured) {
  const Eigen::Index n = std::min(predicted.size(), measured.size());
  for (Eigen::Index i = 0; i < n; ++i) Add(predicted[i], measured[i]);
}

TrackAgreement AgreementAccumulator::Result(double span_mm) const {
  TrackAgreement a;
  a.n = n_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (n_ == 0) {
    a.rmse_mm = a.rmse_percent = a.r = nan;
    return a;
  }
  const double n = static_cast<double>(n_);
  a.rmse_mm = std::sqrt(see_ / n);
  a.rmse_percent = span_mm > 0 ? 100.0 * a.rmse_mm / span_mm : nan;
  const double vp = spp_ / n - (sp_ / n) * (sp_ / n);
  const double vm = smm_ / n - (sm_ / n) * (sm_ / n);
  const double cov = spm_ / n - (sp_ / n) * (sm_ / n);
  a.r = (n_ >= 2 && vp > 1e-18 && vm > 1e-18) ? cov / std::sqrt(vp * vm) : nan;
  return a;
}

TrackAgreement Agreement(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured,
                         double span_mm) {
  AgreementAccumulator acc;
  acc.Add(predicted, measured);
  return acc.Result(span_mm);
}

}  // namespace labial
