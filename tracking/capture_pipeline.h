#ifndef LABIAL_TRACKING_CAPTURE_PIPELINE_H_
#define LABIAL_TRACKING_CAPTURE_PIPELINE_H_

// From a stereo recording to clean 3D marker tracks, per item, and `labial capture` over a whole
// manifest: decode -> detect (both cameras) -> undistort -> epipolar correspondence ->
// triangulation -> identities against the marker template -> gaps -> head motion removed.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "capture/calibration.h"
#include "capture/recording.h"
#include "core/io/manifest.h"
#include "core/progress.h"
#include "core/tracks.h"
#include "tracking/correspondence.h"
#include "tracking/detection.h"
#include "tracking/head_motion.h"
#include "tracking/marker_tracker.h"
#include "tracking/triangulation.h"

namespace labial {

struct CaptureOptions {
  DetectionOptions detection;
  CorrespondenceOptions correspondence;
  TriangulationOptions triangulation;
  TrackerOptions tracker;
  HeadMotionOptions head_motion;
  capture::RecordingOptions recording;
  // Remove head motion when the template names >= 3 rigid markers.
  bool remove_head_motion = true;
  // Process at most this many frames per item (0: all).
  long max_frames = 0;
  // Detect each camera's markers in its reader thread right after decoding (see
  // RecordingOptions::read_ahead; capture::StereoRecording::SetFrameWork), overlapping the other
  // camera and the matching; else in the calling thread. Results do not depend on it.
  bool parallel_detection = true;

  bool Check() const;
  // Every option that changes results, by name ("detection.min_contrast", ...): the options' part
  // of an item's fingerprint (core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

// Detection options from the manifest's settings: diameters from 0.4x to 2x the expected marker
// size, contrast threshold at half the expected marker/skin contrast (in grey levels).
DetectionOptions DetectionOptionsFromManifest(const DetectionSettings& settings);

// The speaker's markers: names, template positions (head frame) and the rigid ones.
struct MarkerTemplate {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> positions;  // same order as names; empty: label from the data
  std::vector<std::string> rigid;
  static MarkerTemplate FromManifest(const MarkerSetup& markers);
};

// Per-frame 3D points of a stereo recording (before identities).
struct StereoPoints {
  double rate_hz = 0.0;
  std::vector<std::vector<FramePoint>> frames;
  std::vector<int> left_detections;   // per frame
  std::vector<int> right_detections;  // per frame
  std::vector<std::string> problems;  // the recording's sync check, dropped frames
};

// Decodes, detects, matches and triangulates every frame of a stereo recording. Throws DataError
// from the recording readers (naming the source and frame). `progress` may be null (not owned).
StereoPoints TriangulateStereoRecording(const std::string& left_source,
                                        const std::string& right_source,
                                        const capture::StereoCalibration& calibration,
                                        const CaptureOptions& options,
                                        Progress* progress = nullptr);

struct ItemCaptureSummary {
  std::string item_id;
  bool skipped = false;  // output up to date (resumed run)
  bool failed = false;
  std::string error;  // when failed
  long frames = 0;
  double mean_left_detections = 0.0;  // per frame
  double mean_right_detections = 0.0;
  double mean_points = 0.0;          // triangulated per frame
  double reprojection_rms_px = 0.0;  // over all triangulated points
  TrackingSummary tracking;
  HeadMotionSummary head_motion;
  std::vector<std::string> problems;
  double seconds = 0.0;
  std::string BriefReport() const;  // one line
};

struct ItemCaptureResult {
  MarkerTracks world;           // kWorld (the left camera's frame)
  MarkerTracks head;            // kHead when head motion was removed, else a copy of world
  Eigen::MatrixXd frame_stats;  // frames x 4: left, right detections, points, mean reproj. px
  ItemCaptureSummary summary;
};

// The whole per-item pipeline.
ItemCaptureResult CaptureStereoItem(const std::string& item_id, const std::string& left_source,
                                    const std::string& right_source,
                                    const capture::StereoCalibration& calibration,
                                    const MarkerTemplate& markers, const CaptureOptions& options,
                                    Progress* progress = nullptr);

struct CaptureRunOptions {
  CaptureOptions capture;
  int threads = 0;     // items in parallel; 0: hardware concurrency
  bool force = false;  // recompute items whose output is up to date
  bool Check() const;
};

struct CaptureRunSummary {
  std::vector<ItemCaptureSummary> items;  // manifest order (stereo items only)
  int processed = 0;
  int skipped = 0;
  int failed = 0;
  double seconds = 0.0;
  std::string FullReport() const;  // a line per item, then totals
};

// `labial capture MANIFEST --out DIR`: every stereo item of the manifest, in parallel, into
// DIR/<item id>.h5 (our track file: markers in the head frame, `markers_world`, `frame_stats`),
// each written atomically with a fingerprint of its inputs, options and the tool version; an item
// whose output carries the same fingerprint is skipped. The calibration comes from the rig's file
// or from its chessboard images (then also written to DIR/calibration.yml, and reused by a later
// run while the images and board are unchanged, unless `force`). A failing item is
// reported and the others still run. `progress` may be null (not owned).
CaptureRunSummary RunCapture(const Manifest& manifest, const std::filesystem::path& out_dir,
                             const CaptureRunOptions& options, Progress* progress = nullptr);

// The fingerprint RunCapture stores with an item's output (core/io/fingerprint.h): the tool
// version, the item, its sources' content, the calibration, the marker template, the options.
std::string CaptureFingerprint(const std::string& item_id, const std::string& left_source,
                               const std::string& right_source,
                               const capture::StereoCalibration& calibration,
                               const MarkerTemplate& markers, const CaptureOptions& options);

}  // namespace labial

#endif  // LABIAL_TRACKING_CAPTURE_PIPELINE_H_
