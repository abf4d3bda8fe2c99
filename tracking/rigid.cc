#include "tracking/rigid.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace labial {

bool RigidAlign(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to, Eigen::Isometry3d* pose) {
  if (from.cols() < 3 || from.cols() != to.cols()) return false;
  const Eigen::Vector3d mf = from.rowwise().mean();
  const Eigen::Vector3d mt = to.rowwise().mean();
  const Eigen::Matrix3Xd a = from.colwise() - mf;
  const Eigen::Matrix3Xd b = to.colwise() - mt;
  const Eigen::Matrix3d cov = b * a.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  // Collinear (or coincident) points leave the rotation about their line undetermined.
  if (!(s[1] > 1e-9 * std::max(1.0, s[0]))) return false;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * d * svd.matrixV().transpose();
  pose->setIdentity();
  pose->linear() = R;
  pose->translation() = mt - R * mf;
  return true;
}

}  // namespace labial
