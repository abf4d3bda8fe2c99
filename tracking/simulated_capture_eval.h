#ifndef LABIAL_TRACKING_SIMULATED_CAPTURE_EVAL_H_
#define LABIAL_TRACKING_SIMULATED_CAPTURE_EVAL_H_

// Scores `labial capture`'s markers on a simulated corpus against the simulator's ground truth
// (truth/<id>.h5: markers in the world = left camera frame and in the head frame), for the
// tracking tests and bench/tracking/simulated_capture_bench (header-only, test and bench code).
// The parameters computed from the captured markers are scored a stage up, by
// params/captured_params_eval.h.
//   3D error: |ours - truth| per marker-frame, world frame (ours: the calibration's left camera,
//             calibrated from the simulator's chessboard renders, not its true cameras).
//             Also in the head frame (ours: aligned on the rigid markers' template positions;
//             truth: markers_head), which the calibration's absolute pose does not affect.
//   Identity swaps: marker-frames where our marker lies nearer another truth marker than its own
//             (and over 3 mm from its own), and the runs of them (swap events).
//   Recovered: our marker-frames measured or filled, over the truth's marker-frames.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/track_file.h"
#include "core/tracks.h"

namespace labial::testing {

struct SimulatedCaptureScore {
  int items = 0;
  long truth_marker_frames = 0;
  long recovered_marker_frames = 0;
  long swapped_marker_frames = 0;
  int swap_events = 0;
  std::vector<std::string> swaps;      // "item marker: frames F..L on TRUTH_MARKER"
  std::vector<double> errors_mm;       // per recovered marker-frame (world frame)
  std::vector<double> head_errors_mm;  // the same in the head frame (calibration-pose free)

  double Percentile(double q) const { return PercentileOf(errors_mm, q); }
  double HeadPercentile(double q) const { return PercentileOf(head_errors_mm, q); }
  static double PercentileOf(std::vector<double> e, double q) {
    if (e.empty()) return NAN;
    const std::size_t k = std::min(e.size() - 1, static_cast<std::size_t>(q * e.size()));
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(k), e.end());
    return e[k];
  }
  double Recovered() const {
    return truth_marker_frames > 0 ? static_cast<double>(recovered_marker_frames) /
                                         static_cast<double>(truth_marker_frames)
                                   : 0.0;
  }
};

// Adds item `id`: our capture output `ours_file` against the corpus's truth file.
inline void ScoreCapturedItem(const std::string& id, const std::filesystem::path& ours_file,
                              const std::filesystem::path& truth_file,
                              SimulatedCaptureScore* score) {
  const TrackFileReader ours_reader(ours_file);
  const TrackFileReader truth_reader(truth_file);
  const MarkerTracks truth = truth_reader.ReadMarkers(id);
  const MarkerTracks head = ours_reader.ReadMarkers(id);
  MarkerTracks world = head;
  if (head.frame == MarkerFrame::kHead) {
    const ExtraTrack w = ours_reader.ReadExtra(id, "markers_world");
    world.positions = w.values;
    world.frame = MarkerFrame::kWorld;
  }
  ++score->items;
  // The truth's head-frame markers (extra markers_head, columns NAME.x NAME.y NAME.z).
  const ExtraTrack truth_head = truth_reader.ReadExtra(id, "markers_head");
  auto truth_head_column = [&](const std::string& name) -> int {
    for (std::size_t c = 0; c < truth_head.columns.size(); ++c) {
      if (truth_head.columns[c] == name + ".x") return static_cast<int>(c);
    }
    return -1;
  };
  const std::size_t frames = std::min(truth.num_frames(), world.num_frames());
  std::vector<int> own(world.num_markers(), -1);
  for (std::size_t k = 0; k < world.num_markers(); ++k) {
    const auto it = std::find(truth.names.begin(), truth.names.end(), world.names[k]);
    if (it != truth.names.end()) own[k] = static_cast<int>(it - truth.names.begin());
  }
  for (std::size_t k = 0; k < world.num_markers(); ++k) {
    if (own[k] < 0) continue;
    bool in_swap = false;
    for (std::size_t f = 0; f < frames; ++f) {
      const Eigen::Vector3d t = truth.Position(f, own[k]);
      if (!t.allFinite()) continue;
      ++score->truth_marker_frames;
      const Eigen::Vector3d p = world.Position(f, k);
      if (!p.allFinite()) {
        in_swap = false;
        continue;
      }
      ++score->recovered_marker_frames;
      const double d_own = (p - t).norm();
      score->errors_mm.push_back(d_own);
      const int hc = truth_head_column(world.names[k]);
      if (head.frame == MarkerFrame::kHead && hc >= 0 &&
          f < static_cast<std::size_t>(truth_head.values.rows())) {
        const Eigen::Vector3d th = truth_head.values.block<1, 3>(f, hc).transpose();
        const Eigen::Vector3d oh = head.Position(f, k);
        if (th.allFinite() && oh.allFinite()) score->head_errors_mm.push_back((oh - th).norm());
      }
      double d_other = 1e300;
      for (std::size_t m = 0; m < truth.num_markers(); ++m) {
        if (static_cast<int>(m) == own[k]) continue;
        const Eigen::Vector3d o = truth.Position(f, m);
        if (o.allFinite()) d_other = std::min(d_other, (p - o).norm());
      }
      const bool swapped = d_other < d_own && d_own > 3.0;
      score->swapped_marker_frames += swapped;
      if (swapped && !in_swap) {
        ++score->swap_events;
        int nearest = -1;
        for (std::size_t m = 0; m < truth.num_markers(); ++m) {
          const Eigen::Vector3d o = truth.Position(f, m);
          if (static_cast<int>(m) != own[k] && o.allFinite() && (p - o).norm() <= d_other) {
            nearest = static_cast<int>(m);
          }
        }
        score->swaps.push_back(id + " " + world.names[k] + ": from frame " + std::to_string(f) +
                               " on " + (nearest >= 0 ? truth.names[nearest] : "?"));
      }
      in_swap = swapped;
    }
  }
}

}  // namespace labial::testing

#endif  // LABIAL_TRACKING_SIMULATED_CAPTURE_EVAL_H_
