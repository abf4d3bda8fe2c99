#include "tracking/marker_tracker.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "tracking/head_motion.h"

namespace labial {
namespace {

// A face-like template in the head frame (x right, y up, z forward), mm: four rigid markers
// (nose tip, three on the forehead) and eight on lips, corners, chin.
struct Face {
  std::vector<std::string> names = {"NT", "F1", "F2", "F3",  "UL",  "LL",
                                    "LC", "RC", "CH", "ULL", "ULR", "LLL"};
  std::vector<Eigen::Vector3d> head = {{0, 0, 30},   {-30, 70, 0},   {0, 80, 5},    {30, 70, 0},
                                       {0, -30, 20}, {0, -48, 18},   {-25, -40, 8}, {25, -40, 8},
                                       {0, -80, 10}, {-12, -31, 17}, {12, -31, 17}, {-12, -47, 15}};
  std::vector<int> rigid = {0, 1, 2, 3};
};

// Head pose and lip motion at frame f (120 Hz): the head turns and moves, the lips open and close.
Eigen::Isometry3d HeadPose(int f) {
  const double t = f / 120.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.15 * std::sin(1.3 * t), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(0.08 * std::sin(0.7 * t + 1), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(20 * std::sin(0.9 * t), 5 * std::cos(1.1 * t), 600);
  return pose;
}

std::vector<Eigen::Vector3d> FaceAt(const Face& face, int f) {
  std::vector<Eigen::Vector3d> p = face.head;
  const double open = 6.0 * (0.5 - 0.5 * std::cos(2 * M_PI * 2.0 * f / 120.0));  // 0..6 mm, 2 Hz
  p[5].y() -= open;
  p[8].y() -= 1.5 * open;
  p[11].y() -= open;
  p[6].x() += 0.3 * open;
  p[7].x() -= 0.3 * open;
  return p;
}

TEST(TrackerOptions, DefaultsAreValid) { EXPECT_TRUE(TrackerOptions().Check()); }
TEST(ReidentificationOptions, DefaultsAreValid) { EXPECT_TRUE(ReidentificationOptions().Check()); }
TEST(HeadMotionOptions, DefaultsAreValid) { EXPECT_TRUE(HeadMotionOptions().Check()); }

TEST(TrackMarkers, KeepsIdentitiesThroughShuffleDropoutsAndGhosts) {
  Face face;
  std::mt19937 rng(59);
  std::normal_distribution<double> noise(0.0, 0.1);
  const int frames = 360;
  std::vector<std::vector<Eigen::Vector3d>> points(frames);
  std::vector<std::vector<Eigen::Vector3d>> truth(frames);
  for (int f = 0; f < frames; ++f) {
    const auto local = FaceAt(face, f);
    for (std::size_t m = 0; m < local.size(); ++m) truth[f].push_back(HeadPose(f) * local[m]);
    for (std::size_t m = 0; m < local.size(); ++m) {
      const bool short_gap = (m == 4 && f >= 100 && f < 104);  // 4 frames: filled
      const bool long_gap = (m == 8 && f >= 200 && f < 240);   // 40 frames: left
      if (short_gap || long_gap) continue;
      points[f].push_back(truth[f][m] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    if (f % 7 == 0) points[f].push_back(truth[f][0] + Eigen::Vector3d(40, 40, -30));  // a ghost
    std::shuffle(points[f].begin(), points[f].end(), rng);
  }
  TrackingSummary summary;
  const MarkerTracks tracks =
      TrackMarkers(points, face.names, face.head, face.rigid, 120.0, TrackerOptions(), &summary);
  ASSERT_EQ(tracks.num_frames(), static_cast<std::size_t>(frames));
  EXPECT_EQ(summary.label_frame, 0);
  EXPECT_EQ(summary.labelled_markers, 12);
  int wrong = 0;
  for (int f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < face.names.size(); ++m) {
      const Eigen::Vector3d p = tracks.Position(f, m);
      if (m == 8 && f >= 200 && f < 240) {
        EXPECT_TRUE(std::isnan(p.x())) << "long gap must stay a gap";
        continue;
      }
      ASSERT_TRUE(p.allFinite()) << face.names[m] << " frame " << f;
      wrong += (p - truth[f][m]).norm() > 1.0;
    }
  }
  EXPECT_EQ(wrong, 0) << "marker-frames on the wrong marker";
  // The filled short gap follows the true motion.
  for (int f = 100; f < 104; ++f) EXPECT_LT((tracks.Position(f, 4) - truth[f][4]).norm(), 0.5);
  EXPECT_EQ(summary.marker_frames_filled, 4);
  EXPECT_EQ(summary.marker_frames_missing, 40);
  EXPECT_EQ(summary.reacquisitions, 2);
  // After the 40-frame gap the chin is found again where its distances to the head markers say
  // it should be: re-identified by its rigid partners, not by continuity alone.
  EXPECT_EQ(summary.reidentification.verified_runs, 1);
  EXPECT_EQ(summary.reidentification.rejected_runs, 0);
  EXPECT_EQ(summary.identity_changes, 0);
  EXPECT_GT(summary.unassigned_points, 0);  // the ghosts
  ASSERT_EQ(summary.gaps.size(), 2u);
}

// Two rigid bodies of four markers each (e.g. two feet), moving in opposite directions and
// crossing, each turning on its own. A3 leaves the volume for 60 frames while body A turns, and
// comes back far from where its motion led; meanwhile a stray point sits where the tracker looks
// for it. B2 and B3 are hidden together for 100 frames: they are at the same distances from B0
// and B1 (on a circle about the B0-B1 axis), so when they come back nothing tells them apart.
struct TwoBodies {
  std::vector<std::string> names = {"A0", "A1", "A2", "A3", "B0", "B1", "B2", "B3"};
  std::vector<Eigen::Vector3d> local = {{0, 0, 0}, {80, 0, 0}, {0, 60, 0},  {50, 40, 30},
                                        {0, 0, 0}, {0, 80, 0}, {50, 40, 0}, {-50, 40, 0}};
  Eigen::Vector3d At(int marker, int f) const {
    const bool a = marker < 4;
    const double angle =
        a ? 0.8 * std::sin(2 * M_PI * f / 300.0) : 0.6 * std::sin(2 * M_PI * f / 250.0 + 1);
    const Eigen::Vector3d axis = a ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d origin =
        a ? Eigen::Vector3d(-200 + 1.0 * f, 0, 1000) : Eigen::Vector3d(200 - 1.0 * f, 30, 1010);
    return origin + Eigen::AngleAxisd(angle, axis) * local[marker];
  }
};

TEST(TrackMarkers, ReidentifiesMarkersThatComeBackByTheirRigidPartners) {
  const TwoBodies bodies;
  std::mt19937 rng(59);
  std::normal_distribution<double> noise(0.0, 0.1);
  const int frames = 400;
  const int a3_gone = 120, a3_back = 180;  // A3 out of the volume in [120, 180)
  const int b_gone = 150, b_back = 250;    // B2 and B3 hidden in [150, 250)
  std::vector<std::vector<Eigen::Vector3d>> points(frames);
  Eigen::Vector3d stray;
  for (int f = 0; f < frames; ++f) {
    for (int m = 0; m < 8; ++m) {
      if (m == 3 && f >= a3_gone && f < a3_back) continue;
      if ((m == 6 || m == 7) && f >= b_gone && f < b_back) continue;
      points[f].push_back(bodies.At(m, f) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    // The stray point: still, 3 mm from where A3 was last seen, from 12 frames into its absence
    // until 20 frames after its return.
    if (f == a3_gone) stray = bodies.At(3, a3_gone - 1) + Eigen::Vector3d(3, 0, 0);
    if (f >= a3_gone + 12 && f < a3_back + 20) points[f].push_back(stray);
    std::shuffle(points[f].begin(), points[f].end(), rng);
  }
  std::vector<Eigen::Vector3d> templ;
  for (int m = 0; m < 8; ++m) templ.push_back(bodies.At(m, 0));
  // The bodies cross: some marker of A passes within 25 mm of one of B.
  double closest = 1e9;
  for (int f = 0; f < frames; ++f) {
    for (int a = 0; a < 4; ++a) {
      for (int b = 4; b < 8; ++b)
        closest = std::min(closest, (bodies.At(a, f) - bodies.At(b, f)).norm());
    }
  }
  ASSERT_LT(closest, 25.0);
  TrackingSummary summary;
  const MarkerTracks tracks =
      TrackMarkers(points, bodies.names, templ, {}, 100.0, TrackerOptions(), &summary);
  EXPECT_EQ(summary.label_frame, 0);
  int wrong = 0, a3_found = 0, b_after = 0;
  for (int f = 0; f < frames; ++f) {
    for (int m = 0; m < 8; ++m) {
      const Eigen::Vector3d p = tracks.Position(f, m);
      if (!p.allFinite()) continue;
      wrong += (p - bodies.At(m, f)).norm() > 1.0;
      a3_found += m == 3 && f >= a3_back;
      b_after += (m == 6 || m == 7) && f >= b_back;
    }
  }
  EXPECT_EQ(wrong, 0) << "marker-frames on the wrong marker (or on the stray point)";
  // A3 carries its identity again from its return to the end.
  EXPECT_EQ(a3_found, frames - a3_back);
  EXPECT_GE(summary.reidentification.reidentified, 1);
  // The tracker took the stray point for A3; its distances to A0, A1, A2 undid that.
  EXPECT_GE(summary.reidentification.rejected_runs, 1);
  // B2 and B3 are left unlabelled rather than guessed, and reported as ambiguous.
  EXPECT_EQ(b_after, 0);
  EXPECT_GE(summary.reidentification.ambiguous, 2);
  for (int m : {0, 1, 2, 4, 5}) {
    for (int f = 0; f < frames; ++f)
      ASSERT_TRUE(tracks.Position(f, m).allFinite()) << m << " " << f;
  }
}

TEST(TrackMarkers, LabelsWhenTheFirstFramesArePosedAnywhere) {
  Face face;
  std::mt19937 rng(3);
  // A strong rotation of the whole face: labelling must not assume the template's pose.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(100, -50, 800);
  std::vector<std::vector<Eigen::Vector3d>> points(3);
  for (int f = 0; f < 3; ++f) {
    for (const auto& p : FaceAt(face, 0)) points[f].push_back(pose * p);
    std::shuffle(points[f].begin(), points[f].end(), rng);
  }
  const MarkerTracks tracks =
      TrackMarkers(points, face.names, face.head, {}, 120.0, TrackerOptions());
  for (std::size_t m = 0; m < face.names.size(); ++m) {
    EXPECT_LT((tracks.Position(1, m) - pose * face.head[m]).norm(), 1e-6) << face.names[m];
  }
}

TEST(TrackMarkers, FailsClearlyWhenTheTemplateMatchesNothing) {
  Face face;
  std::vector<std::vector<Eigen::Vector3d>> points(5, {{0, 0, 0}, {1000, 0, 0}, {0, 1000, 0}});
  EXPECT_THROW(TrackMarkers(points, face.names, face.head, face.rigid, 120.0, TrackerOptions()),
               DataError);
}

TEST(RemoveHeadMotion, RecoversHeadFramePositions) {
  Face face;
  const int frames = 240;
  MarkerTracks world;
  world.rate_hz = 120;
  world.names = face.names;
  world.positions.resize(frames, 3 * face.names.size());
  for (int f = 0; f < frames; ++f) {
    const auto local = FaceAt(face, f);
    for (std::size_t m = 0; m < local.size(); ++m) {
      world.positions.block<1, 3>(f, 3 * m) = (HeadPose(f) * local[m]).transpose();
    }
  }
  world.positions(50, 3 * 1) = kGap;  // one forehead marker hidden in frame 50: 3 remain
  world.positions(60, 0) = kGap;      // two hidden in frame 60: no pose there
  world.positions(60, 3 * 2) = kGap;
  std::vector<Eigen::Vector3d> reference;
  for (int k : face.rigid) reference.push_back(face.head[k]);
  HeadMotionSummary summary;
  const MarkerTracks head =
      RemoveHeadMotion(world, {"NT", "F1", "F2", "F3"}, reference, HeadMotionOptions(), &summary);
  EXPECT_EQ(head.frame, MarkerFrame::kHead);
  EXPECT_EQ(summary.frames_without_pose, 1);
  EXPECT_LT(summary.rigid_rms_mm, 1e-6);
  for (int f : {0, 50, 123, 239}) {
    const auto local = FaceAt(face, f);
    for (std::size_t m = 0; m < local.size(); ++m) {
      if (f == 50 && m == 1) continue;
      EXPECT_LT((head.Position(f, m) - local[m]).norm(), 1e-6) << face.names[m] << " " << f;
    }
  }
  EXPECT_TRUE(std::isnan(head.positions(60, 3 * 5)));
}

}  // namespace
}  // namespace labial
