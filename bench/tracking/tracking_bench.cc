// Throughput of the tracking front end, in stereo frames per second, from video decode through
// triangulation, side by side with decode alone (the floor) and a baseline of OpenCV's
// SimpleBlobDetector + cv::triangulatePoints.
//
//   tracking_bench [--frames N] [--width W] [--height H] [--markers M] [--dir DIR] [--repeat R]
//
// The stereo videos are generated on demand (dark anti-aliased dots on a textured background,
// seen by two cameras 120 mm apart at 600 mm), losslessly (FFV1) when OpenCV's video backend has
// it, else MJPG, into DIR (default: a temporary folder), and removed at the end.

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
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tracking/correspondence.h"
#include "tracking/detection.h"
#include "tracking/triangulation.h"

namespace {

using labial::ProjectionMatrix;

struct Config {
  int frames = 120;
  int width = 640;
  int height = 480;
  int markers = 30;
  int repeat = 3;
  std::filesystem::path dir;
};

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

bool WriteVideos(const Config& config, const Scene& scene, const std::filesystem::path& left,
                 const std::filesystem::path& right, std::string* codec) {
  std::mt19937 rng(59);
  // Skin-like texture: broad shading (110..200) plus fine grain (+-6 grey levels).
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
  for (const auto& [fourcc, name] :
       {std::pair{cv::VideoWriter::fourcc('F', 'F', 'V', '1'), "FFV1"},
        std::pair{cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), "MJPG"}}) {
    cv::VideoWriter wl(left.string(), fourcc, 120.0, cv::Size(config.width, config.height));
    cv::VideoWriter wr(right.string(), fourcc, 120.0, cv::Size(config.width, config.height));
    if (!wl.isOpened() || !wr.isOpened()) continue;
    for (int f = 0; f < config.frames; ++f) {
      const auto m = MarkersAt(scene, f);
      wl.write(Render(texture, scene.views[0], m));
      wr.write(Render(texture, scene.views[1], m));
    }
    *codec = name;
    return true;
  }
  return false;
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Result {
  double fps = 0;
  double points_per_frame = 0;
  double median_error_mm = 0;
};

// mode 0: decode only; 1: ours; 2: baseline; 3: ours, one thread per camera.
Result Run(int mode, const Config& config, const Scene& scene, const std::filesystem::path& left,
           const std::filesystem::path& right) {
  cv::VideoCapture cl(left.string()), cr(right.string());
  if (!cl.isOpened() || !cr.isOpened()) {
    std::fprintf(stderr, "cannot open the generated videos\n");
    std::exit(1);
  }
  labial::DetectionOptions detection;
  detection.min_contrast = 30;
  detection.min_diameter_px = 3;
  detection.max_diameter_px = 20;
  labial::MarkerDetector dl(detection), dr(detection);
  labial::CorrespondenceOptions correspondence;
  const labial::TriangulationOptions triangulation;
  const labial::FrameMatcher matcher(scene.views, correspondence, triangulation);
  cv::SimpleBlobDetector::Params params;
  params.filterByColor = true;
  params.blobColor = 0;
  params.minArea = 7;
  params.maxArea = 400;
  cv::Ptr<cv::SimpleBlobDetector> blobs = cv::SimpleBlobDetector::create(params);
  cv::Mat P0(3, 4, CV_64F), P1(3, 4, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      P0.at<double>(r, c) = scene.views[0](r, c);
      P1.at<double>(r, c) = scene.views[1](r, c);
    }
  }
  const Eigen::Matrix3d F = labial::FundamentalFromProjections(scene.views[0], scene.views[1]);
  cv::Mat left_frame, right_frame, gl, gr;
  long points = 0;
  std::vector<double> errors;
  const auto start = std::chrono::steady_clock::now();
  int frames = 0;
  for (; frames < config.frames; ++frames) {
    if (mode == 3) {
      // Ours with one thread per camera (decode + grey + detect), then matching: how
      // CaptureStereoItem's cameras can share a two-core machine.
      std::vector<labial::MarkerDetection> da, db;
      bool ok_right = false;
      std::thread right([&] {
        ok_right = cr.read(right_frame);
        if (!ok_right) return;
        cv::cvtColor(right_frame, gr, cv::COLOR_BGR2GRAY);
        db = dr.Detect(gr);
      });
      const bool ok_left = cl.read(left_frame);
      if (ok_left) {
        cv::cvtColor(left_frame, gl, cv::COLOR_BGR2GRAY);
        da = dl.Detect(gl);
      }
      right.join();
      if (!ok_left || !ok_right) break;
      std::vector<std::vector<Eigen::Vector2d>> pts(2);
      for (const auto& d : da) pts[0].push_back(d.centre);
      for (const auto& d : db) pts[1].push_back(d.centre);
      std::vector<Eigen::Vector3d> found;
      for (const auto& p : matcher.Match(pts)) found.push_back(p.position);
      points += static_cast<long>(found.size());
      const auto truth = MarkersAt(scene, frames);
      for (const auto& p : found) {
        double best = 1e300;
        for (const auto& t : truth) best = std::min(best, (p - t).norm());
        errors.push_back(best);
      }
      continue;
    }
    if (!cl.read(left_frame) || !cr.read(right_frame)) break;
    if (mode == 0) continue;
    cv::cvtColor(left_frame, gl, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right_frame, gr, cv::COLOR_BGR2GRAY);
    std::vector<Eigen::Vector3d> found;
    if (mode == 1) {
      const auto a = dl.Detect(gl);
      const auto b = dr.Detect(gr);
      std::vector<std::vector<Eigen::Vector2d>> pts(2);
      for (const auto& d : a) pts[0].push_back(d.centre);
      for (const auto& d : b) pts[1].push_back(d.centre);
      for (const auto& p : matcher.Match(pts)) found.push_back(p.position);
    } else {
      std::vector<cv::KeyPoint> ka, kb;
      blobs->detect(gl, ka);
      blobs->detect(gr, kb);
      // Nearest epipolar line, then cv::triangulatePoints.
      std::vector<cv::Point2f> xa, xb;
      for (const cv::KeyPoint& k : ka) {
        const Eigen::Vector2d a(k.pt.x, k.pt.y);
        double best = correspondence.max_epipolar_px;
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
      if (!xa.empty()) {
        cv::Mat X;
        cv::triangulatePoints(P0, P1, xa, xb, X);
        X.convertTo(X, CV_64F);
        for (int i = 0; i < X.cols; ++i) {
          const double w = X.at<double>(3, i);
          found.emplace_back(X.at<double>(0, i) / w, X.at<double>(1, i) / w,
                             X.at<double>(2, i) / w);
        }
      }
    }
    points += static_cast<long>(found.size());
    // Accuracy (outside the timed work would be fairer, but it is tiny next to detection).
    const auto truth = MarkersAt(scene, frames);
    for (const auto& p : found) {
      double best = 1e300;
      for (const auto& t : truth) best = std::min(best, (p - t).norm());
      errors.push_back(best);
    }
  }
  Result r;
  r.fps = frames / Seconds(start);
  r.points_per_frame = frames > 0 ? static_cast<double>(points) / frames : 0;
  if (!errors.empty()) {
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    r.median_error_mm = errors[errors.size() / 2];
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Config config;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const std::string value = argv[i + 1];
    if (flag == "--frames")
      config.frames = std::stoi(value);
    else if (flag == "--width")
      config.width = std::stoi(value);
    else if (flag == "--height")
      config.height = std::stoi(value);
    else if (flag == "--markers")
      config.markers = std::stoi(value);
    else if (flag == "--repeat")
      config.repeat = std::stoi(value);
    else if (flag == "--dir")
      config.dir = value;
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  const bool temporary = config.dir.empty();
  if (temporary) {
    config.dir = std::filesystem::temp_directory_path() /
                 ("labial_tracking_bench_" + std::to_string(std::random_device()()));
  }
  std::filesystem::create_directories(config.dir);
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
  const auto left = config.dir / "left.avi", right = config.dir / "right.avi";
  std::string codec;
  if (!WriteVideos(config, scene, left, right, &codec)) {
    std::fprintf(stderr, "OpenCV cannot write FFV1 or MJPG video here\n");
    return 1;
  }
  std::printf("stereo video: %d frames %dx%d, %d markers, codec %s\n", config.frames, config.width,
              config.height, config.markers, codec.c_str());
  const char* names[4] = {"decode only (floor)", "labial (detect+match+triangulate)",
                          "baseline (SimpleBlobDetector+triangulatePoints)",
                          "labial, a thread per camera"};
  Result best[4];
  for (int rep = 0; rep < config.repeat; ++rep) {
    for (int mode = 0; mode < 4; ++mode) {
      const Result r = Run(mode, config, scene, left, right);
      if (r.fps > best[mode].fps) best[mode] = r;
    }
  }
  std::printf("%-50s %12s %10s %14s\n", "pipeline", "stereo fps", "points/fr", "median err mm");
  for (int mode = 0; mode < 4; ++mode) {
    std::printf("%-50s %12.1f %10.1f %14.3f\n", names[mode], best[mode].fps,
                best[mode].points_per_frame, best[mode].median_error_mm);
  }
  // Processing time per stereo frame beyond decoding (ms), single-threaded.
  const double decode_ms = 1000.0 / best[0].fps;
  const double ours_ms = 1000.0 / best[1].fps - decode_ms;
  const double base_ms = 1000.0 / best[2].fps - decode_ms;
  std::printf("labial / baseline: %.2fx (goal >= 3x); decode / labial: %.2fx (goal <= 2x)\n",
              best[1].fps / best[2].fps, best[0].fps / best[1].fps);
  std::printf("threaded: labial / baseline %.2fx, decode / labial %.2fx\n",
              best[3].fps / best[2].fps, best[0].fps / best[3].fps);
  std::printf("beyond decode: labial %.2f ms, baseline %.2f ms per stereo frame (%.2fx)\n", ours_ms,
              base_ms, ours_ms > 0 ? base_ms / ours_ms : 0.0);
  // The lines scripts/bench.sh gathers: what | labial | baseline | ratio | goal | status.
  const double vs_base = best[1].fps / best[2].fps, vs_decode = best[0].fps / best[1].fps;
  std::printf(
      "RESULT|stereo tracking, decode to 3D (stereo fps)|%.1f fps|blob+triangulate %.1f fps|"
      "%.2fx|>= 3x|%s\n",
      best[1].fps, best[2].fps, vs_base, vs_base >= 3.0 ? "met" : "MISSED");
  std::printf(
      "RESULT|stereo tracking against decode alone (stereo fps)|%.1f fps|decode %.1f fps|"
      "%.2fx slower|<= 2x slower|%s\n",
      best[1].fps, best[0].fps, vs_decode, vs_decode <= 2.0 ? "met" : "MISSED");
  std::printf(
      "RESULT|tracking work beyond decode (ms per stereo frame)|%.2f ms|blob+triangulate "
      "%.2f ms|%.2fx|-|info\n",
      ours_ms, base_ms, ours_ms > 0 ? base_ms / ours_ms : 0.0);
  if (temporary) std::filesystem::remove_all(config.dir);
  return 0;
}
