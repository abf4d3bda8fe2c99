#include "tracking/triangulation.h"

#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "tracking/assignment.h"
#include "tracking/correspondence.h"
#include "tracking/geometry_test_util.h"

namespace labial {
namespace {

TEST(TriangulationOptions, DefaultsAreValid) { EXPECT_TRUE(TriangulationOptions().Check()); }
TEST(CorrespondenceOptions, DefaultsAreValid) { EXPECT_TRUE(CorrespondenceOptions().Check()); }

TEST(Assignment, FindsOptimumAndRespectsForbiddenPairs) {
  Eigen::MatrixXd cost(3, 4);
  const double inf = std::numeric_limits<double>::infinity();
  cost << 4, 1, 3, inf,  //
      2, 0, 5, inf,      //
      3, 2, 2, inf;
  const std::vector<int> a = SolveAssignment(cost, inf);
  EXPECT_EQ(a, (std::vector<int>{1, 0, 2}));  // 1 + 2 + 2 = 5 is the optimum
  // A row with only forbidden entries stays unassigned; others still get their best.
  Eigen::MatrixXd c2(2, 2);
  c2 << inf, inf, 1, 3;
  EXPECT_EQ(SolveAssignment(c2, inf), (std::vector<int>{-1, 0}));
  // Maximal matching beats a cheaper smaller one.
  Eigen::MatrixXd c3(2, 2);
  c3 << 0, 1, 10, inf;
  EXPECT_EQ(SolveAssignment(c3, inf), (std::vector<int>{1, 0}));
}

TEST(Triangulation, RecoversPointsUnderNoiseInNViews) {
  std::mt19937 rng(59);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::uniform_real_distribution<double> u(-60, 60);
  for (int nv : {2, 3, 7}) {
    const auto views = testing::RingOfCameras(nv, 600, 40);
    double sum = 0;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d X(u(rng), u(rng), u(rng));
      std::vector<ViewObservation> obs;
      for (int v = 0; v < nv; ++v) {
        obs.push_back({v, ProjectIdeal(views[v], X) + Eigen::Vector2d(noise(rng), noise(rng))});
      }
      const TriangulatedPoint t = TriangulatePoint(views, obs);
      ASSERT_TRUE(t.valid);
      sum += (t.position - X).norm();
      EXPECT_LT(t.rms_reprojection_px, 0.8);
    }
    EXPECT_LT(sum / 50, nv == 2 ? 0.35 : (nv == 3 ? 0.3 : 0.2)) << nv << " views";
  }
}

TEST(Triangulation, RefinementReducesReprojectionErrorOfLinearSolution) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto views = testing::RingOfCameras(3, 600, 60);
  const Eigen::Vector3d X(10, -20, 30);
  std::vector<ViewObservation> obs;
  for (int v = 0; v < 3; ++v) {
    obs.push_back({v, ProjectIdeal(views[v], X) + Eigen::Vector2d(noise(rng), noise(rng))});
  }
  auto rms = [&](const Eigen::Vector3d& p) {
    double s = 0;
    for (const auto& o : obs) s += (ProjectIdeal(views[o.view], p) - o.pixel).squaredNorm();
    return std::sqrt(s / obs.size());
  };
  const Eigen::Vector3d linear = TriangulateLinear(views, obs);
  const TriangulatedPoint refined = TriangulatePoint(views, obs);
  EXPECT_LE(refined.rms_reprojection_px, rms(linear) + 1e-12);
  EXPECT_NEAR(refined.rms_reprojection_px, rms(refined.position), 1e-9);
}

TEST(Triangulation, RejectsPointsBehindACamera) {
  const auto views = testing::RingOfCameras(2, 600, 30);
  // Observations consistent with a point behind both cameras (mirror through the centres).
  const Eigen::Vector3d X(0, 0, -1200);
  std::vector<ViewObservation> obs;
  for (int v = 0; v < 2; ++v) {
    const Eigen::Vector3d h = views[v].leftCols<3>() * X + views[v].col(3);
    obs.push_back({v, h.head<2>() / h.z()});
  }
  EXPECT_FALSE(TriangulatePoint(views, obs).valid);
}

// Markers on a face-sized patch seen by a stereo pair; the 2D lists are shuffled.
TEST(Correspondence, StereoMatchesShuffledPointsAndResolvesSharedEpipolarLines) {
  std::mt19937 rng(59);
  const std::vector<ProjectionMatrix> views = {testing::LookAtCamera({-60, 0, -600}, {0, 0, 0}),
                                               testing::LookAtCamera({60, 0, -600}, {0, 0, 0})};
  std::vector<Eigen::Vector3d> truth;
  std::uniform_real_distribution<double> u(-50, 50);
  for (int i = 0; i < 20; ++i) truth.push_back({u(rng), u(rng), 0.3 * u(rng)});
  // Two markers at the same height: both lie on (nearly) the same epipolar lines.
  truth.push_back({-30, 17, 0});
  truth.push_back({25, 17, 5});
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<std::vector<Eigen::Vector2d>> pts(2);
  std::vector<std::vector<int>> order(2);
  for (int v = 0; v < 2; ++v) {
    order[v].resize(truth.size());
    std::iota(order[v].begin(), order[v].end(), 0);
    std::shuffle(order[v].begin(), order[v].end(), rng);
    for (int k : order[v]) {
      pts[v].push_back(ProjectIdeal(views[v], truth[k]) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
  }
  CorrespondenceOptions options;
  options.expected_depth_mm = 600;
  options.depth_weight = 5.0;
  const auto found = MatchAndTriangulate(views, pts, options, TriangulationOptions());
  ASSERT_EQ(found.size(), truth.size());
  for (const FramePoint& p : found) {
    const int k0 = order[0][p.detection[0]], k1 = order[1][p.detection[1]];
    EXPECT_EQ(k0, k1) << "wrong stereo match";
    EXPECT_LT((p.position - truth[k0]).norm(), 1.0);
  }
}

TEST(Correspondence, MultiViewUsesAllViewsAndSurvivesMissingPoints) {
  std::mt19937 rng(17);
  const auto views = testing::RingOfCameras(6, 2000, 120);
  std::uniform_real_distribution<double> u(-400, 400);
  std::vector<Eigen::Vector3d> truth;
  for (int i = 0; i < 30; ++i) truth.push_back({u(rng), u(rng), u(rng)});
  std::normal_distribution<double> noise(0.0, 0.15);
  std::bernoulli_distribution drop(0.15);
  std::vector<std::vector<Eigen::Vector2d>> pts(views.size());
  std::vector<std::vector<int>> who(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    for (std::size_t k = 0; k < truth.size(); ++k) {
      if (drop(rng)) continue;  // occluded in this view
      pts[v].push_back(ProjectIdeal(views[v], truth[k]) + Eigen::Vector2d(noise(rng), noise(rng)));
      who[v].push_back(static_cast<int>(k));
    }
  }
  CorrespondenceOptions options;
  options.max_epipolar_px = 1.0;
  options.max_reprojection_px = 1.5;
  CorrespondenceStats stats;
  const auto found = MatchAndTriangulate(views, pts, options, TriangulationOptions(), &stats);
  int correct = 0;
  for (const FramePoint& p : found) {
    int id = -1;
    bool consistent = true;
    for (std::size_t v = 0; v < views.size(); ++v) {
      if (p.detection[v] < 0) continue;
      const int k = who[v][p.detection[v]];
      if (id < 0) id = k;
      consistent &= (k == id);
    }
    if (consistent && (p.position - truth[id]).norm() < 1.0 && p.num_views() >= 3) ++correct;
  }
  EXPECT_GE(correct, 28);
  EXPECT_LE(static_cast<int>(found.size()), 30) << "no ghost points";
  EXPECT_GT(stats.candidates, 0);
}

}  // namespace
}  // namespace labial
