#ifndef LABIAL_TRACKING_MARKER_TRACKER_H_
#define LABIAL_TRACKING_MARKER_TRACKER_H_

// 3D tracks with stable marker identities from unlabelled 3D points per frame.
//
// 1. Labelling: the speaker's marker template (names + positions in any frame, e.g. the head
//    frame) is rigidly aligned to the points of the first frames: three well-spread template
//    markers (the rigid ones when given) are matched to every triple of points whose pairwise
//    distances agree, each hypothesis is scored by a gated optimal assignment of the whole template
//    and refined by Kabsch on its matches; the best labels the first frame where the whole template
//    (or the most of it) is found.
// 2. Frame to frame, forward and backward from that frame: each marker's position is predicted with
//    constant velocity (an alpha-beta filter; the velocity is no longer applied after
//    `max_extrapolation_frames` unseen frames), and markers are
//    assigned to the frame's points by a gated optimal assignment (Hungarian) on squared distance;
//    the gate grows while a marker is unseen.
// 3. Re-identification (tracking/reidentification.h): after a gap too long for continuity to
//    vouch for the marker, its identity is decided by the markers that move rigidly with it
//    (learnt from the frames where they were seen together); unassigned tracklets are given the
//    identity of a lost marker they fit unambiguously, and the tracker's own reacquisitions that
//    its partners contradict are undone.
// 4. Gaps: runs of unseen frames between two observations, up to `max_fill_gap_s`, are filled with
//    the smoothing spline (core/numerics/smoothing_spline.h) fitted to the observed samples around
//    them; longer gaps, and frames before a marker's first or after its last observation, stay NaN
//    and are reported.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/tracks.h"
#include "tracking/reidentification.h"

namespace labial {

struct TrackerOptions {
  // Labelling: a template marker matches a point within this distance after the rigid alignment
  // (mm); also the tolerance on pairwise distances of the three anchor markers.
  double template_gate_mm = 10.0;
  // Frames searched from the start for the labelling frame.
  int label_search_frames = 30;
  // Frame to frame: maximum distance from the prediction (mm), its growth per unseen frame, cap.
  double gate_mm = 6.0;
  double gate_growth_mm_per_frame = 1.0;
  double max_gate_mm = 15.0;
  // Constant-velocity extrapolation over at most this many unseen frames; then the last velocity
  // stops being applied. 1 for faces: lips meeting at a closure merge into one point, and a
  // lip extrapolated past the other takes its point when they part (the demo corpus had 4 UL/LL
  // swaps with 3); gait, where a marker moves steadily through short dropouts, wants ~25 at
  // 250 Hz.
  int max_extrapolation_frames = 1;
  // Alpha-beta filter of each marker's position and velocity (the prediction's state): shares of
  // the innovation (measurement - prediction) added to the position and, per frame, to the
  // velocity. 1 and 1 would follow every measurement; the defaults satisfy Kalata's
  // beta = alpha^2 / (2 - alpha) for a constant-velocity target in white noise.
  double position_gain = 0.75;
  double velocity_gain = 0.45;
  // Gaps of at most this duration are filled by the smoothing spline (s); longer ones stay NaN.
  double max_fill_gap_s = 0.1;
  // Observed frames used on each side of a gap for the spline.
  int fill_context_frames = 10;
  // Re-identification of markers found again after a gap longer than max_fill_gap_s.
  ReidentificationOptions reidentification;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

// A run of frames without an observation of one marker.
struct MarkerGap {
  int marker = 0;
  int first_frame = 0;
  int num_frames = 0;
  bool filled = false;  // filled by the spline (short, inside the observed span)
};

struct TrackingSummary {
  int num_frames = 0;
  int num_markers = 0;
  int label_frame = -1;             // frame labelled against the template; -1: labelling failed
  int labelled_markers = 0;         // template markers found in that frame
  double label_rms_mm = 0.0;        // RMS template residual after the rigid alignment there
  long marker_frames_observed = 0;  // marker-frames with a measured point
  long marker_frames_filled = 0;    // marker-frames filled by the spline
  long marker_frames_missing = 0;   // marker-frames left NaN
  long unassigned_points = 0;       // points of any frame that no marker took (ghosts, extras)
  // Times a marker was found again after being unseen. Those after a gap longer than
  // max_fill_gap_s that neither continuity nor the marker's rigid partners vouch for (a marker
  // with no partner in view) are counted as identity changes.
  int reacquisitions = 0;
  int identity_changes = 0;
  ReidentificationSummary reidentification;
  std::vector<MarkerGap> gaps;
  std::string BriefReport() const;
};

// Tracks `names.size()` markers through `points` (per frame, unlabelled, mm). `template_positions`
// gives each named marker's position in any rigid frame (the head frame of a template). When
// `anchor_markers` (indices into names, e.g. the rigid ones) has >= 3 entries, they seed the
// labelling. Returns tracks in the points' frame (kWorld) at rate_hz, NaN where unseen and
// unfilled. Throws DataError (without file) when labelling fails on every searched frame.
MarkerTracks TrackMarkers(const std::vector<std::vector<Eigen::Vector3d>>& points,
                          const std::vector<std::string>& names,
                          const std::vector<Eigen::Vector3d>& template_positions,
                          const std::vector<int>& anchor_markers, double rate_hz,
                          const TrackerOptions& options, TrackingSummary* summary = nullptr);

// Fills the short gaps of `tracks` in place (see TrackerOptions) and returns all gaps.
std::vector<MarkerGap> FillShortGaps(MarkerTracks* tracks, const TrackerOptions& options);

}  // namespace labial

#endif  // LABIAL_TRACKING_MARKER_TRACKER_H_
