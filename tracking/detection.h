#ifndef LABIAL_TRACKING_DETECTION_H_
#define LABIAL_TRACKING_DETECTION_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace labial {

// Options of the 2D marker detector. The manifest carries the size and contrast of a speaker's
// painted markers; the command line copies them here.
struct DetectionOptions {
  // Dark markers (painted on skin) or bright ones (retro-reflective, LEDs).
  bool bright_markers = false;
  // Smallest and largest marker diameter in pixels (of the equivalent disc of the blob's area).
  double min_diameter_px = 2.0;
  double max_diameter_px = 25.0;
  // Minimum contrast of a marker against its local background, in grey levels (0..255 for 8-bit
  // images; scaled for 16-bit ones). Pixels this much darker (brighter) than the background belong
  // to a marker candidate.
  double min_contrast = 25.0;
  // Shape rejection: the ratio of the blob's principal axes (second moments), >= 1. A disc is 1; a
  // marker seen at a grazing angle of 60 degrees is 2.
  double max_elongation = 3.0;
  // Minimum share of the fitted ellipse filled by the blob's pixels (rejects rings, crosses, hair).
  double min_fill = 0.5;
  // Side of the square window of the local background estimate (morphological closing for dark
  // markers, opening for bright ones), in pixels; 0 chooses max_diameter_px + 4, rounded up odd.
  int background_window_px = 0;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
  // The background window actually used (odd, > max_diameter_px).
  int BackgroundWindow() const;
};

// One detected marker in one image.
struct MarkerDetection {
  Eigen::Vector2d centre;   // sub-pixel, intensity-weighted, in pixels (x right, y down; pixel
                            // centres at integer coordinates, as OpenCV)
  double area_px = 0.0;     // pixels above the contrast threshold
  double contrast = 0.0;    // peak contrast against the local background (grey levels)
  double elongation = 1.0;  // ratio of principal axes
};

// Detects painted markers in an 8-bit or 16-bit, 1- or 3-channel image (3-channel is converted to
// grey). Removes the background (black-hat / top-hat transform), thresholds at min_contrast, keeps
// connected blobs whose size and shape pass the options, and returns each one's centre weighted by
// its contrast over the blob and a one-pixel border. Sorted by y then x. Thread-safe.
std::vector<MarkerDetection> DetectMarkers(const cv::Mat& image, const DetectionOptions& options);

// 8-connected components of a binary 8-bit mask whose non-zero pixels are a small share of it
// (marker candidates), from its horizontal runs: the same components, stats and labelling as
// cv::connectedComponentsWithStats (labels numbered in raster order of each component's first
// pixel; the background's row: its area, the whole image as its box), several times faster on
// such masks. Reuses its buffers between calls; after Label(),
// labels() holds each component's label on its pixels and 0 elsewhere.
class SparseComponents {
 public:
  // Returns the number of labels, the background 0 included.
  int Label(const cv::Mat& mask);
  const cv::Mat& labels() const { return labels_; }  // CV_32S
  const cv::Mat& stats() const { return stats_; }    // rows of cv::CC_STAT_*, CV_32S

 private:
  struct Run {
    int y, x0, x1, parent;  // pixels [x0, x1] of row y; parent: union-find over runs
  };
  cv::Mat labels_, stats_;
  std::vector<Run> runs_;       // the last mask's runs, row-major; only they are set in labels_
  std::vector<int> row_begin_;  // first run of each row (rows + 1 entries)
  std::vector<int> label_of_;   // per root run: its label
  std::vector<int> box_;        // per label: left, top, right, bottom, area
};

// Same, reusing caller-owned scratch images between calls (for a per-camera loop at 120 Hz).
class MarkerDetector {
 public:
  explicit MarkerDetector(const DetectionOptions& options);
  std::vector<MarkerDetection> Detect(const cv::Mat& image);
  const DetectionOptions& options() const { return options_; }

 private:
  DetectionOptions options_;
  cv::Mat kernel_, half_kernel_;  // half_kernel_ empty: markers too small for half resolution
  cv::Mat grey_, small_, small_background_, background_, contrast_, mask_;
  std::vector<std::uint16_t> blend_;  // scratch rows of the 8-bit mask pass
  std::vector<std::uint8_t> rows_;
  SparseComponents components_;
};

}  // namespace labial

#endif  // LABIAL_TRACKING_DETECTION_H_
