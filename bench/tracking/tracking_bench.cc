// Cost of the tracking front end, per stereo frame, from decoding through triangulation, side by
// side with decoding alone (the floor) and a baseline of OpenCV's SimpleBlobDetector +
// cv::triangulatePoints.
//
//   tracking_bench [--frames N] [--width W] [--height H] [--markers M] [--dir DIR] [--repeat R]
//                  [--decoder-threads T] [--read-ahead Q]
//                  [--recording R1,R2,...]   (default ffv1-yuv420p,opencv-mjpg,png)
//   R: ffv1-yuv420p, ffv1-yuv420p-range, ffv1-bgr0, ffv1-gray, opencv-ffv1, opencv-mjpg, png
//
// The stereo recordings are generated on demand (dark anti-aliased dots on a textured background,
// seen by two cameras 120 mm apart at 600 mm) in DIR (default: a temporary folder, removed at the
// end): lossless FFV1 by capture::Ffv1Writer (version 3, 4 slices, every frame a key frame;
// pixels as a colour camera delivers them, YUV 4:2:0, or bgr0 / gray; Golomb-Rice coded, or range
// coded for ffv1-yuv420p-range), by cv::VideoWriter (opencv-ffv1: FFV1 version 0/1, BGRA, no
// slices, a key frame every 12 frames; opencv-mjpg: Motion JPEG, yuvj420p), or grey PNG sequences
// as the simulator writes them (png: zlib level 1, Huffman only; DIR/left/%05d.png).
//
// Pipelines, each run R times, alternating run after run (wall time and process CPU time):
//  - decode only, labial: capture::StereoRecording (libavcodec straight to grey, or cv::imread for
//    PNG; both cameras read ahead in their own threads) -- the floor of labial's pipeline;
//  - decode only, cv::VideoCapture (to BGR) -- the floor of the baseline;
//  - labial: TriangulateStereoRecording, the `labial capture` path (decode, detect, undistort,
//    match, triangulate);
//  - baseline, as an OpenCV user writes it, single thread: cv::VideoCapture + cv::cvtColor +
//    cv::SimpleBlobDetector + nearest epipolar line + cv::triangulatePoints.
// Goals (issue 19), from CPU time (the figure a loaded, shared machine disturbs least), each the
// median of the repetitions' ratios:
//  - CPU beyond decoding (labial minus its decoding, baseline minus cv::VideoCapture's) at most
//    1/10 of the baseline's;
//  - end to end within 1.25x of decoding alone on FFV1, 2x on MJPEG and PNG sequences.
// Wall-time frame rates and their ratios are printed beside them, for the record.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "bench/bench_clock.h"
#include "capture/calibration.h"
#include "capture/recording.h"
#include "capture/video.h"
#include "tracking/capture_pipeline.h"
#include "tracking/correspondence.h"
#include "tracking/detection.h"
#include "tracking/triangulation.h"

namespace {

using labial::ProjectionMatrix;
using labial::bench::CpuSeconds;

const std::vector<std::string> kRecordings = {"ffv1-yuv420p", "ffv1-yuv420p-range", "ffv1-bgr0",
                                              "ffv1-gray",    "opencv-ffv1",        "opencv-mjpg",
                                              "png"};

struct Config {
  int frames = 120;
  int width = 640;
  int height = 480;
  int markers = 30;
  int repeat = 3;
  int decoder_threads = 0;  // labial's FFmpeg threads per camera (0: half the cores each)
  int read_ahead = 4;       // labial's frames decoded ahead per camera
  // The recordings benched (--recording, comma-separated), and the one being benched.
  std::vector<std::string> recordings = {"ffv1-yuv420p", "opencv-mjpg", "png"};
  std::string recording;
  bool keep_videos = false;  // --dir given: the recordings stay there (the last one's)
  std::filesystem::path dir;
};

// The end-to-end goal against decoding alone: 1.25x on FFV1, 2x on MJPEG and PNG sequences.
double EndToEndGoal(const std::string& recording) {
  return recording.find("ffv1") != std::string::npos ? 1.25 : 2.0;
}
constexpr double kBeyondDecodingGoal = 0.1;  // of the baseline's CPU beyond decoding

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty()           ? 0.0
         : v.size() % 2 == 1 ? v[v.size() / 2]
                             : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

ProjectionMatrix Camera(double x_mm, double f, double cx, double cy) {
  // Camera at (x, 0, -600) looking along +z at the face plane z = 0 (converging slightly).
  const double yaw = -std::atan2(x_mm, 600.0);
  Eigen::Matrix3d R;
  R << std::cos(yaw), 0, -std::sin(yaw), 0, 1, 0, std::sin(yaw), 0, std::cos(yaw);
  const Eigen::Vector3d C(x_mm, 0, -600);
  Eigen::Matrix3d K;
  K << f, 0, cx, 0, f, cy, 0, 0, 1;
  ProjectionMatrix P;
  P.leftCols<3>() = K * R;
  P.col(3) = -K * R * C;
  return P;
}

struct Scene {
  std::vector<ProjectionMatrix> views;
  std::vector<Eigen::Vector3d> rest;  // marker positions at rest, mm
};

Scene MakeScene(const Config& config) {
  Scene scene;
  const double f = 1.9 * config.width;
  scene.views = {Camera(-60, f, config.width / 2.0, config.height / 2.0),
                 Camera(60, f, config.width / 2.0, config.height / 2.0)};
  std::mt19937 rng(59);
  std::uniform_real_distribution<double> ux(-55, 55), uy(-40, 40), uz(-10, 10);
  while (static_cast<int>(scene.rest.size()) < config.markers) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    bool far = true;
    for (const auto& q : scene.rest) far &= (p - q).norm() > 14.0;
    if (far) scene.rest.push_back(p);
  }
  return scene;
}

std::vector<Eigen::Vector3d> MarkersAt(const Scene& scene, int frame) {
  std::vector<Eigen::Vector3d> p = scene.rest;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double phase = 0.37 * i;
    p[i] += Eigen::Vector3d(2.0 * std::sin(0.11 * frame + phase), 3.0 * std::sin(0.07 * frame),
                            1.5 * std::cos(0.05 * frame + phase));
  }
  return p;
}

cv::Mat Render(const cv::Mat& texture, const ProjectionMatrix& P,
               const std::vector<Eigen::Vector3d>& markers) {
  cv::Mat img = texture.clone();
  constexpr int kShift = 4;  // sub-pixel drawing
  for (const Eigen::Vector3d& X : markers) {
    const Eigen::Vector3d h = P.leftCols<3>() * X + P.col(3);
    const double u = h.x() / h.z(), v = h.y() / h.z();
    const double radius = 2.5 * 1200.0 / h.z();  // 5 mm dots
    cv::circle(img, cv::Point(cvRound(u * (1 << kShift)), cvRound(v * (1 << kShift))),
               cvRound(radius * (1 << kShift)), cv::Scalar(40, 40, 40), cv::FILLED, cv::LINE_AA,
               kShift);
  }
  return img;
}

// Skin-like texture, BGR: broad shading (110..200) plus fine grain (+-6 grey levels).
cv::Mat MakeTexture(const Config& config) {
  cv::Mat noise(config.height, config.width, CV_32F), grain(config.height, config.width, CV_32F);
  cv::randn(noise, 0, 1);
  cv::randn(grain, 0, 1);
  cv::Mat smooth, fine;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 25.0);
  cv::GaussianBlur(grain, fine, cv::Size(0, 0), 1.5);
  cv::normalize(smooth, smooth, 110, 200, cv::NORM_MINMAX);
  cv::normalize(fine, fine, -6, 6, cv::NORM_MINMAX);
  cv::Mat tex;
  cv::Mat(smooth + fine).convertTo(tex, CV_8U);
  cv::Mat texture;
  cv::cvtColor(tex, texture, cv::COLOR_GRAY2BGR);
  return texture;
}

// The bench's stereo camera pair as a calibration (no distortion): what `labial capture` gets.
labial::capture::StereoCalibration Calibration(const Config& config, const Scene& scene) {
  labial::capture::StereoCalibration calibration;
  for (int v = 0; v < 2; ++v) {
    labial::capture::CameraModel& c = v == 0 ? calibration.left : calibration.right;
    const ProjectionMatrix& P = scene.views[v];
    c.width = config.width;
    c.height = config.height;
    const double f = 1.9 * config.width;
    c.K << f, 0, config.width / 2.0, 0, f, config.height / 2.0, 0, 0, 1;
    c.R = c.K.inverse() * P.leftCols<3>();
    c.T = c.K.inverse() * P.col(3);
  }
  calibration.R = calibration.right.R * calibration.left.R.transpose();
  calibration.T = calibration.right.T - calibration.R * calibration.left.T;
  return calibration;
}

// A generated stereo recording: the two cameras' sources (files or printf patterns).
struct Recording {
  std::string left;
  std::string right;
  std::string codec;  // how it was written, for the table
};

// Calls write(camera, frame, image) for every frame of both cameras, rendered in BGR.
template <typename Write>
void RenderFrames(const Config& config, const Scene& scene, Write write) {
  const cv::Mat texture = MakeTexture(config);
  for (int f = 0; f < config.frames; ++f) {
    const auto m = MarkersAt(scene, f);
    for (int camera : {0, 1}) write(camera, f, Render(texture, scene.views[camera], m));
  }
}

Recording WriteFfv1(const Config& config, const Scene& scene) {
  const std::string& name = config.recording;
  const bool range = name.size() > 6 && name.compare(name.size() - 6, 6, "-range") == 0;
  const std::string pixels = name.substr(5, name.size() - 5 - (range ? 6 : 0));
  labial::capture::Ffv1WriterOptions options;
  options.range_coder = range;
  options.rate_hz = 120.0;
  options.yuv420 = pixels == "yuv420p";
  const Recording recording{(config.dir / "left.mkv").string(), (config.dir / "right.mkv").string(),
                            "FFV1 v3 " + pixels + (range ? " range coded" : "") +
                                ", 4 slices, key frames only (capture::Ffv1Writer)"};
  labial::capture::Ffv1Writer wl(recording.left, options), wr(recording.right, options);
  RenderFrames(config, scene, [&](int camera, int, cv::Mat image) {
    if (pixels == "gray") cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
    (camera == 0 ? wl : wr).Write(image);
  });
  wl.Close();
  wr.Close();
  return recording;
}

// opencv-ffv1, opencv-mjpg; false when this OpenCV cannot write it.
bool WriteOpenCv(const Config& config, const Scene& scene, Recording* recording) {
  const bool mjpg = config.recording == "opencv-mjpg";
  const int fourcc = mjpg ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                          : cv::VideoWriter::fourcc('F', 'F', 'V', '1');
  *recording = {(config.dir / "left.mkv").string(), (config.dir / "right.mkv").string(),
                mjpg ? "MJPG (cv::VideoWriter)"
                     : "FFV1 v0/1 bgra, no slices, key frame every 12 (cv::VideoWriter)"};
  const cv::Size size(config.width, config.height);
  cv::VideoWriter wl(recording->left, fourcc, 120.0, size);
  cv::VideoWriter wr(recording->right, fourcc, 120.0, size);
  if (!wl.isOpened() || !wr.isOpened()) return false;
  RenderFrames(config, scene, [&](int camera, int, const cv::Mat& image) {
    (camera == 0 ? wl : wr).write(image);
  });
  return true;
}

// Grey PNG sequences, as simulator/simulate.cc writes its renders.
Recording WritePng(const Config& config, const Scene& scene) {
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY,
                                cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY};
  for (const char* camera : {"left", "right"})
    std::filesystem::create_directories(config.dir / camera);
  RenderFrames(config, scene, [&](int camera, int f, const cv::Mat& image) {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    const auto file = config.dir / (camera == 0 ? "left" : "right") / fmt::format("{:05d}.png", f);
    if (!cv::imwrite(file.string(), grey, png)) {
      std::fprintf(stderr, "cannot write %s\n", file.c_str());
      std::exit(1);
    }
  });
  return {(config.dir / "left" / "%05d.png").string(), (config.dir / "right" / "%05d.png").string(),
          "grey PNG sequence, zlib level 1, Huffman only (as the simulator writes)"};
}

bool WriteRecording(const Config& config, const Scene& scene, Recording* recording) {
  if (config.recording.rfind("ffv1-", 0) == 0) {
    *recording = WriteFfv1(config, scene);
    return true;
  }
  if (config.recording == "png") {
    *recording = WritePng(config, scene);
    return true;
  }
  return WriteOpenCv(config, scene, recording);
}

void RemoveRecording(const Config& config) {
  for (const char* name : {"left.mkv", "right.mkv", "left", "right"}) {
    std::filesystem::remove_all(config.dir / name);
  }
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Result {
  double wall_s = 0;
  double cpu_s = 0;
  int frames = 0;
  double points_per_frame = 0;
  double median_error_mm = 0;
  double fps() const { return wall_s > 0 ? frames / wall_s : 0; }
  double cpu_ms_per_frame() const { return 1000.0 * cpu_s / std::max(1, frames); }
};

enum Mode { kDecodeLabial, kDecodeOpenCv, kLabial, kBaseline, kNumModes };

// Nearest true marker per triangulated point (outside the timed work).
void Accuracy(const Scene& scene, const std::vector<std::vector<Eigen::Vector3d>>& found,
              Result* r) {
  std::vector<double> errors;
  long points = 0;
  for (std::size_t f = 0; f < found.size(); ++f) {
    const auto truth = MarkersAt(scene, static_cast<int>(f));
    for (const auto& p : found[f]) {
      double best = 1e300;
      for (const auto& t : truth) best = std::min(best, (p - t).norm());
      errors.push_back(best);
    }
    points += static_cast<long>(found[f].size());
  }
  r->points_per_frame = found.empty() ? 0 : static_cast<double>(points) / found.size();
  if (!errors.empty()) {
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    r->median_error_mm = errors[errors.size() / 2];
  }
}

labial::CaptureOptions LabialOptions(const Config& config) {
  labial::CaptureOptions options;
  options.detection.min_contrast = 30;
  options.detection.min_diameter_px = 3;
  options.detection.max_diameter_px = 20;
  options.recording.decoder_threads = config.decoder_threads;
  options.recording.read_ahead = config.read_ahead;
  return options;
}

Result RunDecodeLabial(const Config& config, const Recording& recording) {
  Result r;
  const labial::CaptureOptions options = LabialOptions(config);
  const auto start = std::chrono::steady_clock::now();
  const double cpu = CpuSeconds();
  labial::capture::StereoRecording stereo(recording.left, recording.right, options.recording);
  labial::capture::StereoFrame frame;
  while (r.frames < config.frames && stereo.Next(&frame)) ++r.frames;
  r.wall_s = Seconds(start);
  r.cpu_s = CpuSeconds() - cpu;
  return r;
}

Result RunLabial(const Config& config, const Scene& scene, const Recording& recording) {
  Result r;
  const labial::CaptureOptions options = LabialOptions(config);
  const labial::capture::StereoCalibration calibration = Calibration(config, scene);
  const auto start = std::chrono::steady_clock::now();
  const double cpu = CpuSeconds();
  const labial::StereoPoints points = labial::TriangulateStereoRecording(
      recording.left, recording.right, calibration, options, nullptr);
  r.wall_s = Seconds(start);
  r.cpu_s = CpuSeconds() - cpu;
  r.frames = static_cast<int>(points.frames.size());
  std::vector<std::vector<Eigen::Vector3d>> found;
  for (const auto& frame : points.frames) {
    found.emplace_back();
    for (const labial::FramePoint& p : frame) found.back().push_back(p.position);
  }
  Accuracy(scene, found, &r);
  return r;
}

// The baseline's matching and triangulation of one frame's blobs: nearest epipolar line, then
// cv::triangulatePoints.
std::vector<Eigen::Vector3d> BaselineTriangulate(const std::vector<cv::KeyPoint>& ka,
                                                 const std::vector<cv::KeyPoint>& kb,
                                                 const Eigen::Matrix3d& F, const cv::Mat& P0,
                                                 const cv::Mat& P1, double max_epipolar_px) {
  std::vector<cv::Point2f> xa, xb;
  for (const cv::KeyPoint& k : ka) {
    const Eigen::Vector2d a(k.pt.x, k.pt.y);
    double best = max_epipolar_px;
    int best_j = -1;
    for (std::size_t j = 0; j < kb.size(); ++j) {
      const double d =
          labial::SymmetricEpipolarDistance(F, a, Eigen::Vector2d(kb[j].pt.x, kb[j].pt.y));
      if (d < best) {
        best = d;
        best_j = static_cast<int>(j);
      }
    }
    if (best_j >= 0) {
      xa.push_back(k.pt);
      xb.push_back(kb[best_j].pt);
    }
  }
  std::vector<Eigen::Vector3d> points;
  if (xa.empty()) return points;
  cv::Mat X;
  cv::triangulatePoints(P0, P1, xa, xb, X);
  X.convertTo(X, CV_64F);
  for (int i = 0; i < X.cols; ++i) {
    const double w = X.at<double>(3, i);
    points.emplace_back(X.at<double>(0, i) / w, X.at<double>(1, i) / w, X.at<double>(2, i) / w);
  }
  return points;
}

cv::Mat ToCv(const ProjectionMatrix& P) {
  cv::Mat out(3, 4, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 4; ++c) out.at<double>(i, c) = P(i, c);
  }
  return out;
}

// cv::VideoCapture, as an OpenCV user opens a video or an image sequence (printf pattern); with
// `decode_only`, no detection.
Result RunBaseline(const Config& config, const Scene& scene, const Recording& recording,
                   bool decode_only) {
  Result r;
  std::vector<std::vector<Eigen::Vector3d>> found;
  const auto start = std::chrono::steady_clock::now();
  const double cpu = CpuSeconds();
  cv::VideoCapture cl(recording.left), cr(recording.right);
  if (!cl.isOpened() || !cr.isOpened()) {
    std::fprintf(stderr, "cv::VideoCapture cannot open %s\n", recording.left.c_str());
    std::exit(1);
  }
  cv::SimpleBlobDetector::Params params;
  params.filterByColor = true;
  params.blobColor = 0;
  params.minArea = 7;
  params.maxArea = 400;
  cv::Ptr<cv::SimpleBlobDetector> blobs = cv::SimpleBlobDetector::create(params);
  const cv::Mat P0 = ToCv(scene.views[0]), P1 = ToCv(scene.views[1]);
  const Eigen::Matrix3d F = labial::FundamentalFromProjections(scene.views[0], scene.views[1]);
  const double max_epipolar_px = labial::CorrespondenceOptions().max_epipolar_px;
  cv::Mat left_frame, right_frame, gl, gr;
  for (; r.frames < config.frames; ++r.frames) {
    if (!cl.read(left_frame) || !cr.read(right_frame)) break;
    if (decode_only) continue;
    // (An image sequence may come grey, by cv::VideoCapture's image backend.)
    if (left_frame.channels() == 1) {
      gl = left_frame;
      gr = right_frame;
    } else {
      cv::cvtColor(left_frame, gl, cv::COLOR_BGR2GRAY);
      cv::cvtColor(right_frame, gr, cv::COLOR_BGR2GRAY);
    }
    std::vector<cv::KeyPoint> ka, kb;
    blobs->detect(gl, ka);
    blobs->detect(gr, kb);
    found.push_back(BaselineTriangulate(ka, kb, F, P0, P1, max_epipolar_px));
  }
  r.wall_s = Seconds(start);
  r.cpu_s = CpuSeconds() - cpu;
  Accuracy(scene, found, &r);
  return r;
}

Result Run(Mode mode, const Config& config, const Scene& scene, const Recording& recording) {
  switch (mode) {
    case kDecodeLabial:
      return RunDecodeLabial(config, recording);
    case kLabial:
      return RunLabial(config, scene, recording);
    case kDecodeOpenCv:
    case kBaseline:
    default:
      return RunBaseline(config, scene, recording, mode == kDecodeOpenCv);
  }
}

// How labial's reader decodes this recording, for the table.
std::string DescribeReader(const Config& config, const Recording& recording) {
  const labial::CaptureOptions options = LabialOptions(config);
  const labial::capture::StereoRecording probe(recording.left, recording.right, options.recording);
  const std::string decoder =
      probe.check().left.is_video ? probe.check().left.decoder : "cv::imread";
  return fmt::format("{} per camera, {} reader threads (read-ahead {} frames)", decoder,
                     probe.reader_threads(), config.read_ahead);
}

// Every pipeline's table row: median fps and its range, CPU, points and accuracy.
void PrintTable(const std::vector<Result> (&runs)[kNumModes]) {
  const char* names[kNumModes] = {"decode only, labial (floor)",
                                  "decode only, cv::VideoCapture (BGR)",
                                  "labial (decode+detect+match+triangulate)",
                                  "baseline (VideoCapture+SimpleBlobDetector+triang.)"};
  std::printf("%-52s %8s %15s %9s %8s %8s\n", "pipeline", "med. fps", "fps range", "CPU ms/f",
              "pts/fr", "err mm");
  for (int mode = 0; mode < kNumModes; ++mode) {
    std::vector<double> fps, cpu;
    for (const Result& r : runs[mode]) {
      fps.push_back(r.fps());
      cpu.push_back(r.cpu_ms_per_frame());
    }
    const Result& first = runs[mode].front();
    std::printf("%-52s %8.1f %6.1f .. %6.1f %9.2f %8.1f %8.3f\n", names[mode], Median(fps),
                *std::min_element(fps.begin(), fps.end()),
                *std::max_element(fps.begin(), fps.end()), Median(cpu), first.points_per_frame,
                first.median_error_mm);
  }
}

// A ratio per repetition (the pipelines of one repetition ran one after the other, under the
// same load), summarised by its median and range.
struct Ratio {
  double median = 0, low = 0, high = 0;
};

template <typename F>
Ratio PerRepetition(int repeat, F ratio_of) {
  std::vector<double> v;
  for (int rep = 0; rep < repeat; ++rep) v.push_back(ratio_of(rep));
  return {Median(v), *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())};
}

// The goals' ratios and the RESULT lines scripts/bench.sh gathers:
// what | labial | baseline | ratio | goal | status.
void PrintGoals(const Config& config, const std::vector<Result> (&runs)[kNumModes]) {
  const auto cpu = [&](int mode, int rep) { return runs[mode][rep].cpu_ms_per_frame(); };
  const auto beyond = [&](int rep) { return cpu(kLabial, rep) - cpu(kDecodeLabial, rep); };
  const auto base_beyond = [&](int rep) { return cpu(kBaseline, rep) - cpu(kDecodeOpenCv, rep); };
  std::vector<double> ours_ms, base_ms, decode_ms, labial_ms;
  for (int rep = 0; rep < config.repeat; ++rep) {
    ours_ms.push_back(beyond(rep));
    base_ms.push_back(base_beyond(rep));
    decode_ms.push_back(cpu(kDecodeLabial, rep));
    labial_ms.push_back(cpu(kLabial, rep));
  }
  const Ratio share =
      PerRepetition(config.repeat, [&](int rep) { return beyond(rep) / base_beyond(rep); });
  const Ratio e2e_cpu = PerRepetition(
      config.repeat, [&](int rep) { return cpu(kLabial, rep) / cpu(kDecodeLabial, rep); });
  const Ratio e2e_wall = PerRepetition(config.repeat, [&](int rep) {
    return runs[kDecodeLabial][rep].fps() / runs[kLabial][rep].fps();
  });
  const Ratio vs_base = PerRepetition(config.repeat, [&](int rep) {
    return runs[kLabial][rep].fps() / runs[kBaseline][rep].fps();
  });
  const double goal = EndToEndGoal(config.recording);
  const bool share_met = share.median <= kBeyondDecodingGoal, e2e_met = e2e_cpu.median <= goal;
  std::printf(
      "CPU beyond decoding: labial %.2f ms, baseline %.2f ms per stereo frame: %.3f of the "
      "baseline's (1/%.1f; per repetition %.3f .. %.3f; goal <= 1/10: %s)\n",
      Median(ours_ms), Median(base_ms), share.median, 1.0 / share.median, share.low, share.high,
      share_met ? "met" : "MISSED");
  std::printf(
      "end to end against decoding alone: %.2fx the CPU (%.2f .. %.2f; goal <= %.2fx: %s); "
      "wall %.2fx (%.2f .. %.2f); labial / baseline fps %.2fx (%.2f .. %.2f)\n",
      e2e_cpu.median, e2e_cpu.low, e2e_cpu.high, goal, e2e_met ? "met" : "MISSED", e2e_wall.median,
      e2e_wall.low, e2e_wall.high, vs_base.median, vs_base.low, vs_base.high);
  std::printf(
      "RESULT|tracking CPU beyond decoding, %s (ms per stereo frame)|%.2f ms|blob+triangulate "
      "%.2f ms|%.3f (1/%.0f)|<= 1/10|%s\n",
      config.recording.c_str(), Median(ours_ms), Median(base_ms), share.median, 1.0 / share.median,
      share_met ? "met" : "MISSED");
  std::printf(
      "RESULT|tracking end to end against decoding alone, %s (CPU ms per stereo frame)|%.2f "
      "ms|decode %.2f ms|%.2fx|<= %.2fx|%s\n",
      config.recording.c_str(), Median(labial_ms), Median(decode_ms), e2e_cpu.median, goal,
      e2e_met ? "met" : "MISSED");
}

// One recording: written, then every pipeline run config.repeat times, alternating; prints the
// table and the goals. False when the recording cannot be written.
bool BenchRecording(const Config& config, const Scene& scene) {
  Recording recording;
  if (!WriteRecording(config, scene, &recording)) {
    std::fprintf(stderr, "cannot write %s video here\n", config.recording.c_str());
    return false;
  }
  std::printf("%s: %d stereo frames %dx%d, %d markers, %s; %u cores; %d runs each\n",
              config.recording.c_str(), config.frames, config.width, config.height, config.markers,
              recording.codec.c_str(), std::thread::hardware_concurrency(), config.repeat);
  std::printf("labial's reader: %s\n", DescribeReader(config, recording).c_str());
  std::vector<Result> runs[kNumModes];
  for (int rep = 0; rep < config.repeat; ++rep) {
    for (int mode = 0; mode < kNumModes; ++mode) {
      runs[mode].push_back(Run(static_cast<Mode>(mode), config, scene, recording));
    }
  }
  PrintTable(runs);
  PrintGoals(config, runs);
  if (!config.keep_videos) RemoveRecording(config);
  return true;
}

// Flags into *config; false (after a message) on an unknown flag or recording.
bool ParseFlags(int argc, char** argv, Config* config) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const std::string value = argv[i + 1];
    if (flag == "--frames") {
      config->frames = std::stoi(value);
    } else if (flag == "--width") {
      config->width = std::stoi(value);
    } else if (flag == "--height") {
      config->height = std::stoi(value);
    } else if (flag == "--markers") {
      config->markers = std::stoi(value);
    } else if (flag == "--repeat") {
      config->repeat = std::max(1, std::stoi(value));
    } else if (flag == "--decoder-threads") {
      config->decoder_threads = std::stoi(value);
    } else if (flag == "--read-ahead") {
      config->read_ahead = std::stoi(value);
    } else if (flag == "--recording") {
      config->recordings.clear();
      for (std::size_t start = 0;;) {
        const std::size_t comma = value.find(',', start);
        const std::string name = value.substr(start, comma - start);
        if (std::find(kRecordings.begin(), kRecordings.end(), name) == kRecordings.end()) {
          std::fprintf(stderr, "unknown recording %s\n", name.c_str());
          return false;
        }
        config->recordings.push_back(name);
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    } else if (flag == "--dir") {
      config->dir = value;
    } else {
      std::fprintf(stderr, "unknown flag or value: %s %s\n", flag.c_str(), value.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Config config;
  if (!ParseFlags(argc, argv, &config)) return 2;
  const bool temporary = config.dir.empty();
  config.keep_videos = !temporary;
  if (temporary) {
    config.dir = std::filesystem::temp_directory_path() /
                 ("labial_tracking_bench_" + std::to_string(std::random_device()()));
  }
  std::filesystem::create_directories(config.dir);
  const Scene scene = MakeScene(config);
  const std::vector<std::string> recordings = config.recordings;
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    if (i > 0) std::printf("\n");
    config.recording = recordings[i];
    if (!BenchRecording(config, scene)) return 1;
  }
  if (temporary) std::filesystem::remove_all(config.dir);
  return 0;
}
