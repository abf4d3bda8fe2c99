#ifndef LABIAL_TRACKING_REIDENTIFICATION_H_
#define LABIAL_TRACKING_REIDENTIFICATION_H_

// Re-identification of markers that are lost and reappear, for any marker layout.
//
// Frame-to-frame tracking (marker_tracker.h) keeps an identity only while the marker is seen
// often enough for its motion to vouch for it. Once a marker has been unseen longer than that (it
// left the volume, it was hidden, its points became too noisy to follow), a point that comes
// near its extrapolated position may as well be another marker. This stage decides such frames
// by the markers that move rigidly with the lost one:
//
// 1. Trusted observations: each marker's run of frames around the labelled frame, continuous up
//    to gaps the tracker may bridge (`max_bridge_frames`). Later runs, after longer gaps, are only
//    the tracker's hypotheses ("hint" runs).
// 2. Rigid partners, learnt from the frames where two markers were both observed: pairs whose
//    distance stays near its median (90 % of the frames within `rigid_spread_mm`) are partners,
//    with that median and spread.
// 3. Candidates: the hint runs and the tracklets of the points no marker took (linked frame to
//    frame by constant-velocity prediction and gated optimal assignment, as the tracker does).
// 4. A candidate fits a marker when the marker is not observed in any of the candidate's frames
//    and the candidate's distances to the marker's partners, in the frames where they were
//    observed, agree with the learnt ones: at least `min_checks` checks (partner x frame),
//    `min_pass_share` of them within tolerance, and more partners whose median distance over the
//    candidate is the learnt one (to within the pair's spread) than partners whose is not. It is
//    given that identity only when the match is unambiguous: it fits no other marker, and no
//    other candidate overlapping it in time fits that marker; when it fits several, or shares
//    its marker with such a competitor, only a candidate that continues the marker's own run
//    (starting within `max_bridge_frames` of it, near where its motion leads) while no competitor
//    does is given it. A wrong identity is worse than a gap, so ambiguous candidates are left
//    unlabelled. A hint run that its partners clearly contradict (most checks fail, more
//    partners disagree than agree) is rejected. Accepted candidates add observations (and
//    partners' evidence), so the decisions repeat until nothing changes.
// 5. Hint runs without enough evidence either way (a marker with no rigid partner in view) are
//    kept, as the tracker proposed them, unless they fit another marker or another candidate in
//    their frames fits theirs; only the tracker's extrapolation proposed them, so they are counted
//    as identity changes (TrackingSummary).
//
// Distances, not a predicted position: they need no three partners in view (one or two suffice
// over many frames), at the price of mirror images (a point at the same distances from every
// partner), which the ambiguity rule leaves unlabelled.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace labial {

struct ReidentificationOptions {
  // Off: the tracker's frame-to-frame hypotheses are kept as they are.
  bool enabled = true;
  // Rigid partners: 90 % of the co-observed frames within this distance of the pair's median
  // distance (mm), over at least `min_pair_frames` frames.
  double rigid_spread_mm = 4.0;
  int min_pair_frames = 15;
  // A distance check passes within max(min_tolerance_mm, tolerance_factor x the pair's spread).
  double min_tolerance_mm = 3.0;
  double tolerance_factor = 2.5;
  // Evidence needed for a decision: checks (partner x frame) and the share of them that pass.
  int min_checks = 12;
  double min_pass_share = 0.8;
  // Of the checks, at least this many distinct partners (a single distance is a sphere).
  int min_partners = 1;
  // Tracklets of unassigned points shorter than this (frames observed) are not candidates.
  int min_tracklet_frames = 3;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

// How tracklets of unassigned points are linked frame to frame (the tracker's own gating).
struct TrackletLinkOptions {
  double gate_mm = 6.0;                   // max distance from the prediction (mm)
  double gate_growth_mm_per_frame = 1.0;  // while unseen
  double max_gate_mm = 15.0;
  int max_extrapolation_frames = 1;  // the velocity is applied over at most this many frames
  int max_bridge_frames = 0;         // unseen frames a tracklet (and a trusted run) may bridge
  double position_gain = 0.75;       // alpha-beta filter gains (TrackerOptions)
  double velocity_gain = 0.45;
};

struct ReidentificationSummary {
  int rigid_pairs = 0;           // partner pairs learnt (last round)
  int tracklets = 0;             // tracklets of unassigned points that were candidates
  int verified_runs = 0;         // hint runs confirmed by their partners' distances
  int rejected_runs = 0;         // hint runs contradicted by them (their frames left unseen)
  int unverified_runs = 0;       // hint runs kept without evidence either way
  int reidentified = 0;          // tracklets given an identity by their partners' distances
  long reidentified_frames = 0;  // marker-frames those added
  int ambiguous = 0;             // candidates left unlabelled as ambiguous (last round)
};

// `point_of[marker][frame]` is the index into points[frame] of the marker's point, -1 when unseen
// (the tracker's output); it is rewritten with the decisions above. `label_frame` is the frame
// labelled against the template.
void Reidentify(const std::vector<std::vector<Eigen::Vector3d>>& points, int label_frame,
                const TrackletLinkOptions& link, const ReidentificationOptions& options,
                std::vector<std::vector<int>>* point_of, ReidentificationSummary* summary);

}  // namespace labial

#endif  // LABIAL_TRACKING_REIDENTIFICATION_H_
