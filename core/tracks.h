#ifndef LABIAL_CORE_TRACKS_H_
#define LABIAL_CORE_TRACKS_H_

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace labial {

// Gaps in every track are NaN.
inline constexpr double kGap = std::numeric_limits<double>::quiet_NaN();

// The coordinate frame 3D marker positions are expressed in.
enum class MarkerFrame {
  kWorld,  // the calibration's frame (left camera, or the mocap system's lab frame)
  kHead,   // head motion removed: the rigid markers aligned to their mean
};

// 3D marker (or EMA sensor) positions sampled at a fixed rate, in millimetres.
// positions(f, 3 * m + k) is coordinate k (x, y, z) of marker m in frame f; NaN marks a gap.
struct MarkerTracks {
  double rate_hz = 0.0;
  double start_s = 0.0;  // time of frame 0
  MarkerFrame frame = MarkerFrame::kWorld;
  std::vector<std::string> names;  // one per marker, unique
  Eigen::MatrixXd positions;       // frames x (3 * markers)

  std::size_t num_frames() const { return static_cast<std::size_t>(positions.rows()); }
  std::size_t num_markers() const { return names.size(); }
  double time(std::size_t frame_index) const {
    return start_s + static_cast<double>(frame_index) / rate_hz;
  }
  // Index of a marker by name, or -1.
  int MarkerIndex(const std::string& name) const;
  Eigen::Vector3d Position(std::size_t frame_index, std::size_t marker) const {
    return positions.block<1, 3>(static_cast<Eigen::Index>(frame_index),
                                 static_cast<Eigen::Index>(3 * marker))
        .transpose();
  }
};

// The four labial modes of the paper, in millimetres.
enum class LabialParam { kLA = 0, kPR = 1, kST = 2, kJA = 3 };
inline constexpr int kNumLabialParams = 4;
// "LA", "PR", "ST", "JA".
const char* LabialParamName(LabialParam param);
// Parses "LA", "PR", "ST", "JA"; returns false for anything else.
bool ParseLabialParam(const std::string& name, LabialParam* param);
inline constexpr LabialParam kAllLabialParams[kNumLabialParams] = {
    LabialParam::kLA, LabialParam::kPR, LabialParam::kST, LabialParam::kJA};

// The four parameters sampled at a fixed rate. values(f, p) is parameter p (LabialParam order) at
// frame f in mm; NaN is a gap. A parameter that the recording cannot give (ST from EMA without a
// mouth-corner sensor) has available[p] == false and an all-NaN column: never zeros.
struct ParamTracks {
  double rate_hz = 0.0;
  double start_s = 0.0;
  Eigen::MatrixXd values;  // frames x 4
  bool available[kNumLabialParams] = {true, true, true, true};

  std::size_t num_frames() const { return static_cast<std::size_t>(values.rows()); }
  double time(std::size_t frame_index) const {
    return start_s + static_cast<double>(frame_index) / rate_hz;
  }
  double duration_s() const { return static_cast<double>(num_frames()) / rate_hz; }
  Eigen::VectorXd Column(LabialParam param) const { return values.col(static_cast<int>(param)); }
};

}  // namespace labial

#endif  // LABIAL_CORE_TRACKS_H_
