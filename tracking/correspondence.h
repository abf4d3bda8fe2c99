#ifndef LABIAL_TRACKING_CORRESPONDENCE_H_
#define LABIAL_TRACKING_CORRESPONDENCE_H_

// Correspondence of unlabelled 2D marker centres between calibrated views, and their
// triangulation, in one frame.
//
// Two views (a stereo pair): every left/right pair within the epipolar gate gets a cost, the
// symmetric distance of the pair to each other's epipolar lines (pixels) plus, optionally, a
// penalty on the triangulated depth's distance from the expected working depth; the pairs are then
// chosen by a global optimal assignment (Hungarian), which resolves markers sharing an epipolar
// line far better than a nearest-line rule.
//
// N > 2 views (a mocap system): every pair of views proposes candidates (pairs within the epipolar
// gate), each candidate gathers the other views' points that its triangulation reprojects onto
// within the reprojection gate, and candidates are accepted greedily by number of views, then by
// reprojection error, each 2D point used at most once. Accepted points are re-triangulated from all
// their views (linear, then refined on reprojection error).

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tracking/triangulation.h"

namespace labial {

struct CorrespondenceOptions {
  // Maximum distance of a point to the epipolar line of its match, ideal pixels.
  double max_epipolar_px = 2.0;
  // Maximum reprojection error of a view supporting a multi-view point, ideal pixels; also the
  // limit on the RMS reprojection error of an accepted point.
  double max_reprojection_px = 2.5;
  // Depth range of valid points in every view, mm (rejects ghost matches behind or far away).
  double min_depth_mm = 1.0;
  double max_depth_mm = 1e5;
  // Stereo cost: + depth_weight * |depth - expected_depth_mm| / expected_depth_mm, for the depth
  // in the first view; expected_depth_mm <= 0 disables it.
  double expected_depth_mm = 0.0;
  double depth_weight = 0.0;
  // Minimum number of views of an accepted point (2 or more).
  int min_views = 2;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

// A triangulated marker in one frame.
struct FramePoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, mm
  double rms_reprojection_px = 0.0;
  std::vector<int> detection;  // per view: index of its 2D point, or -1
  int num_views() const;
};

struct CorrespondenceStats {
  int candidates = 0;  // pairs within the epipolar gate
  int accepted = 0;    // points triangulated
};

// Matches and triangulates one frame. `views` are ideal-pixel projection matrices, `points[v]` the
// ideal (undistorted) 2D centres in view v. Thread-safe; the matrices must outlive the call only.
std::vector<FramePoint> MatchAndTriangulate(const std::vector<ProjectionMatrix>& views,
                                            const std::vector<std::vector<Eigen::Vector2d>>& points,
                                            const CorrespondenceOptions& options,
                                            const TriangulationOptions& triangulation,
                                            CorrespondenceStats* stats = nullptr);

// The same for many frames of one rig: the views' fundamental matrices are computed once.
// Thread-safe (Match is const).
class FrameMatcher {
 public:
  FrameMatcher(std::vector<ProjectionMatrix> views, const CorrespondenceOptions& options,
               const TriangulationOptions& triangulation);
  std::vector<FramePoint> Match(const std::vector<std::vector<Eigen::Vector2d>>& points,
                                CorrespondenceStats* stats = nullptr) const;
  const std::vector<ProjectionMatrix>& views() const { return views_; }

 private:
  std::vector<ProjectionMatrix> views_;
  CorrespondenceOptions options_;
  TriangulationOptions triangulation_;
  std::vector<Eigen::Matrix3d> fundamental_;  // [a * n + b] for views a < b
};

// The fundamental matrix between two ideal-pixel views: x2^T F x1 = 0.
Eigen::Matrix3d FundamentalFromProjections(const ProjectionMatrix& P1, const ProjectionMatrix& P2);

// Distance (pixels) of x2 to the epipolar line F x1, and of x1 to F^T x2, averaged.
double SymmetricEpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1,
                                 const Eigen::Vector2d& x2);

}  // namespace labial

#endif  // LABIAL_TRACKING_CORRESPONDENCE_H_
