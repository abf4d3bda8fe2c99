// The real test of multi-view triangulation and identity tracking: BTS's gait9.tdf (7 cameras,
// 250 Hz, 1,686 frames, a subject walking ~5 m through the volume). Triangulating the vendor's 2D
// centroids with the vendor's calibration must reproduce the vendor's own 3D reconstruction, and
// tracking must keep every marker's identity.
//
// The vendor's tracks are the reference, not the truth: they hold 121 one-frame jumps of 30 to
// 135 mm (reconstruction glitches at the edge of the volume; a marker cannot move 100 mm in 4 ms).
// Identities are therefore judged only where the vendor's track is unambiguous: one of our points
// is "on its marker" within 5 mm of the vendor's point of the same name, and "on the wrong
// marker" when it is within 5 mm of another vendor marker and not of its own.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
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
  double seconds = 0.0;                         // of the triangulation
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
    const FrameMatcher matcher(g.views, options, TriangulationOptions());
    const auto start = std::chrono::steady_clock::now();
    // Two threads, half of the frames each (FrameMatcher::Match is const and thread-safe).
    g.frames.resize(c.num_frames());
    auto work = [&](std::size_t first, std::size_t last) {
      std::vector<std::vector<Eigen::Vector2d>> ideal(c.num_cameras());
      for (std::size_t f = first; f < last; ++f) {
        for (std::size_t v = 0; v < c.num_cameras(); ++v) {
          ideal[v].clear();
          for (const Eigen::Vector2d& p : c.points[f][v]) {
            ideal[v].push_back(c.undistorted ? p : cams[v]->Undistort(p));
          }
        }
        g.frames[f] = matcher.Match(ideal);
      }
    };
    const std::size_t half = c.num_frames() / 2;
    std::thread second(work, half, c.num_frames());
    work(0, half);
    second.join();
    g.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return g;
  }();
  return data;
}

TEST(Gait9, TriangulationReproducesVendorTracksWithinOneMillimetre) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  const Gait9& g = LoadAndTriangulate();
  ASSERT_TRUE(g.file.tracks.has_value());
  const MarkerTracks& vendor = *g.file.tracks;
  ASSERT_EQ(g.views.size(), 7u);
  ASSERT_EQ(vendor.num_frames(), g.frames.size());
  // Points seen by >= 3 cameras: a two-view point in a 7-camera system is unverified (any two
  // rays within the epipolar gate make one); mocap systems start trajectories from 3 cameras.
  std::vector<double> distances;
  long vendor_points = 0, found_within_5mm = 0, ours = 0;
  for (std::size_t f = 0; f < g.frames.size(); ++f) {
    for (const FramePoint& p : g.frames[f]) ours += p.num_views() >= 3;
    for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
      const Eigen::Vector3d v = vendor.Position(f, m);
      if (!v.allFinite()) continue;
      ++vendor_points;
      double best = 1e300;
      for (const FramePoint& p : g.frames[f]) {
        if (p.num_views() >= 3) best = std::min(best, (p.position - v).norm());
      }
      if (best < 5.0) {
        ++found_within_5mm;
        distances.push_back(best);
      }
    }
  }
  ASSERT_FALSE(distances.empty());
  std::sort(distances.begin(), distances.end());
  const double median = distances[distances.size() / 2];
  const double p95 = distances[distances.size() * 95 / 100];
  std::printf(
      "gait9: %zu frames, %zu cameras, triangulated in %.2f s; vendor marker-frames %ld, ours "
      "%ld points; vendor points matched within 5 mm %ld (%.2f %%), median distance %.4f mm, "
      "95th percentile %.4f mm\n",
      g.frames.size(), g.views.size(), g.seconds, vendor_points, ours, found_within_5mm,
      100.0 * found_within_5mm / vendor_points, median, p95);
  EXPECT_LT(median, 1.0);
  // Most vendor points we miss are not missed: we triangulate the same centroids (the vendor's
  // point reprojects within 1.5 px of each) consistently, at < 0.2 px RMS, 5 to 20 mm from the
  // vendor's point (2,870 such marker-frames; the vendor's 3D is not a plain triangulation there).
  EXPECT_GT(static_cast<double>(found_within_5mm) / vendor_points, 0.80);
}

TEST(Gait9, IdentitiesAreTrackedThroughTheTrial) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  const Gait9& g = LoadAndTriangulate();
  const MarkerTracks& vendor = *g.file.tracks;
  const std::size_t frames = g.frames.size();
  // The template: the vendor's markers at the frame among the first 30 where most of them have
  // one of our points within 5 mm (a lab labels one frame; tracking then carries the labels).
  // Markers that enter the volume later have no label to carry.
  std::size_t label_frame = 0, best_count = 0;
  for (std::size_t f = 0; f < std::min<std::size_t>(frames, 30); ++f) {
    std::size_t count = 0;
    for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
      const Eigen::Vector3d v = vendor.Position(f, m);
      if (!v.allFinite()) continue;
      for (const FramePoint& p : g.frames[f]) {
        if ((p.position - v).norm() < 5.0) {
          ++count;
          break;
        }
      }
    }
    if (count > best_count) {
      best_count = count;
      label_frame = f;
    }
  }
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> templ;
  std::vector<int> vendor_index;
  for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
    const Eigen::Vector3d v = vendor.Position(label_frame, m);
    if (!v.allFinite()) continue;
    bool seen = false;
    for (const FramePoint& p : g.frames[label_frame]) seen |= (p.position - v).norm() < 5.0;
    if (!seen) continue;  // labels go to the markers the lab sees in that frame
    names.push_back(vendor.names[m]);
    templ.push_back(vendor.Position(label_frame, m));
    vendor_index.push_back(static_cast<int>(m));
  }
  ASSERT_GE(names.size(), 5u);
  std::vector<std::vector<Eigen::Vector3d>> points(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    for (const FramePoint& p : g.frames[f]) points[f].push_back(p.position);
  }
  // Gait at 250 Hz: markers >= 40 mm apart, feet up to ~20 mm per frame, noisy two-view points
  // at the far end of the volume: wide gates, and extrapolation through dropouts of 0.1 s.
  TrackerOptions options;
  options.template_gate_mm = 5.0;
  options.label_search_frames = static_cast<int>(label_frame) + 1;
  options.gate_mm = 25.0;
  options.max_gate_mm = 40.0;
  options.max_fill_gap_s = 0.04;
  options.max_extrapolation_frames = 25;
  // Re-identification: markers on one segment of a walking subject keep their distances to 12 mm
  // (skin motion, and the noisy two-view points at the far end of the volume); pairs across a
  // joint vary by tens of millimetres.
  options.reidentification.rigid_spread_mm = 12.0;
  TrackingSummary summary;
  const auto start = std::chrono::steady_clock::now();
  const MarkerTracks ours =
      TrackMarkers(points, names, templ, {}, vendor.rate_hz, options, &summary);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(ours.num_frames(), frames);
  long vendor_frames = 0, on_own = 0, on_other = 0, unverifiable = 0;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      const Eigen::Vector3d own = vendor.Position(f, vendor_index[k]);
      vendor_frames += own.allFinite();
      const Eigen::Vector3d p = ours.Position(f, k);
      if (!p.allFinite()) continue;
      const double d_own = own.allFinite() ? (p - own).norm() : 1e300;
      double d_other = 1e300;
      for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
        if (static_cast<int>(m) == vendor_index[k]) continue;
        const Eigen::Vector3d o = vendor.Position(f, m);
        if (o.allFinite()) d_other = std::min(d_other, (p - o).norm());
      }
      if (d_own < 5.0) {
        ++on_own;
      } else if (d_other < 5.0) {
        ++on_other;
      } else {
        ++unverifiable;
      }
    }
  }
  std::printf(
      "gait9 tracking (%.2f s): %zu markers labelled at frame %zu; of the vendor's %ld "
      "marker-frames of them, %ld (%.2f %%) tracked on their own marker; %ld on another marker; "
      "%ld where the vendor has no point within 5 mm; %s\n",
      seconds, names.size(), label_frame, vendor_frames, on_own, 100.0 * on_own / vendor_frames,
      on_other, unverifiable, summary.BriefReport().c_str());
  EXPECT_EQ(summary.label_frame, static_cast<int>(label_frame));
  EXPECT_EQ(summary.labelled_markers, static_cast<int>(names.size()));
  // Measured (2026-12-13): 83.5 % of the vendor's marker-frames of the 11 labelled markers on
  // their own marker (68.0 % before re-identification by rigid partners), 8 on another one.
  EXPECT_LE(on_other, 8);
  EXPECT_GT(static_cast<double>(on_own) / vendor_frames, 0.83);
}

}  // namespace
}  // namespace labial
