#include "tracking/triangulation.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace labial {

bool TriangulationOptions::Check() const { return max_iterations >= 0 && step_tolerance_mm > 0; }

Eigen::Vector2d ProjectIdeal(const ProjectionMatrix& P, const Eigen::Vector3d& point) {
  const Eigen::Vector3d x = P.leftCols<3>() * point + P.col(3);
  if (!(x.z() > 0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return x.head<2>() / x.z();
}

double Depth(const ProjectionMatrix& P, const Eigen::Vector3d& point) {
  const double w = P.row(2).head<3>().dot(point) + P(2, 3);
  const double scale = P.row(2).head<3>().norm();
  return scale > 0 ? w / scale : w;
}

Eigen::Vector3d TriangulateLinear(const std::vector<ProjectionMatrix>& views,
                                  const std::vector<ViewObservation>& observations) {
  const Eigen::Vector3d nan = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const int n = static_cast<int>(observations.size());
  if (n < 2) return nan;
  // Condition: translate and scale pixels per problem (Hartley), which matters for pixels ~1000.
  Eigen::MatrixXd A(2 * n, 4);
  for (int i = 0; i < n; ++i) {
    const ProjectionMatrix& P = views[observations[i].view];
    const Eigen::Vector2d& x = observations[i].pixel;
    Eigen::Matrix<double, 1, 4> r1 = x.x() * P.row(2) - P.row(0);
    Eigen::Matrix<double, 1, 4> r2 = x.y() * P.row(2) - P.row(1);
    const double s1 = r1.norm(), s2 = r2.norm();
    A.row(2 * i) = s1 > 0 ? Eigen::Matrix<double, 1, 4>(r1 / s1) : r1;
    A.row(2 * i + 1) = s2 > 0 ? Eigen::Matrix<double, 1, 4>(r2 / s2) : r2;
  }
  // Smallest eigenvector of A^T A (4x4): cheaper than an SVD of A for many views.
  const Eigen::Matrix4d ata = A.transpose() * A;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata);
  const Eigen::Vector4d X = eig.eigenvectors().col(0);
  if (std::abs(X[3]) < 1e-12) return nan;
  return X.head<3>() / X[3];
}

TriangulatedPoint TriangulatePoint(const std::vector<ProjectionMatrix>& views,
                                   const std::vector<ViewObservation>& observations,
                                   const TriangulationOptions& options) {
  TriangulatedPoint out;
  Eigen::Vector3d X = TriangulateLinear(views, observations);
  if (!X.allFinite()) return out;
  const int n = static_cast<int>(observations.size());
  auto residuals = [&](const Eigen::Vector3d& p, Eigen::VectorXd* r,
                       Eigen::Matrix<double, Eigen::Dynamic, 3>* J) -> bool {
    r->resize(2 * n);
    if (J != nullptr) J->resize(2 * n, 3);
    for (int i = 0; i < n; ++i) {
      const ProjectionMatrix& P = views[observations[i].view];
      const Eigen::Vector3d h = P.leftCols<3>() * p + P.col(3);
      if (!(h.z() > 0)) return false;
      const double iz = 1.0 / h.z();
      (*r)[2 * i] = h.x() * iz - observations[i].pixel.x();
      (*r)[2 * i + 1] = h.y() * iz - observations[i].pixel.y();
      if (J != nullptr) {
        J->row(2 * i) = (P.row(0).head<3>() - h.x() * iz * P.row(2).head<3>()) * iz;
        J->row(2 * i + 1) = (P.row(1).head<3>() - h.y() * iz * P.row(2).head<3>()) * iz;
      }
    }
    return true;
  };
  Eigen::VectorXd r;
  Eigen::Matrix<double, Eigen::Dynamic, 3> J;
  if (!residuals(X, &r, &J)) {
    if (options.require_positive_depth) return out;
  } else {
    double cost = r.squaredNorm();
    double lambda = 1e-6;
    for (int it = 0; it < options.max_iterations; ++it) {
      const Eigen::Matrix3d H = J.transpose() * J;
      const Eigen::Vector3d g = J.transpose() * r;
      Eigen::Matrix3d Hd = H;
      Hd.diagonal() *= (1.0 + lambda);
      const Eigen::Vector3d step = -Hd.ldlt().solve(g);
      if (!step.allFinite()) break;
      const Eigen::Vector3d candidate = X + step;
      Eigen::VectorXd rc;
      Eigen::Matrix<double, Eigen::Dynamic, 3> Jc;
      if (residuals(candidate, &rc, &Jc) && rc.squaredNorm() <= cost) {
        X = candidate;
        r = rc;
        J = Jc;
        cost = rc.squaredNorm();
        lambda = std::max(1e-9, lambda * 0.1);
        if (step.norm() < options.step_tolerance_mm) break;
      } else {
        lambda *= 10.0;
        if (lambda > 1e6) break;
      }
    }
  }
  if (options.require_positive_depth) {
    for (const ViewObservation& o : observations) {
      if (!(Depth(views[o.view], X) > 0)) return out;
    }
  }
  double sum = 0, worst = 0;
  for (const ViewObservation& o : observations) {
    const double e = (ProjectIdeal(views[o.view], X) - o.pixel).norm();
    sum += e * e;
    worst = std::max(worst, e);
  }
  out.position = X;
  out.rms_reprojection_px = std::sqrt(sum / n);
  out.max_reprojection_px = worst;
  out.valid = std::isfinite(out.rms_reprojection_px);
  return out;
}

}  // namespace labial
