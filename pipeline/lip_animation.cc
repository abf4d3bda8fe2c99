#include "pipeline/lip_animation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "pipeline/audio_mux.h"

namespace labial::pipeline {
namespace {

// Linear interpolation of one parameter at time t; NaN outside the track or in a gap.
double Sample(const ParamTracks& params, LabialParam param, double t) {
  const int p = static_cast<int>(param);
  if (!params.available[p] || params.num_frames() == 0) return std::nan("");
  const double position = (t - params.start_s) * params.rate_hz;
  if (position < 0.0 || position > static_cast<double>(params.num_frames() - 1))
    return std::nan("");
  const auto i = static_cast<Eigen::Index>(std::floor(position));
  const auto j = std::min<Eigen::Index>(i + 1, params.values.rows() - 1);
  const double w = position - static_cast<double>(i);
  return (1.0 - w) * params.values(i, p) + w * params.values(j, p);
}

// The track's mean of each parameter over finite samples: its neutral posture.
std::array<double, kNumLabialParams> Means(const ParamTracks& params) {
  std::array<double, kNumLabialParams> means{};
  for (int p = 0; p < kNumLabialParams; ++p) {
    double sum = 0.0;
    int count = 0;
    for (Eigen::Index f = 0; f < params.values.rows(); ++f) {
      if (std::isfinite(params.values(f, p))) {
        sum += params.values(f, p);
        ++count;
      }
    }
    means[p] = count > 0 ? sum / count : 0.0;
  }
  return means;
}

cv::Point Px(double x, double y) {
  return {static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))};
}

// One face: front view (lips and chin) on the left, profile on the right. Values in mm: LA
// absolute, the others as deviations from the track's neutral posture.
void DrawFace(cv::Mat& canvas, int x0, const std::string& label, double la, double pr, double st,
              double ja, const LipAnimationOptions& options) {
  const double s = options.px_per_mm;
  const cv::Scalar skin(150, 185, 230);
  const cv::Scalar lip(80, 60, 190);
  const cv::Scalar dark(45, 25, 55);
  const cv::Scalar ink(40, 40, 40);
  const int w = options.face_width_px;
  const int h = options.height_px;
  cv::rectangle(canvas, cv::Rect(x0, 0, w, h), cv::Scalar(252, 252, 252), cv::FILLED);
  cv::putText(canvas, label, Px(x0 + 10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, ink, 1, cv::LINE_AA);

  // Front view.
  const double cx = x0 + w * 0.38;
  const double cy = h * 0.40;
  const double half_width = std::max(8.0, options.neutral_width_mm + st) / 2.0;
  const double opening = std::max(0.0, la);
  constexpr int kSteps = 48;
  std::vector<cv::Point> upper_inner, lower_inner, upper_outer, lower_outer;
  for (int k = 0; k <= kSteps; ++k) {
    const double u = -1.0 + 2.0 * k / kSteps;
    const double bulge = std::sqrt(std::max(0.0, 1.0 - u * u));
    const double x = cx + u * half_width * s;
    const double inner = 0.5 * opening * std::pow(bulge, 0.8);
    // Upper lip thinner, with the cupid's bow dip at the middle.
    const double upper = 7.0 * bulge * (1.0 - 0.22 * std::exp(-(u / 0.15) * (u / 0.15)));
    const double lower = 9.0 * bulge;
    upper_inner.push_back(Px(x, cy - inner * s));
    lower_inner.push_back(Px(x, cy + inner * s));
    upper_outer.push_back(Px(x, cy - (inner + upper) * s));
    lower_outer.push_back(Px(x, cy + (inner + lower) * s));
  }
  // Jaw line and chin follow the jaw opening.
  const double chin_y = cy + (0.5 * opening + 9.0 + 14.0 + ja) * s;
  cv::ellipse(canvas, Px(cx, cy),
              cv::Size(static_cast<int>((half_width + 10) * s), static_cast<int>(chin_y - cy)), 0,
              0, 180, skin, 3, cv::LINE_AA);
  cv::ellipse(canvas, Px(cx, chin_y - 4 * s),
              cv::Size(static_cast<int>(9 * s), static_cast<int>(3 * s)), 0, 20, 160, skin, 2,
              cv::LINE_AA);
  const auto polygon = [](const std::vector<cv::Point>& a, const std::vector<cv::Point>& b) {
    std::vector<cv::Point> out = a;
    out.insert(out.end(), b.rbegin(), b.rend());
    return out;
  };
  cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{polygon(upper_outer, upper_inner)}, lip,
               cv::LINE_AA);
  cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{polygon(lower_inner, lower_outer)}, lip,
               cv::LINE_AA);
  if (opening > 0.2) {
    cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{polygon(upper_inner, lower_inner)},
                 dark, cv::LINE_AA);
  } else {
    cv::polylines(canvas, upper_inner, false, dark, 2, cv::LINE_AA);
  }

  // Profile: nose, lips pushed forward by PR, chin lowered by JA.
  const double px = x0 + w * 0.80;
  const double forward = pr * s;
  std::vector<cv::Point> profile = {
      Px(px - 4 * s, cy - 34 * s),                               // below the eyes
      Px(px + 6 * s, cy - 20 * s),                               // nose tip
      Px(px + 1 * s, cy - 15 * s),                               // nose base
      Px(px + 2 * s + forward, cy - 0.5 * opening * s - 6 * s),  // upper lip
      Px(px + 3 * s + forward, cy - 0.5 * opening * s),
      Px(px + 2 * s + forward, cy + 0.5 * opening * s),  // lower lip
      Px(px + 2.5 * s + forward, cy + 0.5 * opening * s + 7 * s),
      Px(px - 2 * s, chin_y - 9 * s),  // chin groove
      Px(px + 1 * s, chin_y - 2 * s),  // chin
      Px(px - 8 * s, chin_y + 3 * s)};
  cv::polylines(canvas, profile, false, skin, 3, cv::LINE_AA);
  cv::line(canvas, profile[3], profile[4], lip, 4, cv::LINE_AA);
  cv::line(canvas, profile[5], profile[6], lip, 4, cv::LINE_AA);

  cv::putText(canvas,
              fmt::format("LA {:4.1f}  PR {:+4.1f}  ST {:+4.1f}  JA {:+4.1f}", la, pr, st, ja),
              Px(x0 + 10, h - 40), cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
}

}  // namespace

bool LipAnimationOptions::Check() const {
  return fps > 0.0 && fps <= 240.0 && face_width_px >= 120 && height_px >= 120 && px_per_mm > 0.0 &&
         neutral_width_mm > 0.0;
}

void WriteLipAnimation(const std::filesystem::path& path, const std::vector<AnimatedTrack>& tracks,
                       const std::vector<TimedLabel>& phones, const LipAnimationOptions& options,
                       const SpeechAudio* audio) {
  if (tracks.empty()) throw UsageError("lip animation: no tracks to draw");
  if (!options.Check()) throw UsageError("lip animation: invalid options");
  if (audio != nullptr && path.extension() != ".webm" && path.extension() != ".mkv") {
    throw UsageError(fmt::format("{}: a lip animation with sound is .webm or .mkv", path.string()));
  }
  double start = -1e300;
  double end = 1e300;
  for (const auto& track : tracks) {
    if (track.params.num_frames() < 2 || track.params.rate_hz <= 0.0) {
      throw UsageError("lip animation: track '" + track.label + "' has fewer than two frames");
    }
    start = std::max(start, track.params.start_s);
    end = std::min(end, track.params.time(track.params.num_frames() - 1));
  }
  if (end <= start) throw UsageError("lip animation: the tracks share no time span");

  std::vector<std::array<double, kNumLabialParams>> neutral;
  for (const auto& track : tracks) neutral.push_back(Means(track.params));

  AtomicFile out(path);
  // The container is chosen from the name: write to a temporary with the final extension.
  const std::filesystem::path temp = out.temp_path().string() + path.extension().string();
  const int width = options.face_width_px * static_cast<int>(tracks.size());
  struct RemoveOnExit {
    std::filesystem::path path;
    ~RemoveOnExit() {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
    }
  } remove_temp{temp};
  {
    cv::VideoWriter writer(temp.string(), cv::VideoWriter::fourcc('V', 'P', '8', '0'), options.fps,
                           cv::Size(width, options.height_px));
    if (!writer.isOpened()) throw DataError(path, "", "cannot open a VP8 video writer");
    cv::Mat canvas(options.height_px, width, CV_8UC3);
    const auto frames = static_cast<int>(std::floor((end - start) * options.fps)) + 1;
    for (int k = 0; k < frames; ++k) {
      const double t = start + k / options.fps;
      canvas.setTo(cv::Scalar(255, 255, 255));
      for (std::size_t i = 0; i < tracks.size(); ++i) {
        std::array<double, kNumLabialParams> v{};
        for (const LabialParam param : kAllLabialParams) {
          const int p = static_cast<int>(param);
          const double value = Sample(tracks[i].params, param, t);
          // LA is drawn absolute (0 is closure); the other modes as deviations from the mean.
          const double fallback = param == LabialParam::kLA ? neutral[i][p] : 0.0;
          v[p] = std::isfinite(value) ? (param == LabialParam::kLA ? value : value - neutral[i][p])
                                      : fallback;
        }
        DrawFace(canvas, static_cast<int>(i) * options.face_width_px, tracks[i].label, v[0], v[1],
                 v[2], v[3], options);
      }
      std::string phone;
      for (const auto& mark : phones) {
        if (t >= mark.start_s && t < mark.end_s) phone = mark.label;
      }
      cv::putText(canvas, fmt::format("t = {:.2f} s   /{}/", t, phone),
                  cv::Point(10, options.height_px - 12), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                  cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
      writer.write(canvas);
    }
    writer.release();
  }
  if (audio != nullptr) {
    // The sound track: the video stream copied, the audio encoded beside it.
    const std::filesystem::path with_audio =
        out.temp_path().string() + ".audio" + path.extension().string();
    RemoveOnExit remove_muxed{with_audio};
    MuxAudio(temp, *audio, -start, with_audio, path);
    std::filesystem::rename(with_audio, temp);
  }
  std::error_code ec;
  std::filesystem::rename(temp, out.temp_path(), ec);
  if (ec) throw DataError(path, "", "cannot move the written video: " + ec.message());
  out.Commit();
}

}  // namespace labial::pipeline
