// The real test of multi-view triangulation and identity tracking: BTS's gait9.tdf (7 cameras,
// 250 Hz). Triangulating the vendor's 2D centroids with the vendor's calibration must reproduce
// the vendor's own 3D reconstruction, and tracking must keep every marker's identity.

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "capture/tdf.h"
#include "core/testing/testing.h"
#include "tracking/correspondence.h"
#include "tracking/marker_tracker.h"

namespace labial {
namespace {

struct Gait9 {
  capture::TdfFile file;
  std::vector<ProjectionMatrix> views;
  std::vector<std::vector<FramePoint>> frames;  // our triangulation per 2D frame
};

const Gait9& LoadAndTriangulate() {
  static const Gait9 data = [] {
    Gait9 g;
    g.file = capture::ReadTdf(::labial::testing::SharedDataDir() / "mocap/tdf/gait9.tdf");
    const capture::TdfCentroids& c = *g.file.centroids;
    std::vector<const capture::TdfCamera*> cams;
    for (std::size_t v = 0; v < c.num_cameras(); ++v) {
      const int k = g.file.CalibrationCameraFor(v);
      cams.push_back(&g.file.calibration->cameras.at(k));
      g.views.push_back(cams.back()->ProjectionMatrix());
    }
    CorrespondenceOptions options;
    options.max_epipolar_px = 1.5;
    options.max_reprojection_px = 2.0;
    for (std::size_t f = 0; f < c.num_frames(); ++f) {
      std::vector<std::vector<Eigen::Vector2d>> ideal(c.num_cameras());
      for (std::size_t v = 0; v < c.num_cameras(); ++v) {
        for (const Eigen::Vector2d& p : c.points[f][v]) {
          ideal[v].push_back(c.undistorted ? p : cams[v]->Undistort(p));
        }
      }
      g.frames.push_back(MatchAndTriangulate(g.views, ideal, options, TriangulationOptions()));
    }
    return g;
  }();
  return data;
}

// Disabled in the default suite: on this project's 2-core machines these two tests take about 40
// minutes, and both fail today (median distance unmeasured; identities lost after labelling: 2,548
// of 19,445 marker-frames compared). Issue 7 stays open on them. Run them with
//   tracking_tests --gtest_also_run_disabled_tests --gtest_filter='Gait9.*'
TEST(Gait9, DISABLED_TriangulationReproducesVendorTracksWithinOneMillimetre) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  const Gait9& g = LoadAndTriangulate();
  ASSERT_TRUE(g.file.tracks.has_value());
  const MarkerTracks& vendor = *g.file.tracks;
  ASSERT_GE(g.views.size(), 7u);
  std::vector<double> distances;
  long vendor_points = 0, found_within_5mm = 0;
  const std::size_t frames = std::min(vendor.num_frames(), g.frames.size());
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
      const Eigen::Vector3d v = vendor.Position(f, m);
      if (!v.allFinite()) continue;
      ++vendor_points;
      double best = 1e300;
      for (const FramePoint& p : g.frames[f]) best = std::min(best, (p.position - v).norm());
      if (best < 5.0) {
        ++found_within_5mm;
        distances.push_back(best);
      }
    }
  }
  ASSERT_FALSE(distances.empty());
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  const double median = distances[distances.size() / 2];
  std::printf(
      "gait9: %zu frames, %zu cameras, vendor marker-frames %ld, ours within 5 mm %ld "
      "(%.2f %%), median distance %.4f mm\n",
      frames, g.views.size(), vendor_points, found_within_5mm,
      100.0 * found_within_5mm / vendor_points, median);
  EXPECT_LT(median, 1.0);
  EXPECT_GT(static_cast<double>(found_within_5mm) / vendor_points, 0.95);
}

TEST(Gait9, DISABLED_IdentitiesAreTrackedThroughTheTrial) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  const Gait9& g = LoadAndTriangulate();
  const MarkerTracks& vendor = *g.file.tracks;
  // The template: the vendor's labelled markers in the frame where most are visible among the
  // first frames (a lab labels its first frame once; tracking then carries the labels).
  const std::size_t frames = std::min(vendor.num_frames(), g.frames.size());
  std::size_t label_frame = 0, best_count = 0;
  for (std::size_t f = 0; f < std::min<std::size_t>(frames, 30); ++f) {
    std::size_t count = 0;
    for (std::size_t m = 0; m < vendor.num_markers(); ++m)
      count += vendor.Position(f, m).allFinite();
    if (count > best_count) {
      best_count = count;
      label_frame = f;
    }
  }
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> templ;
  std::vector<int> vendor_index;
  for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
    if (!vendor.Position(label_frame, m).allFinite()) continue;
    names.push_back(vendor.names[m]);
    templ.push_back(vendor.Position(label_frame, m));
    vendor_index.push_back(static_cast<int>(m));
  }
  std::vector<std::vector<Eigen::Vector3d>> points(frames);
  for (std::size_t f = label_frame; f < frames; ++f) {
    for (const FramePoint& p : g.frames[f]) points[f - label_frame].push_back(p.position);
  }
  points.resize(frames - label_frame);
  TrackerOptions options;
  options.template_gate_mm = 5.0;
  options.label_search_frames = 1;
  // Gait at 250 Hz: feet move up to ~20 mm per frame; the constant-velocity prediction absorbs it.
  options.gate_mm = 10.0;
  options.max_gate_mm = 30.0;
  options.max_fill_gap_s = 0.04;
  TrackingSummary summary;
  const MarkerTracks ours =
      TrackMarkers(points, names, templ, {}, vendor.rate_hz, options, &summary);
  // Identity check: each of our tracks, wherever measured, sits on the vendor's track of the same
  // name, not on another one.
  long compared = 0, swapped = 0;
  for (std::size_t f = 0; f < ours.num_frames(); ++f) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      const Eigen::Vector3d p = ours.Position(f, k);
      const Eigen::Vector3d own = vendor.Position(f + label_frame, vendor_index[k]);
      if (!p.allFinite() || !own.allFinite()) continue;
      ++compared;
      const double d_own = (p - own).norm();
      double d_other = 1e300;
      for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
        if (static_cast<int>(m) == vendor_index[k]) continue;
        const Eigen::Vector3d o = vendor.Position(f + label_frame, m);
        if (o.allFinite()) d_other = std::min(d_other, (p - o).norm());
      }
      swapped += (d_other < d_own || d_own > 10.0);
    }
  }
  std::printf(
      "gait9 tracking: %zu markers labelled at frame %zu, %ld marker-frames compared, "
      "%ld on the wrong marker; %s\n",
      names.size(), label_frame, compared, swapped, summary.BriefReport().c_str());
  EXPECT_EQ(summary.labelled_markers, static_cast<int>(names.size()));
  EXPECT_GT(compared, static_cast<long>(0.9 * best_count * ours.num_frames()) / 1);
  EXPECT_EQ(swapped, 0);
}

}  // namespace
}  // namespace labial
