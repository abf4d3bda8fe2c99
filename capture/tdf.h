#ifndef LABIAL_CAPTURE_TDF_H_
#define LABIAL_CAPTURE_TDF_H_

// BTS TDF files (ELITE / SMART motion capture): the optical system's calibration, the 2D marker
// centroids seen by each camera, and the vendor's own 3D tracks.
//
// File layout (little endian): a 16-byte key, version (1), number of block entries, then from
// byte 64 one 288-byte entry per block {type, format, offset, size, dates, 256-char comment}.
// Blocks read here:
//   type 2  calibration data, format 1 (Seelab: per camera R, T, focal, principal point,
//           radial, decentering, thin prism, viewport)
//   type 4  2D data, format 2 (PCK): point counts per frame and camera (frame-major), then the
//           centroids of each frame, camera by camera, as float pixel pairs
//   type 5  3D data, formats 1-4: by track (1, 2) or by frame (3, 4), with (1, 3) or without
//           links; metres in the file, mm here
// Other blocks (force platforms, EMG, ...) are skipped. The BTS calibration format (2) with
// the vendor's Kali/Amass polynomial distortion is refused with a DataError: its definition is
// not public.
//
// Camera model (Seelab calibration, verified on gait9.tdf: vendor 3D tracks reproject onto the
// vendor's 2D centroids with a median distance of 0.22 px):
//   camera frame     x_c = R (X - T)               X lab point, T camera centre, both mm
//   normalised       n = (x_c.x / x_c.z, x_c.y / x_c.z)
//   distortion       r2 = |n|^2
//                    d = n (1 + k1 r2 + k2 r2^2)                                 (radial)
//                      + (2 p1 n.x n.y + p2 (r2 + 2 n.x^2), p1 (r2 + 2 n.y^2) + 2 p2 n.x n.y)
//                      + (s1 r2, s2 r2)                              (decentering, thin prism)
//   pixels           u = principal_point + focal .* d           (focal per axis, pixels)
// The ideal (undistorted) pixel is the same with d = n. The 2D block holds OBSERVED
// (distorted) centroids unless TdfCentroids::undistorted is true (block flag 1).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/tracks.h"

namespace labial::capture {

enum class TdfDistortionModel : std::int32_t {
  kNone = 0,     // no distortion: observed = ideal
  kKali = 1,     // BTS Kali (polynomial, BTS format only: refused)
  kAmass = 2,    // BTS Amass (as Kali: refused)
  kSeelab1 = 3,  // radial (k1, k2) + decentering (p1, p2) + thin prism (s1, s2), see above
};

// One camera of the optical system's calibration.
struct TdfCamera {
  int channel = 0;                                  // camera number from the calibration map
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // lab -> camera rotation
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      // camera centre in the lab frame, mm
  Eigen::Vector2d focal = Eigen::Vector2d::Zero();  // pixels, x and y
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();  // pixels
  Eigen::Vector2d radial = Eigen::Vector2d::Zero();           // k1, k2 (normalised coordinates)
  Eigen::Vector2d decentering = Eigen::Vector2d::Zero();      // p1, p2
  Eigen::Vector2d thin_prism = Eigen::Vector2d::Zero();       // s1, s2
  TdfDistortionModel model = TdfDistortionModel::kSeelab1;
  Eigen::Vector2i viewport_origin = Eigen::Vector2i::Zero();  // pixels
  Eigen::Vector2i viewport_size = Eigen::Vector2i::Zero();    // pixels (image width, height)

  // Lab point (mm) to camera frame (mm): R (X - T).
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& lab_mm) const;
  // Camera centre in the lab frame, mm (= T).
  Eigen::Vector3d Center() const { return T; }
  // Intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  // 3x4 matrix K [R | -R T] projecting lab points (mm) to IDEAL (undistorted) pixels.
  Eigen::Matrix<double, 3, 4> ProjectionMatrix() const;
  // Ideal pixel -> observed pixel (the vendor's distortion).
  Eigen::Vector2d Distort(const Eigen::Vector2d& ideal_px) const;
  // Observed pixel -> ideal pixel (inverse of Distort by fixed-point iteration, to 1e-10 in
  // normalised coordinates inside the image).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& observed_px) const;
  // Lab point (mm) -> observed pixel; NaN for points behind the camera.
  Eigen::Vector2d Project(const Eigen::Vector3d& lab_mm) const;
};

struct TdfCalibration {
  TdfDistortionModel model = TdfDistortionModel::kNone;
  int format = 0;                                          // block format: 1 Seelab
  Eigen::Vector3d volume_size = Eigen::Vector3d::Zero();   // calibrated volume, mm
  Eigen::Matrix3d volume_R = Eigen::Matrix3d::Identity();  // calibrated volume orientation
  Eigen::Vector3d volume_T = Eigen::Vector3d::Zero();      // and origin, mm
  std::vector<TdfCamera> cameras;
};

// Unlabelled 2D centroids: points[frame][camera] is the list of centroids (pixels) one camera
// saw in one frame. Camera c of this block has channel camera_map[c]; TdfFile::
// CalibrationCameraFor(c) gives the matching calibration camera.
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
