#ifndef LABIAL_SYNTHESIS_PCHIP_H_
#define LABIAL_SYNTHESIS_PCHIP_H_

#include <vector>

namespace labial {

// Shape-preserving piecewise cubic Hermite interpolation (Fritsch & Carlson 1980; the slopes of
// scipy.interpolate.PchipInterpolator) through values at uniformly spaced knots x0 + k h. Never
// overshoots the data: between two knots the curve stays within their values, and it is flat at
// local extrema. Local: the curve on [x_k, x_k+1] depends on knots k-1 .. k+2 only. Outside the
// knots it is held at the end values.
class UniformPchip {
 public:
  UniformPchip(double x0, double h, std::vector<double> values);
  double Evaluate(double x) const;

 private:
  double x0_, h_;
  std::vector<double> y_, slope_;
};

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_PCHIP_H_
