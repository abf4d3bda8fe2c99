#include "tracking/capture_pipeline.h"

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace labial::tracking {
namespace {

// A resumed capture recomputes an item when its options' fingerprint changed: every option that
// changes the tracks must change the fingerprint.
TEST(CaptureOptions, FingerprintChangesWithEachTrackingOption) {
  const std::string reference = CaptureOptions().Fingerprint();
  const std::vector<std::pair<std::string, std::function<void(CaptureOptions&)>>> changes = {
      {"detection.min_contrast", [](CaptureOptions& o) { o.detection.min_contrast += 1; }},
      {"correspondence.max_epipolar_px",
       [](CaptureOptions& o) { o.correspondence.max_epipolar_px += 0.5; }},
      {"tracker.gate_mm", [](CaptureOptions& o) { o.tracker.gate_mm += 1; }},
      {"reidentification.enabled",
       [](CaptureOptions& o) { o.tracker.reidentification.enabled = false; }},
      {"reidentification.rigid_spread_mm",
       [](CaptureOptions& o) { o.tracker.reidentification.rigid_spread_mm += 1; }},
      {"reidentification.min_pair_frames",
       [](CaptureOptions& o) { o.tracker.reidentification.min_pair_frames += 1; }},
      {"reidentification.min_tolerance_mm",
       [](CaptureOptions& o) { o.tracker.reidentification.min_tolerance_mm += 1; }},
      {"reidentification.tolerance_factor",
       [](CaptureOptions& o) { o.tracker.reidentification.tolerance_factor += 1; }},
      {"reidentification.min_checks",
       [](CaptureOptions& o) { o.tracker.reidentification.min_checks += 1; }},
      {"reidentification.min_pass_share",
       [](CaptureOptions& o) { o.tracker.reidentification.min_pass_share -= 0.1; }},
      {"reidentification.min_partners",
       [](CaptureOptions& o) { o.tracker.reidentification.min_partners += 1; }},
      {"reidentification.min_tracklet_frames",
       [](CaptureOptions& o) { o.tracker.reidentification.min_tracklet_frames += 1; }},
      {"head_motion.iterations", [](CaptureOptions& o) { o.head_motion.iterations += 1; }},
      {"remove_head_motion", [](CaptureOptions& o) { o.remove_head_motion = false; }},
      {"max_frames", [](CaptureOptions& o) { o.max_frames = 10; }},
  };
  for (const auto& [name, change] : changes) {
    CaptureOptions options;
    change(options);
    EXPECT_NE(options.Fingerprint(), reference) << name;
  }
  // Results do not depend on where detection runs: not part of the fingerprint.
  CaptureOptions serial;
  serial.parallel_detection = false;
  EXPECT_EQ(serial.Fingerprint(), reference);
}

}  // namespace
}  // namespace labial::tracking
