#ifndef LABIAL_CAPTURE_TDF_H_
#define LABIAL_CAPTURE_TDF_H_

// BTS TDF files (ELITE / SMART motion capture): the optical system's calibration, the 2D marker
// centroids seen by each camera, and the vendor's own 3D tracks.
//
// File layout (little endian): a 16-byte key, version (1), number of block entries, then per
// entry {type, format, offset, size, 3 dates, reserved, 256-char comment}. Blocks read here:
//   type 2  calibration data (formats 1 "Seelab" and 2 "BTS")
//   type 3  2D data (format 2 "PCK": per frame, per camera, the centroids)
//   type 5  3D data (formats 1-4: by track or by frame, with or without links)
//
// Camera model, as the vendor defines it (Seelab calibration, BTS SMART): for a world point X
// (mm, lab frame) the camera frame point is x_c = R (X - T) with T the camera centre (the TDF
// stores R and T that way; see TdfCamera::ToCamera), the ideal image point is
//   u = principal_point + focal * (x_c.x / x_c.z, x_c.y / x_c.z)    (pixels, focal per axis),
// and the observed (distorted) point is the ideal one moved by radial and decentering terms
// around the principal point, see TdfCamera::Distort. The 2D block stores OBSERVED centroids
// (flag "with distortion") unless TdfCentroids::undistorted is true.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/tracks.h"

namespace labial::capture {

enum class TdfDistortionModel : std::int32_t {
  kNone = 0,
  kKali = 1,     // BTS "Kali": coefficients in x_distortion / y_distortion (BTS format)
  kAmass = 2,    // BTS "Amass": as Kali
  kSeelab1 = 3,  // radial (2 coefficients) + decentering (2) + thin prism (2)
};

// One camera of the optical system's calibration.
struct TdfCamera {
  int channel = 0;                                  // camera number from the calibration map
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // lab -> camera rotation
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      // as stored (see ToCamera), mm
  Eigen::Vector2d focal = Eigen::Vector2d::Zero();  // pixels, x and y
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();  // pixels
  Eigen::Vector2d radial = Eigen::Vector2d::Zero();           // Seelab: k1, k2
  Eigen::Vector2d decentering = Eigen::Vector2d::Zero();      // Seelab: p1, p2
  Eigen::Vector2d thin_prism = Eigen::Vector2d::Zero();       // Seelab: s1, s2
  std::vector<double> x_distortion;  // BTS format: raw coefficients (70 each)
  std::vector<double> y_distortion;
  TdfDistortionModel model = TdfDistortionModel::kSeelab1;
  Eigen::Vector2i viewport_origin = Eigen::Vector2i::Zero();  // pixels
  Eigen::Vector2i viewport_size = Eigen::Vector2i::Zero();    // pixels (image width, height)

  // Lab point (mm) to camera frame (mm).
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& lab_mm) const;
  // Camera centre in the lab frame, mm.
  Eigen::Vector3d Center() const;
  // 3x4 matrix projecting lab points (mm) to IDEAL (undistorted) pixels.
  Eigen::Matrix<double, 3, 4> ProjectionMatrix() const;
  // Ideal pixel -> observed pixel (the vendor's distortion).
  Eigen::Vector2d Distort(const Eigen::Vector2d& ideal_px) const;
  // Observed pixel -> ideal pixel (inverse of Distort by fixed-point iteration; accurate to
  // 1e-9 px inside the image).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& observed_px) const;
  // Lab point (mm) -> observed pixel.
  Eigen::Vector2d Project(const Eigen::Vector3d& lab_mm) const;
};

struct TdfCalibration {
  TdfDistortionModel model = TdfDistortionModel::kNone;
  int format = 0;                                         // block format: 1 Seelab, 2 BTS
  Eigen::Vector3d volume_size = Eigen::Vector3d::Zero();  // calibrated volume, mm
  Eigen::Matrix3d volume_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d volume_T = Eigen::Vector3d::Zero();
  std::vector<TdfCamera> cameras;
};

// Unlabelled 2D centroids: points[frame][camera] is the list of centroids (pixels) one camera
// saw in one frame. Camera c of this block is camera_map[c] of the calibration (channel).
struct TdfCentroids {
  double rate_hz = 0.0;
  double start_s = 0.0;
  bool undistorted = false;  // false: observed (distorted) centroids, the usual case
  std::vector<int> camera_map;
  std::vector<std::vector<std::vector<Eigen::Vector2d>>> points;
  std::size_t num_frames() const { return points.size(); }
  std::size_t num_cameras() const { return camera_map.size(); }
};

struct TdfFile {
  std::optional<TdfCalibration> calibration;
  std::optional<TdfCentroids> centroids;
  std::optional<MarkerTracks> tracks;  // the vendor's 3D tracks, mm (TDF stores metres)
  // Index of the calibration camera for centroid camera c (matches channel numbers), or -1.
  int CalibrationCameraFor(std::size_t centroid_camera) const;
};

// Reads a TDF file. Throws DataError naming the file and the byte offset for an empty file, a
// wrong key, an unsupported version, or a block that runs past the end of the file.
TdfFile ReadTdf(const std::filesystem::path& path);
// The same from memory (`name` is used in errors).
TdfFile ParseTdf(const std::string& bytes, const std::filesystem::path& name);

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_TDF_H_
