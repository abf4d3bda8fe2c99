#ifndef LABIAL_TRACKING_TRIANGULATION_H_
#define LABIAL_TRACKING_TRIANGULATION_H_

// Triangulation of one 3D point from its images in N >= 2 calibrated views. Views are given as
// 3x4 projection matrices onto IDEAL (undistorted) pixels, and observations as ideal pixels: the
// calibration's undistortion (OpenCV's model, or a mocap vendor's) is applied before, so this code
// serves any camera model.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace labial {

using ProjectionMatrix = Eigen::Matrix<double, 3, 4>;

// One image of a point: which view, and where (ideal pixels).
struct ViewObservation {
  int view = 0;
  Eigen::Vector2d pixel;
};

struct TriangulationOptions {
  // Gauss-Newton (Levenberg-Marquardt damped) refinement of the linear solution on the sum of
  // squared reprojection errors. 0 keeps the linear (DLT) solution.
  int max_iterations = 10;
  // Stop when the update is below this, mm.
  double step_tolerance_mm = 1e-7;
  // Points whose depth is not positive in every view are rejected.
  bool require_positive_depth = true;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

struct TriangulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, mm
  double rms_reprojection_px = 0.0;                    // over the observations
  double max_reprojection_px = 0.0;
  bool valid = false;  // false: degenerate geometry or a view with the point behind it
};

// Linear triangulation (DLT): the homogeneous least-squares solution, rows normalised per view.
// Needs >= 2 observations in distinct views; returns NaN for degenerate input.
Eigen::Vector3d TriangulateLinear(const std::vector<ProjectionMatrix>& views,
                                  const std::vector<ViewObservation>& observations);

// DLT, then refinement on reprojection error.
TriangulatedPoint TriangulatePoint(const std::vector<ProjectionMatrix>& views,
                                   const std::vector<ViewObservation>& observations,
                                   const TriangulationOptions& options = TriangulationOptions());

// Projects a world point (mm) with P to ideal pixels; NaN behind the camera.
Eigen::Vector2d ProjectIdeal(const ProjectionMatrix& P, const Eigen::Vector3d& point);

// Depth of a world point in view P (sign of the third homogeneous coordinate, scaled by the
// norm of the third row's rotation part, so it is in mm for P = K [R | t]).
double Depth(const ProjectionMatrix& P, const Eigen::Vector3d& point);

}  // namespace labial

#endif  // LABIAL_TRACKING_TRIANGULATION_H_
