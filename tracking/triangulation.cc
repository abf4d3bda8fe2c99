#include "tracking/triangulation.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <Eigen/SVD>

#include "core/io/fingerprint.h"

namespace labial {

bool TriangulationOptions::Check() const { return max_iterations >= 0 && step_tolerance_mm > 0; }

Eigen::Vector2d ProjectIdeal(const ProjectionMatrix& P, const Eigen::Vector3d& point) {
  const Eigen::Vector3d x = P.leftCols<3>() * point + P.col(3);
  if (!(x.z() > 0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return x.head<2>() / x.z();
}

std::map<std::string, std::string> TriangulationOptions::ToMap() const {
  return {{"max_iterations", OptionValue(max_iterations)},
          {"step_tolerance_mm", OptionValue(step_tolerance_mm)},
          {"require_positive_depth", OptionValue(require_positive_depth)}};
}

double Depth(const ProjectionMatrix& P, const Eigen::Vector3d& point) {
  const double w = P.row(2).head<3>().dot(point) + P(2, 3);
  const double scale = P.row(2).head<3>().norm();
  return scale > 0 ? w / scale : w;
}

Eigen::Vector3d TriangulateLinear(const std::vector<ProjectionMatrix>& views,
                                  const std::vector<ViewObservation>& observations) {
  const Eigen::Vector3d nan = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (observations.size() < 2) return nan;
  // A^T A accumulated row by row (rows normalised per view, which conditions pixels ~1000 as
  // well as Hartley's scaling does): no allocation, and 4x4 whatever the number of views.
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  for (const ViewObservation& o : observations) {
    const ProjectionMatrix& P = views[o.view];
    for (int k = 0; k < 2; ++k) {
      const Eigen::Matrix<double, 1, 4> r = o.pixel[k] * P.row(2) - P.row(k);
      const double n2 = r.squaredNorm();
      if (n2 > 0) ata.noalias() += r.transpose() * r / n2;
    }
  }
  // Smallest eigenvector of A^T A: cheaper than an SVD of A for many views.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata);
  const Eigen::Vector4d X = eig.eigenvectors().col(0);
  if (std::abs(X[3]) < 1e-12) return nan;
  return X.head<3>() / X[3];
}

namespace {

// Sum of squared reprojection errors at p, with the Gauss-Newton normal equations (J^T J, J^T r)
// when asked; false when p is behind a view.
bool Normal(const std::vector<ProjectionMatrix>& views,
            const std::vector<ViewObservation>& observations, const Eigen::Vector3d& p,
            double* cost, Eigen::Matrix3d* jtj, Eigen::Vector3d* jtr) {
  *cost = 0;
  if (jtj != nullptr) {
    jtj->setZero();
    jtr->setZero();
  }
  for (const ViewObservation& o : observations) {
    const ProjectionMatrix& P = views[o.view];
    const Eigen::Vector3d h = P.leftCols<3>() * p + P.col(3);
    if (!(h.z() > 0)) return false;
    const double iz = 1.0 / h.z();
    const double u = h.x() * iz, v = h.y() * iz;
    const double ru = u - o.pixel.x(), rv = v - o.pixel.y();
    *cost += ru * ru + rv * rv;
    if (jtj != nullptr) {
      const Eigen::Vector3d ju = (P.row(0).head<3>() - u * P.row(2).head<3>()).transpose() * iz;
      const Eigen::Vector3d jv = (P.row(1).head<3>() - v * P.row(2).head<3>()).transpose() * iz;
      jtj->noalias() += ju * ju.transpose() + jv * jv.transpose();
      jtr->noalias() += ju * ru + jv * rv;
    }
  }
  return true;
}

}  // namespace

TriangulatedPoint TriangulatePoint(const std::vector<ProjectionMatrix>& views,
                                   const std::vector<ViewObservation>& observations,
                                   const TriangulationOptions& options) {
  TriangulatedPoint out;
  Eigen::Vector3d X = TriangulateLinear(views, observations);
  if (!X.allFinite()) return out;
  const int n = static_cast<int>(observations.size());
  double cost = 0;
  Eigen::Matrix3d H;
  Eigen::Vector3d g;
  if (!Normal(views, observations, X, &cost, &H, &g)) {
    if (options.require_positive_depth) return out;
  } else {
    double lambda = 1e-6;
    for (int it = 0; it < options.max_iterations; ++it) {
      Eigen::Matrix3d Hd = H;
      Hd.diagonal() *= (1.0 + lambda);
      const Eigen::Vector3d step = -Hd.ldlt().solve(g);
      if (!step.allFinite()) break;
      const Eigen::Vector3d candidate = X + step;
      double cost_c = 0;
      Eigen::Matrix3d Hc;
      Eigen::Vector3d gc;
      if (Normal(views, observations, candidate, &cost_c, &Hc, &gc) && cost_c <= cost) {
        X = candidate;
        cost = cost_c;
        H = Hc;
        g = gc;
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
