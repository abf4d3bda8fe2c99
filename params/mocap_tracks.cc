#include "params/mocap_tracks.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "capture/c3d.h"
#include "capture/tdf.h"
#include "capture/trc.h"
#include "core/error.h"
#include "tracking/capture_pipeline.h"
#include "tracking/correspondence.h"
#include "tracking/marker_tracker.h"
#include "tracking/triangulation.h"

namespace labial {
namespace {

// The calibration camera of each of the 2D block's cameras, checked.
std::vector<const capture::TdfCamera*> CentroidCameras(const std::filesystem::path& file,
                                                       const capture::TdfFile& tdf) {
  std::vector<const capture::TdfCamera*> cameras;
  for (std::size_t v = 0; v < tdf.centroids->num_cameras(); ++v) {
    const int k = tdf.CalibrationCameraFor(v);
    if (k < 0) {
      throw DataError(file, "2D data block",
                      fmt::format("camera {} (channel {}) has no calibration", v,
                                  tdf.centroids->camera_map[v]));
    }
    cameras.push_back(&tdf.calibration->cameras[static_cast<std::size_t>(k)]);
  }
  if (cameras.size() < 2) {
    throw DataError(file, "2D data block",
                    fmt::format("{} camera(s): triangulation needs at least 2", cameras.size()));
  }
  return cameras;
}

// Every frame's centroids undistorted, matched across the cameras and triangulated.
std::vector<std::vector<Eigen::Vector3d>> TriangulateCentroids(
    const capture::TdfCentroids& centroids, const std::vector<const capture::TdfCamera*>& cameras) {
  std::vector<ProjectionMatrix> views;
  for (const capture::TdfCamera* camera : cameras) views.push_back(camera->ProjectionMatrix());
  const FrameMatcher matcher(views, CorrespondenceOptions(), TriangulationOptions());
  std::vector<std::vector<Eigen::Vector3d>> points(centroids.num_frames());
  std::vector<std::vector<Eigen::Vector2d>> ideal(cameras.size());
  for (std::size_t f = 0; f < centroids.num_frames(); ++f) {
    for (std::size_t v = 0; v < cameras.size(); ++v) {
      ideal[v].clear();
      for (const Eigen::Vector2d& p : centroids.points[f][v]) {
        ideal[v].push_back(centroids.undistorted ? p : cameras[v]->Undistort(p));
      }
    }
    for (const FramePoint& point : matcher.Match(ideal)) points[f].push_back(point.position);
  }
  return points;
}

// A TDF's 2D block: triangulated, then named by the manifest's template.
MocapTracks TracksFromCentroids(const std::filesystem::path& file, const capture::TdfFile& tdf,
                                const MarkerSetup& markers) {
  if (!tdf.calibration) {
    throw DataError(file, "", "2D centroids but no calibration block: they cannot be triangulated");
  }
  const MarkerTemplate templ = MarkerTemplate::FromManifest(markers);
  if (templ.names.empty()) {
    throw DataError(file, "",
                    "no 3D block, and its 2D centroids are unlabelled: the manifest's "
                    "markers.template must name the markers to triangulate them");
  }
  const std::vector<const capture::TdfCamera*> cameras = CentroidCameras(file, tdf);
  const std::vector<std::vector<Eigen::Vector3d>> points =
      TriangulateCentroids(*tdf.centroids, cameras);
  std::vector<int> anchors;
  for (const std::string& rigid : templ.rigid) {
    const auto it = std::find(templ.names.begin(), templ.names.end(), rigid);
    if (it != templ.names.end()) anchors.push_back(static_cast<int>(it - templ.names.begin()));
  }
  MocapTracks out;
  TrackingSummary summary;
  try {
    out.tracks = TrackMarkers(points, templ.names, templ.positions, anchors, tdf.centroids->rate_hz,
                              TrackerOptions(), &summary);
  } catch (const DataError& e) {
    throw DataError(file, "2D data block", e.message());
  }
  out.tracks.start_s = tdf.centroids->start_s;
  out.source = fmt::format("TDF 2D centroids of {} cameras, triangulated", cameras.size());
  out.notes.push_back(summary.BriefReport());
  return out;
}

}  // namespace

MocapTracks ReadMocapTracks(const std::filesystem::path& file, TracksFormat format,
                            const MarkerSetup& markers) {
  MocapTracks out;
  switch (format) {
    case TracksFormat::kC3d: {
      capture::C3dFile c3d = capture::ReadC3d(file);
      out.tracks = std::move(c3d.tracks);
      out.source = "C3D 3D points";
      out.notes = std::move(c3d.warnings);
      break;
    }
    case TracksFormat::kTrc: {
      capture::TrcFile trc = capture::ReadTrc(file);
      out.tracks = std::move(trc.tracks);
      out.source = "TRC 3D points";
      out.notes = std::move(trc.warnings);
      break;
    }
    case TracksFormat::kTdf: {
      capture::TdfFile tdf = capture::ReadTdf(file);
      if (tdf.tracks) {
        out.tracks = std::move(*tdf.tracks);
        out.source = "TDF 3D tracks";
      } else if (tdf.centroids) {
        out = TracksFromCentroids(file, tdf, markers);
      } else {
        throw DataError(file, "", "neither a 3D block nor 2D centroids: no marker tracks");
      }
      break;
    }
    default:
      throw UsageError(fmt::format("ReadMocapTracks: {} is not a motion-capture format",
                                   TracksFormatName(format)));
  }
  out.tracks.frame = MarkerFrame::kWorld;
  if (out.tracks.num_frames() == 0 || out.tracks.num_markers() == 0) {
    throw DataError(file, "", "no marker frames in this file");
  }
  if (!(out.tracks.rate_hz > 0)) {
    throw DataError(file, "", fmt::format("frame rate {} Hz (expected > 0)", out.tracks.rate_hz));
  }
  return out;
}

}  // namespace labial
