#ifndef LABIAL_TRACKING_HEAD_MOTION_H_
#define LABIAL_TRACKING_HEAD_MOTION_H_

// Head motion removed with the rigid markers (forehead, nose): in every frame, the least-squares
// rigid motion (Kabsch, no scale) that brings the frame's rigid markers onto their mean positions
// is applied to all markers. The mean positions are found by generalised Procrustes (align every
// frame to the current mean, average, repeat). When reference positions are given (the template's
// rigid markers, which define the head frame's axes), the mean is expressed in their frame.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/tracks.h"

namespace labial {

struct HeadMotionOptions {
  // Procrustes iterations (align to the mean, recompute the mean).
  int iterations = 3;
  // Frames with fewer visible rigid markers than this get NaN for every marker (>= 3).
  int min_rigid_markers = 3;
  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

struct HeadMotionSummary {
  int frames_aligned = 0;
  int frames_without_pose = 0;  // too few rigid markers visible
  double rigid_rms_mm = 0.0;    // RMS residual of the rigid markers after alignment
  double rigid_max_mm = 0.0;    // largest residual of one rigid marker in one frame
  std::string BriefReport() const;
};

// `world` in frame kWorld; `rigid` names its rigid markers (>= 3, all present in world.names;
// else DataError). `reference`, when not empty, holds positions of the rigid markers (same order
// as `rigid`) in the desired head frame. Returns the tracks in frame kHead.
MarkerTracks RemoveHeadMotion(const MarkerTracks& world, const std::vector<std::string>& rigid,
                              const std::vector<Eigen::Vector3d>& reference,
                              const HeadMotionOptions& options,
                              HeadMotionSummary* summary = nullptr);

}  // namespace labial

#endif  // LABIAL_TRACKING_HEAD_MOTION_H_
