#ifndef LABIAL_SYNTHESIS_METRICS_H_
#define LABIAL_SYNTHESIS_METRICS_H_

#include <cstddef>

#include <Eigen/Core>

namespace labial {

// Agreement of a predicted and a measured trajectory, over the samples where both are finite.
struct TrackAgreement {
  std::size_t n = 0;          // samples used
  double rmse_mm = 0.0;       // root mean squared error
  double rmse_percent = 0.0;  // rmse_mm as % of the parameter's full range (span_mm)
  double r = 0.0;             // Pearson correlation (NaN when either side is constant or n < 2)
};

// Running sums, so that agreements pool over sentences exactly (pooled RMSE and pooled r, not means
// of per-sentence figures).
class AgreementAccumulator {
 public:
  void Add(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured);
  void Add(double predicted, double measured);
  // span_mm: the parameter's full range (> 0).
  TrackAgreement Result(double span_mm) const;
  std::size_t n() const { return n_; }

 private:
  std::size_t n_ = 0;
  double sp_ = 0, sm_ = 0, spp_ = 0, smm_ = 0, spm_ = 0, see_ = 0;
};

TrackAgreement Agreement(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured,
                         double span_mm);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_METRICS_H_
