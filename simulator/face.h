#ifndef LABIAL_SIMULATOR_FACE_H_
#define LABIAL_SIMULATOR_FACE_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/tracks.h"
#include "simulator/speaker.h"

namespace labial::sim {

// The head frame: origin at the midpoint of the lips' contact line at rest, x towards the
// speaker's left, y up, z forward (out of the face), millimetres.
//
// The marker set painted on the synthetic face: inner and outer lip contours, lip corners, chin
// and jaw line, cheeks, and rigid markers on the forehead and the nose bridge.
struct FaceMarker {
  std::string name;
  Eigen::Vector3d normal;  // outward surface normal at rest (for visibility and the disc shape)
  bool rigid = false;
};

// Names of the markers the marker map uses.
struct MarkerMapNames {
  std::string upper_lip = "UL", lower_lip = "LL";       // inner contour midpoints: LA, PR
  std::string left_corner = "LC", right_corner = "RC";  // ST
  std::string chin = "CH";                              // JA
};

// Moves the markers with the four labial modes. The geometry is built so that the marker map
// recovers the modes exactly: |UL - LL| = LA; mean(UL, LL).z - template = PR;
// |LC - RC| - template = ST; -(CH.y - template) = JA, where the template is the face at
// LA = closure, PR = ST = JA = 0.
class FaceModel {
 public:
  explicit FaceModel(const Speaker& speaker);

  const std::vector<FaceMarker>& markers() const { return markers_; }
  std::vector<std::string> names() const;
  std::vector<std::string> rigid_names() const;
  int Index(const std::string& name) const;
  std::size_t size() const { return markers_.size(); }

  // Marker positions (head frame) for one set of parameter values (mm, LabialParam order);
  // 3 x markers.
  Eigen::Matrix3Xd Pose(const std::array<double, kNumLabialParams>& params) const;
  // The template: Pose(closure, 0, 0, 0).
  Eigen::Matrix3Xd Template() const;

 private:
  std::vector<FaceMarker> markers_;
  double closure_mm_;
  double half_width_mm_;
  double scale_;
};

// Small natural head motion: rotations (rms head_rotation_deg) and translations (rms
// head_translation_mm) as sums of slow random sinusoids (0.1 to 1.2 Hz), per item.
class HeadMotion {
 public:
  HeadMotion(const Speaker& speaker, std::uint64_t seed);
  // Head-to-world transform at time t (s): world = pose * head, composed with the session's
  // placement of the head in the world (left camera) frame.
  Eigen::Isometry3d At(double t, const Eigen::Isometry3d& placement) const;

 private:
  struct Component {
    double amplitude, frequency_hz, phase;
  };
  std::array<std::vector<Component>, 6> components_;  // rx, ry, rz (rad), tx, ty, tz (mm)
};

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_FACE_H_
