#ifndef LABIAL_TRACKING_GEOMETRY_TEST_UTIL_H_
#define LABIAL_TRACKING_GEOMETRY_TEST_UTIL_H_

// Synthetic rigs for the tracking tests (COLMAP SynthesizeDataset style): cameras looking at the
// origin from a given distance, ideal-pixel projection matrices.

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "tracking/triangulation.h"

namespace labial::testing {

// A camera at `center` looking at `target`, y down, focal f, principal point (cx, cy).
inline ProjectionMatrix LookAtCamera(const Eigen::Vector3d& center, const Eigen::Vector3d& target,
                                     double f = 1200, double cx = 320, double cy = 240) {
  const Eigen::Vector3d z = (target - center).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  Eigen::Matrix3d K;
  K << f, 0, cx, 0, f, cy, 0, 0, 1;
  ProjectionMatrix P;
  P.leftCols<3>() = K * R;
  P.col(3) = -K * R * center;
  return P;
}

// Cameras on a circle of radius `distance` around the origin in the x-z plane, spread over
// `spread_deg` degrees, all looking at the origin from -z.
inline std::vector<ProjectionMatrix> RingOfCameras(int n, double distance, double spread_deg) {
  std::vector<ProjectionMatrix> views;
  for (int i = 0; i < n; ++i) {
    const double a = (n == 1 ? 0.0 : (i / (n - 1.0) - 0.5)) * spread_deg * M_PI / 180.0;
    const Eigen::Vector3d c(distance * std::sin(a), -20.0 * (i % 2), -distance * std::cos(a));
    views.push_back(LookAtCamera(c, Eigen::Vector3d::Zero()));
  }
  return views;
}

}  // namespace labial::testing

#endif  // LABIAL_TRACKING_GEOMETRY_TEST_UTIL_H_
