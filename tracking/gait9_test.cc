// The real test of multi-view triangulation and identity tracking: BTS's gait9.tdf (7 cameras,
// 250 Hz, 1,686 frames, a subject walking ~5 m through the volume). Triangulating the vendor's 2D
// centroids with the vendor's calibration must reproduce the vendor's own 3D reconstruction, and
// tracking must keep every marker's identity.
//
// The vendor's tracks are the reference, not the truth: they hold 121 one-frame jumps of 30 to
// 135 mm (reconstruction glitches at the edge of the volume, and the vendor's own identity
// changes; a marker cannot move 100 mm in 4 ms). Identities are therefore judged against the
// vendor's physical markers (VendorPhysicalMarkers below: its tracks cut at such jumps and
// re-joined where one continues another, whatever its name): one of our points is "on its
// marker" within 5 mm of the vendor's point of that physical marker, and "on the wrong marker"
// when it is within 5 mm of another one and not of its own. The vendor's names are reported too.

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

// The vendor's tracks as physical markers. Where a vendor track moves more than 30 mm in a frame
// (7.5 m/s at 250 Hz; a foot in swing stays under 5 m/s) it has jumped to another marker or to a
// reconstruction glitch, so tracks are cut there into fragments; fragments of fewer than 5 frames
// are glitches. A fragment that starts within 10 frames of the end of another, near where that one
// ended (30 mm per frame of the gap, plus 20 mm for the vendor's own noise at a jump; nearest
// first), continues it: the same physical marker, whatever name the vendor gives it. In gait9 the
// vendor moves the name Mk29 to another marker at frame 29 and calls the first one l met from frame
// 31; it swaps l mall and l met at frames 1347-1349 and back at 1505; and at frame 1589 its r met
// jumps 150 mm to another marker. A fragment that begins with a jump of its track and continues no
// other fragment is the vendor's own re-identification: it names a marker without showing which
// one it is ("disputed"; the vendor's l mall jumps at frames 1552 and 1570 onto such a fragment).
struct PhysicalMarkers {
  std::vector<std::vector<int>> of;  // [vendor marker][frame]: physical marker, -1 (none, glitch)
  std::vector<char> disputed;        // [physical marker]
  int fragments = 0, glitches = 0, renamings = 0;
};

PhysicalMarkers VendorPhysicalMarkers(const MarkerTracks& vendor) {
  constexpr double kMaxStepMm = 30.0, kSlackMm = 20.0;
  constexpr int kMinFrames = 5, kMaxLinkFrames = 10;
  struct Fragment {
    int marker, first, last, frames = 0, next = -1, previous = -1;
    bool after_jump = false;  // an earlier fragment of the same vendor track exists
  };
  const int frames = static_cast<int>(vendor.num_frames());
  const int markers = static_cast<int>(vendor.num_markers());
  std::vector<Fragment> fragments;
  std::vector<std::vector<int>> fragment_of(markers, std::vector<int>(frames, -1));
  for (int m = 0; m < markers; ++m) {
    int previous = -1;
    for (int f = 0; f < frames; ++f) {
      const Eigen::Vector3d p = vendor.Position(f, m);
      if (!p.allFinite()) continue;
      if (previous < 0 || (p - vendor.Position(previous, m)).norm() > kMaxStepMm * (f - previous)) {
        fragments.push_back({m, f, f});
        fragments.back().after_jump = previous >= 0;
      }
      fragments.back().last = f;
      ++fragments.back().frames;
      fragment_of[m][f] = static_cast<int>(fragments.size()) - 1;
      previous = f;
    }
  }
  struct Link {
    double distance;
    int from, to;
  };
  std::vector<Link> links;
  for (std::size_t a = 0; a < fragments.size(); ++a) {
    const Fragment& fa = fragments[a];
    if (fa.frames < kMinFrames) continue;
    for (std::size_t b = 0; b < fragments.size(); ++b) {
      const Fragment& fb = fragments[b];
      const int gap = fb.first - fa.last;
      if (fb.frames < kMinFrames || gap < 1 || gap > kMaxLinkFrames) continue;
      const double d =
          (vendor.Position(fb.first, fb.marker) - vendor.Position(fa.last, fa.marker)).norm();
      if (d <= kMaxStepMm * gap + kSlackMm) {
        links.push_back({d, static_cast<int>(a), static_cast<int>(b)});
      }
    }
  }
  std::sort(links.begin(), links.end(),
            [](const Link& x, const Link& y) { return x.distance < y.distance; });
  PhysicalMarkers result;
  for (const Link& l : links) {
    if (fragments[l.from].next >= 0 || fragments[l.to].previous >= 0) continue;
    fragments[l.from].next = l.to;
    fragments[l.to].previous = l.from;
    result.renamings += fragments[l.from].marker != fragments[l.to].marker;
  }
  std::vector<int> physical(fragments.size(), -1);
  int count = 0;
  for (std::size_t a = 0; a < fragments.size(); ++a) {
    if (fragments[a].frames < kMinFrames) {
      ++result.glitches;
      continue;
    }
    if (fragments[a].previous >= 0) continue;
    for (int k = static_cast<int>(a); k >= 0; k = fragments[k].next) physical[k] = count;
    result.disputed.push_back(fragments[a].after_jump);
    ++count;
  }
  result.fragments = static_cast<int>(fragments.size());
  result.of.assign(markers, std::vector<int>(frames, -1));
  for (int m = 0; m < markers; ++m) {
    for (int f = 0; f < frames; ++f) {
      if (fragment_of[m][f] >= 0) result.of[m][f] = physical[fragment_of[m][f]];
    }
  }
  return result;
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
  // Judged against the vendor's physical markers: the one each labelled marker is at the labelled
  // frame, followed through the vendor's renamings. Counted where the vendor has that marker and
  // we triangulated a point within 5 mm of it (the frames a tracker can get right).
  const PhysicalMarkers physical = VendorPhysicalMarkers(vendor);
  long reachable = 0, reached = 0, wrong = 0, on_disputed = 0, on_glitch = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const int own = physical.of[vendor_index[k]][label_frame];
    ASSERT_GE(own, 0) << names[k];
    for (std::size_t f = 0; f < frames; ++f) {
      Eigen::Vector3d own_point = Eigen::Vector3d::Constant(kGap);
      bool other = false, disputed = false, glitch = false;
      const Eigen::Vector3d p = ours.Position(f, k);
      for (std::size_t m = 0; m < vendor.num_markers(); ++m) {
        const Eigen::Vector3d v = vendor.Position(f, m);
        if (!v.allFinite()) continue;
        const int id = physical.of[m][f];
        if (id == own) {
          own_point = v;
        } else if (p.allFinite() && (p - v).norm() < 5.0) {
          (id < 0 ? glitch : physical.disputed[id] ? disputed : other) = true;
        }
      }
      const bool on_own = p.allFinite() && own_point.allFinite() && (p - own_point).norm() < 5.0;
      if (own_point.allFinite()) {
        bool triangulated = false;
        for (const FramePoint& q : g.frames[f])
          triangulated |= (q.position - own_point).norm() < 5.0;
        reachable += triangulated;
        reached += triangulated && on_own;
      }
      if (!on_own && other) ++wrong;
      if (!on_own && !other && disputed) ++on_disputed;
      if (!on_own && !other && !disputed && glitch) ++on_glitch;
    }
  }
  std::printf(
      "gait9 identities against the vendor's physical markers (%d fragments, %d glitches, %d "
      "renamings): of %ld marker-frames where the vendor has a labelled marker and we "
      "triangulated it, %ld (%.2f %%) carry its identity; %ld of ours are on another marker, %ld "
      "on a disputed one, %ld on a vendor glitch\n",
      physical.fragments, physical.glitches, physical.renamings, reachable, reached,
      100.0 * reached / reachable, wrong, on_disputed, on_glitch);
  std::printf(
      "gait9 tracking (%.2f s): %zu markers labelled at frame %zu; of the vendor's %ld "
      "marker-frames of them, %ld (%.2f %%) tracked on their own marker; %ld on another marker; "
      "%ld where the vendor has no point within 5 mm; %s\n",
      seconds, names.size(), label_frame, vendor_frames, on_own, 100.0 * on_own / vendor_frames,
      on_other, unverifiable, summary.BriefReport().c_str());
  EXPECT_EQ(summary.label_frame, static_cast<int>(label_frame));
  EXPECT_EQ(summary.labelled_markers, static_cast<int>(names.size()));
  // Measured (2026-12-13): of the 15,364 marker-frames where the vendor has one of the 11
  // labelled markers and we triangulated it, 15,330 (99.78 %) carry its identity, none another
  // one's (before re-identification by rigid partners: 68.0 % of the vendor's frames by name,
  // markers that left the volume or dropped to noisy points were not found again). The rest:
  // Mk28 in frames 1221-1252, where two overlapping tracklets fit it (the rest of the left foot
  // untriangulated) and both are left unlabelled; two single frames 5 mm off. 32 frames of Mk28
  // (1572-1629) are on the vendor's l mall after its jumps at 1552 and 1570 ("disputed": 106 mm
  // from our l mall, the pair's rigid distance over 1,100 frames); 7 on vendor glitches.
  EXPECT_EQ(wrong, 0);
  EXPECT_LE(on_disputed, 32);
  EXPECT_GT(static_cast<double>(reached) / reachable, 0.997);
  // By the vendor's names, 84.3 % of its frames of these markers are on their own name; the
  // vendor's renamings (Mk29 -> l met, l mall <-> l met, r met) put 1,298 on another name.
  EXPECT_GT(static_cast<double>(on_own) / vendor_frames, 0.84);
}

}  // namespace
}  // namespace labial
