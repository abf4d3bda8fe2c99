#ifndef LABIAL_TRACKING_RIGID_H_
#define LABIAL_TRACKING_RIGID_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace labial {

// Least-squares rigid motion (rotation + translation, no scale; Kabsch / Umeyama) that maps the
// columns of `from` onto those of `to`: minimises sum_i |R from_i + t - to_i|^2. Needs >= 3
// non-collinear points; returns false (and leaves the output untouched) otherwise.
bool RigidAlign(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to, Eigen::Isometry3d* pose);

}  // namespace labial

#endif  // LABIAL_TRACKING_RIGID_H_
