#include "tracking/capture_pipeline.h"

#include <algorithm>
#include <any>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/sha256.h"
#include "core/io/track_file.h"
#include "core/log.h"

namespace labial {
namespace {

std::string Num(double v) {
  std::ostringstream out;
  out << std::setprecision(17) << v;
  return out.str();
}

void AppendMatrix(std::ostringstream* out, const char* name, const Eigen::MatrixXd& m) {
  *out << name << "=";
  for (Eigen::Index i = 0; i < m.size(); ++i) *out << Num(m.data()[i]) << ",";
  *out << "\n";
}

void AppendCamera(std::ostringstream* out, const char* name, const capture::CameraModel& c) {
  *out << name << ".size=" << c.width << "x" << c.height << "\n";
  AppendMatrix(out, "K", c.K);
  AppendMatrix(out, "D", c.distortion);
  AppendMatrix(out, "R", c.R);
  AppendMatrix(out, "T", c.T);
}

// Content of a source for the fingerprint: a video's SHA-256; for an image sequence, the names,
// sizes and modification times of the files in its folder (cheap, and any change shows).
std::string SourceFingerprint(const std::string& source) {
  namespace fs = std::filesystem;
  std::ostringstream out;
  out << "source=" << source << "\n";
  std::error_code ec;
  if (!capture::IsImageSequence(source) && fs::is_regular_file(source, ec)) {
    out << "sha256=" << Sha256OfFile(source) << "\n";
    return out.str();
  }
  const fs::path dir = fs::path(source).parent_path();
  std::vector<std::string> lines;
  for (const auto& entry : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const auto time = entry.last_write_time(ec).time_since_epoch().count();
    lines.push_back(entry.path().filename().string() + ":" + std::to_string(entry.file_size(ec)) +
                    ":" + std::to_string(time));
  }
  std::sort(lines.begin(), lines.end());
  for (const std::string& l : lines) out << l << "\n";
  return out.str();
}

// "name:size:mtime" of a file (any change shows, cheaply).
std::string FileStamp(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const auto time = std::filesystem::last_write_time(path, ec).time_since_epoch().count();
  return path.string() + ":" + std::to_string(size) + ":" + std::to_string(time);
}

std::vector<Eigen::Vector2d> Undistort(const capture::CameraModel& camera,
                                       const std::vector<MarkerDetection>& detections) {
  std::vector<Eigen::Vector2d> out;
  if (detections.empty()) return out;
  Eigen::Matrix<double, Eigen::Dynamic, 2> px(detections.size(), 2);
  for (std::size_t i = 0; i < detections.size(); ++i) px.row(i) = detections[i].centre.transpose();
  const Eigen::Matrix<double, Eigen::Dynamic, 2> ideal = camera.UndistortPixels(px);
  out.reserve(detections.size());
  for (Eigen::Index i = 0; i < ideal.rows(); ++i) out.push_back(ideal.row(i).transpose());
  return out;
}

}  // namespace

bool CaptureOptions::Check() const {
  return detection.Check() && correspondence.Check() && triangulation.Check() && tracker.Check() &&
         head_motion.Check() && recording.Check() && max_frames >= 0;
}

std::string CaptureOptions::Fingerprint() const {
  std::ostringstream o;
  const DetectionOptions& d = detection;
  o << "detection=" << d.bright_markers << "," << Num(d.min_diameter_px) << ","
    << Num(d.max_diameter_px) << "," << Num(d.min_contrast) << "," << Num(d.max_elongation) << ","
    << Num(d.min_fill) << "," << d.background_window_px << "\n";
  const CorrespondenceOptions& c = correspondence;
  o << "correspondence=" << Num(c.max_epipolar_px) << "," << Num(c.max_reprojection_px) << ","
    << Num(c.min_depth_mm) << "," << Num(c.max_depth_mm) << "," << Num(c.expected_depth_mm) << ","
    << Num(c.depth_weight) << "," << c.min_views << "\n";
  o << "triangulation=" << triangulation.max_iterations << ","
    << Num(triangulation.step_tolerance_mm) << "," << triangulation.require_positive_depth << "\n";
  const TrackerOptions& t = tracker;
  o << "tracker=" << Num(t.template_gate_mm) << "," << t.label_search_frames << ","
    << Num(t.gate_mm) << "," << Num(t.gate_growth_mm_per_frame) << "," << Num(t.max_gate_mm) << ","
    << t.max_extrapolation_frames << "," << Num(t.max_fill_gap_s) << "," << t.fill_context_frames
    << "," << Num(t.position_gain) << "," << Num(t.velocity_gain) << "\n";
  const ReidentificationOptions& r = t.reidentification;
  o << "reidentification=" << r.enabled << "," << Num(r.rigid_spread_mm) << "," << r.min_pair_frames
    << "," << Num(r.min_tolerance_mm) << "," << Num(r.tolerance_factor) << "," << r.min_checks
    << "," << Num(r.min_pass_share) << "," << r.min_partners << "," << r.min_tracklet_frames
    << "\n";
  o << "head_motion=" << head_motion.iterations << "," << head_motion.min_rigid_markers << ","
    << remove_head_motion << "\n";
  o << "recording=" << Num(recording.rate_hz) << "," << recording.max_first_index << ","
    << recording.grayscale << "," << recording.max_frame_count_difference << ","
    << Num(recording.max_rate_difference) << "\n";
  // The decoder, not its threads: FFmpeg's luma and cv::VideoCapture's grey of YUV video differ.
  o << "video_backend="
    << (recording.video_backend == capture::VideoBackend::kFfmpeg ? "ffmpeg" : "opencv") << "\n";
  o << "max_frames=" << max_frames << "\n";
  return o.str();
}

DetectionOptions DetectionOptionsFromManifest(const DetectionSettings& settings) {
  DetectionOptions d;
  d.bright_markers = !settings.dark_markers;
  d.min_diameter_px = std::max(1.0, 0.4 * settings.marker_size_px);
  d.max_diameter_px = std::max(d.min_diameter_px + 1.0, 2.0 * settings.marker_size_px);
  d.min_contrast = std::max(1.0, 0.5 * settings.contrast * 255.0);
  return d;
}

MarkerTemplate MarkerTemplate::FromManifest(const MarkerSetup& markers) {
  MarkerTemplate t;
  for (const TemplateMarker& m : markers.template_markers) {
    t.names.push_back(m.name);
    t.positions.push_back(m.position_mm);
  }
  t.rigid = markers.rigid;
  return t;
}

StereoPoints TriangulateStereoRecording(const std::string& left_source,
                                        const std::string& right_source,
                                        const capture::StereoCalibration& calibration,
                                        const CaptureOptions& options, Progress* progress) {
  if (!options.Check()) throw UsageError("capture: invalid CaptureOptions");
  capture::StereoRecording recording(left_source, right_source, options.recording);
  StereoPoints out;
  out.rate_hz = recording.rate_hz() > 0 ? recording.rate_hz() : options.recording.rate_hz;
  out.problems = recording.check().problems;
  const std::vector<ProjectionMatrix> views = {calibration.left.ProjectionMatrix(),
                                               calibration.right.ProjectionMatrix()};
  // One detector per camera: with parallel_detection each runs in its camera's reader thread.
  auto detectors = std::make_shared<std::array<MarkerDetector, 2>>(std::array<MarkerDetector, 2>{
      MarkerDetector(options.detection), MarkerDetector(options.detection)});
  if (options.parallel_detection) {
    recording.SetFrameWork([detectors](int camera, std::int64_t, const cv::Mat& image) {
      return std::any((*detectors)[static_cast<std::size_t>(camera)].Detect(image));
    });
  }
  long total = recording.num_frames();
  if (options.max_frames > 0) total = std::min(total, options.max_frames);
  ReportStart(progress, "triangulate", static_cast<std::size_t>(std::max(0L, total)));
  capture::StereoFrame frame;
  std::vector<std::vector<Eigen::Vector2d>> ideal(2);
  while (static_cast<long>(out.frames.size()) < total && recording.Next(&frame)) {
    std::vector<FramePoint> points;
    int nl = 0, nr = 0;
    if (!frame.left_dropped && !frame.right_dropped && !frame.left.empty() &&
        !frame.right.empty()) {
      std::vector<MarkerDetection> dl, dr;
      if (options.parallel_detection) {
        dl = std::any_cast<std::vector<MarkerDetection>>(std::move(frame.left_result));
        dr = std::any_cast<std::vector<MarkerDetection>>(std::move(frame.right_result));
      } else {
        dl = (*detectors)[0].Detect(frame.left);
        dr = (*detectors)[1].Detect(frame.right);
      }
      nl = static_cast<int>(dl.size());
      nr = static_cast<int>(dr.size());
      ideal[0] = Undistort(calibration.left, dl);
      ideal[1] = Undistort(calibration.right, dr);
      points = MatchAndTriangulate(views, ideal, options.correspondence, options.triangulation);
    }
    out.frames.push_back(std::move(points));
    out.left_detections.push_back(nl);
    out.right_detections.push_back(nr);
    ReportAdvance(progress);
  }
  ReportFinish(progress);
  return out;
}

std::string ItemCaptureSummary::BriefReport() const {
  std::ostringstream o;
  o << item_id << ": ";
  if (failed) {
    o << "FAILED: " << error;
    return o.str();
  }
  if (skipped) {
    o << "up to date, skipped";
    return o.str();
  }
  const long total = static_cast<long>(tracking.num_frames) * tracking.num_markers;
  o << std::fixed << std::setprecision(2) << frames << " frames, " << tracking.num_markers
    << " markers, " << (total > 0 ? 100.0 * tracking.marker_frames_observed / total : 0.0)
    << " % marker-frames found, " << tracking.marker_frames_filled << " filled, "
    << tracking.marker_frames_missing << " missing in " << tracking.gaps.size()
    << " gaps; reprojection rms " << std::setprecision(3) << reprojection_rms_px << " px; "
    << tracking.identity_changes << " identity changes (" << tracking.reacquisitions
    << " reacquisitions); " << std::setprecision(1) << seconds << " s";
  for (const std::string& p : problems) o << "; " << p;
  return o.str();
}

ItemCaptureResult CaptureStereoItem(const std::string& item_id, const std::string& left_source,
                                    const std::string& right_source,
                                    const capture::StereoCalibration& calibration,
                                    const MarkerTemplate& markers, const CaptureOptions& options,
                                    Progress* progress) {
  const auto start = std::chrono::steady_clock::now();
  ItemCaptureResult result;
  ItemCaptureSummary& s = result.summary;
  s.item_id = item_id;
  const StereoPoints points =
      TriangulateStereoRecording(left_source, right_source, calibration, options, progress);
  s.problems = points.problems;
  s.frames = static_cast<long>(points.frames.size());
  const int n = static_cast<int>(points.frames.size());
  result.frame_stats = Eigen::MatrixXd::Constant(n, 4, kGap);
  double sum2 = 0;
  long count = 0;
  std::vector<std::vector<Eigen::Vector3d>> xyz(n);
  for (int f = 0; f < n; ++f) {
    double frame_sum = 0;
    for (const FramePoint& p : points.frames[f]) {
      xyz[f].push_back(p.position);
      sum2 += p.rms_reprojection_px * p.rms_reprojection_px;
      frame_sum += p.rms_reprojection_px;
      ++count;
    }
    result.frame_stats(f, 0) = points.left_detections[f];
    result.frame_stats(f, 1) = points.right_detections[f];
    result.frame_stats(f, 2) = static_cast<double>(points.frames[f].size());
    if (!points.frames[f].empty()) result.frame_stats(f, 3) = frame_sum / points.frames[f].size();
    s.mean_left_detections += points.left_detections[f];
    s.mean_right_detections += points.right_detections[f];
    s.mean_points += static_cast<double>(points.frames[f].size());
  }
  if (n > 0) {
    s.mean_left_detections /= n;
    s.mean_right_detections /= n;
    s.mean_points /= n;
  }
  s.reprojection_rms_px = count > 0 ? std::sqrt(sum2 / count) : 0.0;

  // Identities: against the template, or (no template) the frame with the most points among the
  // first ones defines the markers M01, M02, ...
  MarkerTemplate templ = markers;
  if (templ.positions.empty()) {
    int best = -1;
    for (int f = 0; f < std::min(n, options.tracker.label_search_frames); ++f) {
      if (best < 0 || xyz[f].size() > xyz[best].size()) best = f;
    }
    if (best < 0 || xyz[best].size() < 3) {
      throw DataError(left_source, "", "fewer than 3 markers triangulated in the first frames");
    }
    templ.names.clear();
    for (std::size_t i = 0; i < xyz[best].size(); ++i) {
      std::string name = std::to_string(i + 1);
      if (name.size() < 2) name = "0" + name;
      templ.names.push_back("M" + name);
    }
    templ.positions = xyz[best];
    templ.rigid.clear();
  }
  std::vector<int> anchors;
  for (const std::string& r : templ.rigid) {
    const auto it = std::find(templ.names.begin(), templ.names.end(), r);
    if (it != templ.names.end()) anchors.push_back(static_cast<int>(it - templ.names.begin()));
  }
  try {
    result.world = TrackMarkers(xyz, templ.names, templ.positions, anchors, points.rate_hz,
                                options.tracker, &s.tracking);
  } catch (const DataError& e) {
    throw DataError(left_source, "", e.message());
  }
  if (options.remove_head_motion && anchors.size() >= 3) {
    std::vector<Eigen::Vector3d> reference;
    for (int a : anchors) reference.push_back(templ.positions[a]);
    std::vector<std::string> rigid;
    for (int a : anchors) rigid.push_back(templ.names[a]);
    result.head =
        RemoveHeadMotion(result.world, rigid, reference, options.head_motion, &s.head_motion);
  } else {
    result.head = result.world;
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

bool CaptureRunOptions::Check() const { return capture.Check() && threads >= 0; }

std::string CaptureRunSummary::FullReport() const {
  std::ostringstream o;
  for (const ItemCaptureSummary& s : items) o << s.BriefReport() << "\n";
  o << processed << " items captured, " << skipped << " up to date, " << failed << " failed, in "
    << std::fixed << std::setprecision(1) << seconds << " s\n";
  return o.str();
}

std::string CaptureFingerprint(const std::string& item_id, const std::string& left_source,
                               const std::string& right_source,
                               const capture::StereoCalibration& calibration,
                               const MarkerTemplate& markers, const CaptureOptions& options) {
  std::ostringstream o;
  o << "labial capture\nversion=" << Version() << "\nitem=" << item_id << "\n";
  o << "left:\n" << SourceFingerprint(left_source) << "right:\n" << SourceFingerprint(right_source);
  AppendCamera(&o, "left", calibration.left);
  AppendCamera(&o, "right", calibration.right);
  for (std::size_t i = 0; i < markers.names.size(); ++i) {
    o << "marker=" << markers.names[i];
    if (i < markers.positions.size()) {
      o << "," << Num(markers.positions[i].x()) << "," << Num(markers.positions[i].y()) << ","
        << Num(markers.positions[i].z());
    }
    o << "\n";
  }
  for (const std::string& r : markers.rigid) o << "rigid=" << r << "\n";
  o << options.Fingerprint();
  return Sha256OfString(o.str());
}

CaptureRunSummary RunCapture(const Manifest& manifest, const std::filesystem::path& out_dir,
                             const CaptureRunOptions& options, Progress* progress) {
  namespace fs = std::filesystem;
  if (!options.Check()) throw UsageError("capture: invalid options");
  const auto start = std::chrono::steady_clock::now();
  CaptureRunSummary run;
  std::vector<const ManifestItem*> items;
  for (const ManifestItem& item : manifest.items) {
    if (item.recording_kind == RecordingKind::kStereo) items.push_back(&item);
  }
  run.items.resize(items.size());
  if (items.empty()) return run;
  if (!manifest.rig.has_value()) {
    throw DataError(manifest.path, "",
                    "stereo items need a rig (calibration or chessboard images)");
  }
  fs::create_directories(out_dir);
  capture::StereoCalibration calibration;
  const Rig& rig = *manifest.rig;
  if (rig.has_calibration_file()) {
    calibration = capture::ReadStereoCalibration(rig.calibration.path);
  } else if (rig.calibration_images.has_value()) {
    const CalibrationImages& images = *rig.calibration_images;
    capture::CalibrationOptions copts;
    copts.board_cols = images.board_cols;
    copts.board_rows = images.board_rows;
    copts.square_mm = images.square_mm;
    std::vector<fs::path> left = images.left_files, right = images.right_files;
    if (left.empty()) left = capture::ExpandGlob(images.left_pattern.string());
    if (right.empty()) right = capture::ExpandGlob(images.right_pattern.string());
    // Resumable: the calibration of a previous run is reused while its images (names, sizes,
    // times) and board are unchanged; recalibrating could differ in the last bits (threads),
    // which would change every item's fingerprint.
    std::ostringstream key;
    key << "board=" << copts.board_cols << "x" << copts.board_rows << "," << Num(copts.square_mm)
        << "\n";
    for (const fs::path& f : left) key << "left:" << FileStamp(f) << "\n";
    for (const fs::path& f : right) key << "right:" << FileStamp(f) << "\n";
    const std::string images_key = Sha256OfString(key.str());
    const fs::path yml = out_dir / "calibration.yml";
    const fs::path stamp = out_dir / "calibration.images.sha256";
    std::error_code ec;
    bool reused = false;
    if (!options.force && fs::exists(yml, ec) && fs::exists(stamp, ec)) {
      try {
        if (ReadFile(stamp) == images_key) {
          calibration = capture::ReadStereoCalibration(yml);
          reused = true;
          Log().info("capture: calibration of {} pairs reused from {}", left.size(), yml.string());
        }
      } catch (const DataError&) {
        reused = false;  // unreadable: calibrate again
      }
    }
    if (!reused) {
      capture::CalibrationSummary csum;
      calibration = capture::CalibrateStereo(left, right, copts, &csum);
      capture::WriteStereoCalibration(yml, calibration);
      // Written back through the reader, so that this run and a resumed one use the same bits.
      calibration = capture::ReadStereoCalibration(yml);
      WriteFileAtomically(stamp, images_key);
      Log().info("capture: calibrated from {} image pairs, RMS {:.3f} px, epipolar {:.3f} px",
                 csum.num_used, csum.rms_px, csum.epipolar_error_px);
    }
  } else {
    throw DataError(manifest.path, "", "the rig has neither a calibration file nor images");
  }
  const MarkerTemplate templ = MarkerTemplate::FromManifest(manifest.markers);
  CaptureOptions item_options = options.capture;
  if (item_options.recording.rate_hz <= 0) item_options.recording.rate_hz = manifest.rate_hz;

  ReportStart(progress, "capture", items.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t i = next++; i < items.size(); i = next++) {
      const ManifestItem& item = *items[i];
      ItemCaptureSummary& s = run.items[i];
      s.item_id = item.id;
      try {
        const std::string left = item.stereo.left.path.string();
        const std::string right = item.stereo.right.path.string();
        const fs::path out = out_dir / (item.id + ".h5");
        const std::string fingerprint =
            CaptureFingerprint(item.id, left, right, calibration, templ, item_options);
        bool up_to_date = false;
        if (!options.force && fs::exists(out)) {
          try {
            up_to_date = TrackFileReader(out).RootAttribute("capture_fingerprint") == fingerprint;
          } catch (const DataError&) {
            up_to_date = false;  // unreadable: recompute
          }
        }
        if (up_to_date) {
          s.skipped = true;
        } else {
          ItemCaptureResult r =
              CaptureStereoItem(item.id, left, right, calibration, templ, item_options, nullptr);
          TrackFileWriter writer(out);
          writer.SetRootAttribute("capture_fingerprint", fingerprint);
          writer.SetRootAttribute("speaker", manifest.speaker.id);
          writer.AddMarkers(item.id, r.head);
          if (r.head.frame == MarkerFrame::kHead) {
            ExtraTrack world;
            world.rate_hz = r.world.rate_hz;
            world.unit = "mm";
            for (const std::string& name : r.world.names) {
              for (const char* axis : {".x", ".y", ".z"}) world.columns.push_back(name + axis);
            }
            world.values = r.world.positions;
            writer.AddExtra(item.id, "markers_world", world);
          }
          ExtraTrack stats;
          stats.rate_hz = r.world.rate_hz;
          stats.columns = {"left_detections", "right_detections", "points", "reprojection_px"};
          stats.values = r.frame_stats;
          writer.AddExtra(item.id, "frame_stats", stats);
          writer.Commit();
          s = r.summary;
        }
      } catch (const std::exception& e) {
        s.failed = true;
        s.error = e.what();
        Log().error("capture: item {}: {}", item.id, e.what());
      }
      ReportAdvance(progress);
    }
  };
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, static_cast<int>(items.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  ReportFinish(progress);
  for (const ItemCaptureSummary& s : run.items) {
    if (s.failed) {
      ++run.failed;
    } else if (s.skipped) {
      ++run.skipped;
    } else {
      ++run.processed;
    }
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

}  // namespace labial
