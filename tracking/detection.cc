#include "tracking/detection.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/io/fingerprint.h"

namespace labial {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Fits I = a + b x + c y by least squares to the pixels on the frame of the box [x0,x1]x[y0,y1]
// (the blob's local background); returns false when too few pixels.
template <typename T>
bool FitBackgroundPlane(const cv::Mat& grey, int x0, int y0, int x1, int y1, double plane[3]) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  auto add = [&](int x, int y) {
    const Eigen::Vector3d a(1.0, x - cx, y - cy);
    ata += a * a.transpose();
    atb += a * static_cast<double>(grey.ptr<T>(y)[x]);
  };
  for (int x = x0; x <= x1; ++x) {
    add(x, y0);
    add(x, y1);
  }
  for (int y = y0 + 1; y < y1; ++y) {
    add(x0, y);
    add(x1, y);
  }
  const Eigen::Vector3d p = ata.ldlt().solve(atb);
  if (!p.allFinite()) return false;
  plane[0] = p[0] - p[1] * cx - p[2] * cy;
  plane[1] = p[1];
  plane[2] = p[2];
  return true;
}

template <typename T>
void MeasureBlobs(const cv::Mat& grey, const cv::Mat& labels, const cv::Mat& stats, int num_labels,
                  const DetectionOptions& options, double contrast_scale,
                  std::vector<MarkerDetection>* out) {
  const double min_area = kPi / 4.0 * options.min_diameter_px * options.min_diameter_px;
  const double max_area = kPi / 4.0 * options.max_diameter_px * options.max_diameter_px;
  const int max_side =
      static_cast<int>(std::ceil(options.max_diameter_px * options.max_elongation)) + 2;
  const double sign = options.bright_markers ? 1.0 : -1.0;
  constexpr int kBorder = 2;  // pixels around the blob: partly covered edges + background frame
  for (int label = 1; label < num_labels; ++label) {
    const int* s = stats.ptr<int>(label);
    const int area = s[cv::CC_STAT_AREA];
    if (area < min_area || area > max_area) continue;
    if (s[cv::CC_STAT_WIDTH] > max_side || s[cv::CC_STAT_HEIGHT] > max_side) continue;
    const int bx0 = s[cv::CC_STAT_LEFT], by0 = s[cv::CC_STAT_TOP];
    const int bx1 = bx0 + s[cv::CC_STAT_WIDTH] - 1, by1 = by0 + s[cv::CC_STAT_HEIGHT] - 1;
    if (bx0 - kBorder < 0 || by0 - kBorder < 0 || bx1 + kBorder >= grey.cols ||
        by1 + kBorder >= grey.rows) {
      continue;  // cut by the image border: its centre would be biased
    }
    // Local background: a plane through the frame kBorder pixels outside the blob's box.
    double plane[3];
    if (!FitBackgroundPlane<T>(grey, bx0 - kBorder, by0 - kBorder, bx1 + kBorder, by1 + kBorder,
                               plane)) {
      continue;
    }
    double w = 0, wx = 0, wy = 0, peak = 0;
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int y = by0 - 1; y <= by1 + 1; ++y) {
      const T* g = grey.ptr<T>(y);
      const int* l = labels.ptr<int>(y);
      for (int x = bx0 - 1; x <= bx1 + 1; ++x) {
        if (l[x] != label && l[x] != 0) continue;
        const double v = std::max(
            0.0, sign * (static_cast<double>(g[x]) - (plane[0] + plane[1] * x + plane[2] * y)));
        w += v;
        wx += v * x;
        wy += v * y;
        if (l[x] == label) {
          peak = std::max(peak, v);
          n += 1;
          sx += x;
          sy += y;
          sxx += static_cast<double>(x) * x;
          syy += static_cast<double>(y) * y;
          sxy += static_cast<double>(x) * y;
        }
      }
    }
    if (w <= 0 || n <= 0) continue;
    // Shape from the unweighted second moments (+1/12: the variance of one pixel).
    const double mx = sx / n, my = sy / n;
    const double cxx = sxx / n - mx * mx + 1.0 / 12.0;
    const double cyy = syy / n - my * my + 1.0 / 12.0;
    const double cxy = sxy / n - mx * my;
    const double tr = cxx + cyy;
    const double disc = std::sqrt(std::max(0.0, 0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy));
    const double l1 = 0.5 * tr + disc;
    const double l2 = std::max(1e-9, 0.5 * tr - disc);
    const double elongation = std::sqrt(l1 / l2);
    if (elongation > options.max_elongation) continue;
    const double ellipse_area = 4.0 * kPi * std::sqrt(l1 * l2);
    if (n / ellipse_area < options.min_fill) continue;
    MarkerDetection d;
    d.centre = Eigen::Vector2d(wx / w, wy / w);
    d.area_px = n;
    d.contrast = peak / contrast_scale;
    d.elongation = elongation;
    out->push_back(d);
  }
}

// 2x2 block means of an 8-bit grey image, rounded half up (what cv::resize INTER_AREA gives for
// an exact halving); an odd last column or row averages the pixels it has.
void HalveByMean(const cv::Mat& src, cv::Mat* dst) {
  const int w = (src.cols + 1) / 2, h = (src.rows + 1) / 2, pairs = src.cols / 2;
  dst->create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* a = src.ptr<std::uint8_t>(2 * y);
    const std::uint8_t* b = src.ptr<std::uint8_t>(std::min(2 * y + 1, src.rows - 1));
    std::uint8_t* d = dst->ptr<std::uint8_t>(y);
    for (int x = 0; x < pairs; ++x) {
      d[x] =
          static_cast<std::uint8_t>((a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1] + 2) >> 2);
    }
    if (w > pairs)
      d[w - 1] = static_cast<std::uint8_t>((a[src.cols - 1] + b[src.cols - 1] + 1) >> 1);
  }
}

// The candidate mask of an 8-bit grey image (255 where the pixel's contrast against the
// background reaches `threshold`, else 0), the background given at half resolution and brought
// to full resolution on the fly by bilinear interpolation with cv::resize's pixel-centre
// convention (each full pixel 3/4 from its half pixel, 1/4 from the next one, in x and in y;
// borders replicated): one pass instead of an upsampled image, a contrast image and a
// threshold. `blend` and `bytes` are scratch.
void MaskAgainstHalfBackground(const cv::Mat& grey, const cv::Mat& half_background, bool bright,
                               int threshold, std::vector<std::uint16_t>* blend,
                               std::vector<std::uint8_t>* bytes, cv::Mat* mask) {
  const int cols = grey.cols, hw = half_background.cols, hh = half_background.rows;
  mask->create(grey.size(), CV_8UC1);
  if (threshold > 255) {  // no 8-bit contrast reaches it
    mask->setTo(0);
    return;
  }
  // Per full row: the vertical blend (x4) of its two half rows, padded by one on each side; the
  // horizontal blend (x16) of even and odd pixels; interleaved into the background row. Narrow
  // types throughout, so that the compiler's vector loops work on 8 or 16 pixels at a time.
  const std::size_t n = static_cast<std::size_t>(hw) + 2;
  blend->resize(n);
  bytes->resize(4 * n);
  std::uint16_t* v = blend->data() + 1;
  std::uint8_t* even = bytes->data();
  std::uint8_t* odd = even + n;
  std::uint8_t* bg = odd + n;
  const std::uint8_t t = static_cast<std::uint8_t>(std::max(threshold, 1));
  for (int y = 0; y < grey.rows; ++y) {
    const int i = y / 2;
    const int other = y % 2 == 0 ? std::max(i - 1, 0) : std::min(i + 1, hh - 1);
    const std::uint8_t* near = half_background.ptr<std::uint8_t>(i);
    const std::uint8_t* far = half_background.ptr<std::uint8_t>(other);
    for (int j = 0; j < hw; ++j) v[j] = static_cast<std::uint16_t>(3 * near[j] + far[j]);
    v[-1] = v[0];
    v[hw] = v[hw - 1];
    for (int j = 0; j < hw; ++j) {
      even[j] = static_cast<std::uint8_t>((3 * v[j] + v[j - 1] + 8) >> 4);
      odd[j] = static_cast<std::uint8_t>((3 * v[j] + v[j + 1] + 8) >> 4);
    }
    for (int j = 0; j < hw; ++j) {
      bg[2 * j] = even[j];
      bg[2 * j + 1] = odd[j];
    }
    const std::uint8_t* g = grey.ptr<std::uint8_t>(y);
    std::uint8_t* m = mask->ptr<std::uint8_t>(y);
    // Contrast saturated at 0, as cv::subtract gives it.
    if (bright) {
      for (int x = 0; x < cols; ++x) {
        const std::uint8_t c = static_cast<std::uint8_t>(g[x] - std::min(g[x], bg[x]));
        m[x] = c >= t ? 255 : 0;
      }
    } else {
      for (int x = 0; x < cols; ++x) {
        const std::uint8_t c = static_cast<std::uint8_t>(bg[x] - std::min(bg[x], g[x]));
        m[x] = c >= t ? 255 : 0;
      }
    }
  }
}

}  // namespace

bool DetectionOptions::Check() const {
  return min_diameter_px > 0 && max_diameter_px >= min_diameter_px && min_contrast > 0 &&
         max_elongation >= 1.0 && min_fill >= 0.0 && min_fill <= 1.0 && background_window_px >= 0 &&
         (background_window_px == 0 || background_window_px > max_diameter_px);
}

std::map<std::string, std::string> DetectionOptions::ToMap() const {
  return {{"bright_markers", OptionValue(bright_markers)},
          {"min_diameter_px", OptionValue(min_diameter_px)},
          {"max_diameter_px", OptionValue(max_diameter_px)},
          {"min_contrast", OptionValue(min_contrast)},
          {"max_elongation", OptionValue(max_elongation)},
          {"min_fill", OptionValue(min_fill)},
          {"background_window_px", OptionValue(background_window_px)}};
}

int DetectionOptions::BackgroundWindow() const {
  int window = background_window_px > 0 ? background_window_px
                                        : static_cast<int>(std::ceil(max_diameter_px)) + 4;
  if (window % 2 == 0) ++window;
  return window;
}

MarkerDetector::MarkerDetector(const DetectionOptions& options) : options_(options) {
  if (!options_.Check()) throw std::invalid_argument("MarkerDetector: invalid DetectionOptions");
  const int window = options_.BackgroundWindow();
  kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(window, window));
  // Half resolution: a window covering the same area plus one pixel of interpolation margin.
  const int half = (window / 2 + 1) | 1;
  if (options_.min_diameter_px >= 2.0) {
    half_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(half, half));
  }
}

std::vector<MarkerDetection> MarkerDetector::Detect(const cv::Mat& image) {
  std::vector<MarkerDetection> out;
  if (image.empty()) return out;
  const cv::Mat* grey = &image;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
    grey = &grey_;
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey_, cv::COLOR_BGRA2GRAY);
    grey = &grey_;
  }
  const int depth = grey->depth();
  if (depth != CV_8U && depth != CV_16U) {
    grey->convertTo(grey_, CV_8U);
    grey = &grey_;
  }
  const double scale = grey->depth() == CV_16U ? 257.0 : 1.0;
  // Background: closing removes dark spots smaller than the window, opening bright ones. It only
  // decides which pixels are marker candidates (centres are measured against a plane fitted
  // around each blob in the full image), so it is computed at half resolution, on 2x2 means,
  // with a half window, and brought back by bilinear interpolation: a quarter of the pixels.
  const int op = options_.bright_markers ? cv::MORPH_OPEN : cv::MORPH_CLOSE;
  const bool half = !half_kernel_.empty() && grey->cols >= 4 * half_kernel_.cols &&
                    grey->rows >= 4 * half_kernel_.rows;
  if (half && grey->depth() == CV_8U) {
    // 8-bit (the usual video): halving, interpolation, contrast and threshold in two passes of
    // our own over the full image. Contrast >= the smallest integer above min_contrast - 1e-9,
    // as cv::threshold decides it on 8-bit contrast.
    HalveByMean(*grey, &small_);
    cv::morphologyEx(small_, small_background_, op, half_kernel_);
    const int threshold = static_cast<int>(std::floor(options_.min_contrast - 1e-9)) + 1;
    MaskAgainstHalfBackground(*grey, small_background_, options_.bright_markers, threshold, &blend_,
                              &rows_, &mask_);
  } else {
    if (half) {
      cv::resize(*grey, small_, cv::Size((grey->cols + 1) / 2, (grey->rows + 1) / 2), 0, 0,
                 cv::INTER_AREA);
      cv::morphologyEx(small_, small_background_, op, half_kernel_);
      cv::resize(small_background_, background_, grey->size(), 0, 0, cv::INTER_LINEAR);
    } else {
      cv::morphologyEx(*grey, background_, op, kernel_);
    }
    if (options_.bright_markers) {
      cv::subtract(*grey, background_, contrast_);
    } else {
      cv::subtract(background_, *grey, contrast_);
    }
    cv::threshold(contrast_, mask_, options_.min_contrast * scale - 1e-9, 255, cv::THRESH_BINARY);
    if (mask_.depth() != CV_8U) mask_.convertTo(mask_, CV_8U);
  }
  const int num = components_.Label(mask_);
  if (grey->depth() == CV_8U) {
    MeasureBlobs<unsigned char>(*grey, components_.labels(), components_.stats(), num, options_,
                                scale, &out);
  } else {
    MeasureBlobs<unsigned short>(*grey, components_.labels(), components_.stats(), num, options_,
                                 scale, &out);
  }
  std::sort(out.begin(), out.end(), [](const MarkerDetection& a, const MarkerDetection& b) {
    return a.centre.y() != b.centre.y() ? a.centre.y() < b.centre.y() : a.centre.x() < b.centre.x();
  });
  return out;
}

int SparseComponents::Label(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  const int rows = mask.rows, cols = mask.cols;
  // Clear the previous frame's labels (only its runs were written).
  if (labels_.rows != rows || labels_.cols != cols || labels_.type() != CV_32S) {
    labels_ = cv::Mat::zeros(rows, cols, CV_32S);
  } else {
    for (const Run& r : runs_)
      std::fill(labels_.ptr<int>(r.y) + r.x0, labels_.ptr<int>(r.y) + r.x1 + 1, 0);
  }
  runs_.clear();
  row_begin_.assign(static_cast<std::size_t>(rows) + 1, 0);
  // Runs, skipping empty stretches eight bytes at a time.
  for (int y = 0; y < rows; ++y) {
    row_begin_[y] = static_cast<int>(runs_.size());
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    int x = 0;
    while (x < cols) {
      if (x + 8 <= cols) {
        std::uint64_t word;
        std::memcpy(&word, m + x, sizeof(word));
        if (word == 0) {
          x += 8;
          continue;
        }
      }
      if (m[x] == 0) {
        ++x;
        continue;
      }
      const int x0 = x;
      while (x < cols && m[x] != 0) ++x;
      runs_.push_back({y, x0, x - 1, static_cast<int>(runs_.size())});
    }
  }
  row_begin_[rows] = static_cast<int>(runs_.size());
  const auto find = [this](int r) {
    while (runs_[r].parent != r) {
      runs_[r].parent = runs_[runs_[r].parent].parent;  // path halving
      r = runs_[r].parent;
    }
    return r;
  };
  // Union with the runs of the row above that touch (8-connectivity: overlapping or diagonal).
  for (int y = 1; y < rows; ++y) {
    int a = row_begin_[y - 1];
    const int a_end = row_begin_[y];
    for (int b = row_begin_[y]; b < row_begin_[y + 1]; ++b) {
      while (a < a_end && runs_[a].x1 < runs_[b].x0 - 1) ++a;
      for (int k = a; k < a_end && runs_[k].x0 <= runs_[b].x1 + 1; ++k) {
        const int ra = find(k), rb = find(b);
        if (ra != rb) runs_[std::max(ra, rb)].parent = std::min(ra, rb);
      }
    }
  }
  // Labels in raster order of each component's first run; stats as OpenCV gives them.
  label_of_.assign(runs_.size(), 0);
  int num = 1;
  std::vector<int>& box = box_;
  box.assign(5, 0);
  for (int r = 0; r < static_cast<int>(runs_.size()); ++r) {
    const int root = find(r);
    if (label_of_[root] == 0) {
      label_of_[root] = num++;
      box.insert(box.end(), {runs_[r].x0, runs_[r].y, runs_[r].x1, runs_[r].y, 0});
    }
    const int label = label_of_[root];
    int* b = &box[static_cast<std::size_t>(label) * 5];
    const Run& run = runs_[r];
    b[0] = std::min(b[0], run.x0);
    b[2] = std::max(b[2], run.x1);
    b[3] = std::max(b[3], run.y);
    b[4] += run.x1 - run.x0 + 1;
    std::fill(labels_.ptr<int>(run.y) + run.x0, labels_.ptr<int>(run.y) + run.x1 + 1, label);
  }
  stats_.create(num, cv::CC_STAT_MAX, CV_32S);
  int* s0 = stats_.ptr<int>(0);
  s0[cv::CC_STAT_LEFT] = 0;
  s0[cv::CC_STAT_TOP] = 0;
  s0[cv::CC_STAT_WIDTH] = cols;
  s0[cv::CC_STAT_HEIGHT] = rows;
  s0[cv::CC_STAT_AREA] = rows * cols;
  for (int label = 1; label < num; ++label) {
    const int* b = &box[static_cast<std::size_t>(label) * 5];
    int* st = stats_.ptr<int>(label);
    st[cv::CC_STAT_LEFT] = b[0];
    st[cv::CC_STAT_TOP] = b[1];
    st[cv::CC_STAT_WIDTH] = b[2] - b[0] + 1;
    st[cv::CC_STAT_HEIGHT] = b[3] - b[1] + 1;
    st[cv::CC_STAT_AREA] = b[4];
    s0[cv::CC_STAT_AREA] -= b[4];
  }
  return num;
}

std::vector<MarkerDetection> DetectMarkers(const cv::Mat& image, const DetectionOptions& options) {
  MarkerDetector detector(options);
  return detector.Detect(image);
}

}  // namespace labial
