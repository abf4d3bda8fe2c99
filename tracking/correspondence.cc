#include "tracking/correspondence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include <Eigen/Dense>

#include "core/io/fingerprint.h"
#include "tracking/assignment.h"

namespace labial {

bool CorrespondenceOptions::Check() const {
  return max_epipolar_px > 0 && max_reprojection_px > 0 && min_depth_mm < max_depth_mm &&
         depth_weight >= 0 && min_views >= 2;
}

std::map<std::string, std::string> CorrespondenceOptions::ToMap() const {
  return {{"max_epipolar_px", OptionValue(max_epipolar_px)},
          {"max_reprojection_px", OptionValue(max_reprojection_px)},
          {"min_depth_mm", OptionValue(min_depth_mm)},
          {"max_depth_mm", OptionValue(max_depth_mm)},
          {"expected_depth_mm", OptionValue(expected_depth_mm)},
          {"depth_weight", OptionValue(depth_weight)},
          {"min_views", OptionValue(min_views)}};
}

int FramePoint::num_views() const {
  return static_cast<int>(
      std::count_if(detection.begin(), detection.end(), [](int d) { return d >= 0; }));
}

Eigen::Matrix3d FundamentalFromProjections(const ProjectionMatrix& P1, const ProjectionMatrix& P2) {
  // F = [e2]_x P2 P1^+, with e2 = P2 C1 and C1 the null vector of P1.
  Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(P1, Eigen::ComputeFullV);
  const Eigen::Vector4d C1 = svd.matrixV().col(3);
  const Eigen::Vector3d e2 = P2 * C1;
  Eigen::Matrix3d ex;
  ex << 0, -e2.z(), e2.y(), e2.z(), 0, -e2.x(), -e2.y(), e2.x(), 0;
  const Eigen::Matrix<double, 4, 3> P1_pinv = P1.transpose() * (P1 * P1.transpose()).inverse();
  Eigen::Matrix3d F = ex * P2 * P1_pinv;
  const double norm = F.norm();
  return norm > 0 ? Eigen::Matrix3d(F / norm) : F;
}

double SymmetricEpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1,
                                 const Eigen::Vector2d& x2) {
  const Eigen::Vector3d h1(x1.x(), x1.y(), 1.0), h2(x2.x(), x2.y(), 1.0);
  const Eigen::Vector3d l2 = F * h1;              // line in view 2
  const Eigen::Vector3d l1 = F.transpose() * h2;  // line in view 1
  const double e = h2.dot(l2);
  const double d2 = std::abs(e) / std::max(1e-300, l2.head<2>().norm());
  const double d1 = std::abs(e) / std::max(1e-300, l1.head<2>().norm());
  return 0.5 * (d1 + d2);
}

namespace {

bool DepthInRange(const ProjectionMatrix& P, const Eigen::Vector3d& X,
                  const CorrespondenceOptions& options) {
  const double d = Depth(P, X);
  return d >= options.min_depth_mm && d <= options.max_depth_mm;
}

std::vector<FramePoint> MatchStereo(const std::vector<ProjectionMatrix>& views,
                                    const Eigen::Matrix3d& F,
                                    const std::vector<std::vector<Eigen::Vector2d>>& points,
                                    const CorrespondenceOptions& options,
                                    const TriangulationOptions& triangulation,
                                    CorrespondenceStats* stats) {
  const auto& a = points[0];
  const auto& b = points[1];
  const double forbidden = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(a.size(), b.size(), forbidden);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      const double d = SymmetricEpipolarDistance(F, a[i], b[j]);
      if (d > options.max_epipolar_px) continue;
      // Linear only for the cost: cheap, and the refinement follows for the chosen pairs.
      const std::vector<ViewObservation> obs = {{0, a[i]}, {1, b[j]}};
      const Eigen::Vector3d X = TriangulateLinear(views, obs);
      if (!X.allFinite() || !DepthInRange(views[0], X, options) ||
          !DepthInRange(views[1], X, options)) {
        continue;
      }
      double c = d / options.max_epipolar_px;
      if (options.expected_depth_mm > 0 && options.depth_weight > 0) {
        c += options.depth_weight * std::abs(Depth(views[0], X) - options.expected_depth_mm) /
             options.expected_depth_mm;
      }
      cost(i, j) = c;
      if (stats != nullptr) ++stats->candidates;
    }
  }
  const std::vector<int> match = SolveAssignment(cost, forbidden);
  std::vector<FramePoint> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (match[i] < 0) continue;
    const std::vector<ViewObservation> obs = {{0, a[i]}, {1, b[match[i]]}};
    const TriangulatedPoint t = TriangulatePoint(views, obs, triangulation);
    if (!t.valid || t.rms_reprojection_px > options.max_reprojection_px) continue;
    FramePoint p;
    p.position = t.position;
    p.rms_reprojection_px = t.rms_reprojection_px;
    p.detection = {static_cast<int>(i), match[i]};
    out.push_back(std::move(p));
  }
  if (stats != nullptr) stats->accepted += static_cast<int>(out.size());
  return out;
}

struct Candidate {
  std::vector<int> detection;
  int views = 0;
  double rms = 0;
  Eigen::Vector3d position;
};

// For one point X, the nearest point of view v within the reprojection gate (squared px), or -1.
int NearestInView(const ProjectionMatrix& P, const std::vector<Eigen::Vector2d>& points,
                  const Eigen::Vector3d& X, double gate2, const CorrespondenceOptions& options) {
  if (points.empty() || !DepthInRange(P, X, options)) return -1;
  const Eigen::Vector2d x = ProjectIdeal(P, X);
  if (!x.allFinite()) return -1;
  double best = gate2;
  int best_k = -1;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double d2 = (points[k] - x).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_k = static_cast<int>(k);
    }
  }
  return best_k;
}

// Triangulates `obs` (linear, then refined); while the worst view's reprojection error exceeds
// the gate, drops that view (a neighbouring marker's image taken as support) and triangulates
// again. Keeps `detection` (per view: point index or -1) in step with `obs`.
TriangulatedPoint RefineDroppingOutliers(const std::vector<ProjectionMatrix>& views,
                                         const CorrespondenceOptions& options,
                                         const TriangulationOptions& triangulation,
                                         std::vector<ViewObservation>* obs,
                                         std::vector<int>* detection) {
  while (true) {
    const TriangulatedPoint t = TriangulatePoint(views, *obs, triangulation);
    if (!t.valid || t.max_reprojection_px <= options.max_reprojection_px ||
        static_cast<int>(obs->size()) <= 2) {
      return t;
    }
    std::size_t worst = 0;
    double worst_e = -1;
    for (std::size_t k = 0; k < obs->size(); ++k) {
      const double e = (ProjectIdeal(views[(*obs)[k].view], t.position) - (*obs)[k].pixel).norm();
      if (e > worst_e) {
        worst_e = e;
        worst = k;
      }
    }
    (*detection)[(*obs)[worst].view] = -1;
    obs->erase(obs->begin() + static_cast<std::ptrdiff_t>(worst));
  }
}

// Each 2D point gets a global index; a pair of global indices that some candidate already
// contains is not tried again: with N views a marker seen by k of them is proposed by k (k - 1)
// / 2 pairs, which would all gather the same support.
class PairCoverage {
 public:
  explicit PairCoverage(const std::vector<std::vector<Eigen::Vector2d>>& points)
      : nv_(static_cast<int>(points.size())), first_(nv_ + 1, 0) {
    for (int v = 0; v < nv_; ++v) first_[v + 1] = first_[v] + static_cast<int>(points[v].size());
    total_ = static_cast<std::size_t>(first_[nv_]);
    covered_.assign(total_ * total_, 0);
  }
  void Cover(const std::vector<int>& detection) {
    for (int a = 0; a < nv_; ++a) {
      if (detection[a] < 0) continue;
      for (int b = a + 1; b < nv_; ++b) {
        if (detection[b] < 0) continue;
        covered_[(first_[a] + detection[a]) * total_ + first_[b] + detection[b]] = 1;
      }
    }
  }
  bool Covered(int va, std::size_t i, int vb, std::size_t j) const {
    return covered_[(first_[va] + i) * total_ + first_[vb] + j] != 0;
  }

 private:
  int nv_;
  std::vector<int> first_;
  std::size_t total_ = 0;
  std::vector<char> covered_;
};

// The candidate point of detections i in view va and j in view vb (epipolar-consistent, first
// triangulated at X): its support from the other views, then refined; false when it has too few
// views or fails the refinement.
bool GrowCandidate(const std::vector<ProjectionMatrix>& views,
                   const std::vector<std::vector<Eigen::Vector2d>>& points, int va, int i, int vb,
                   int j, Eigen::Vector3d X, const CorrespondenceOptions& options,
                   const TriangulationOptions& triangulation, Candidate* c) {
  const int nv = static_cast<int>(views.size());
  const double gate2 = options.max_reprojection_px * options.max_reprojection_px;
  std::vector<ViewObservation> obs = {{va, points[va][i]}, {vb, points[vb][j]}};
  c->detection.assign(nv, -1);
  c->detection[va] = i;
  c->detection[vb] = j;
  // Support from the other views: the nearest point within the gate; twice, the second
  // time around the point triangulated from all the first pass found (a two-view point
  // from a short baseline can be off by more than the gate in a distant view).
  for (int pass = 0; pass < 2; ++pass) {
    obs.resize(2);
    for (int vc = 0; vc < nv; ++vc) {
      if (vc == va || vc == vb) continue;
      c->detection[vc] = NearestInView(views[vc], points[vc], X, gate2, options);
      if (c->detection[vc] >= 0) obs.push_back({vc, points[vc][c->detection[vc]]});
    }
    if (pass == 1 || obs.size() < 3) break;
    const Eigen::Vector3d all = TriangulateLinear(views, obs);
    if (!all.allFinite()) break;
    X = all;
  }
  c->views = static_cast<int>(obs.size());
  if (c->views < options.min_views) return false;
  const TriangulatedPoint t =
      RefineDroppingOutliers(views, options, triangulation, &obs, &c->detection);
  if (!t.valid || static_cast<int>(obs.size()) < options.min_views) return false;
  c->views = static_cast<int>(obs.size());
  c->rms = t.rms_reprojection_px;
  c->position = t.position;
  return true;
}

// Every candidate point: each pair of views' epipolar-consistent detections in front of both
// cameras, grown over the other views.
std::vector<Candidate> ProposeCandidates(const std::vector<ProjectionMatrix>& views,
                                         const std::vector<Eigen::Matrix3d>& fundamental,
                                         const std::vector<std::vector<Eigen::Vector2d>>& points,
                                         const CorrespondenceOptions& options,
                                         const TriangulationOptions& triangulation,
                                         CorrespondenceStats* stats) {
  const int nv = static_cast<int>(views.size());
  PairCoverage coverage(points);
  std::vector<Candidate> candidates;
  std::vector<ViewObservation> obs;
  for (int va = 0; va < nv; ++va) {
    for (int vb = va + 1; vb < nv; ++vb) {
      if (points[va].empty() || points[vb].empty()) continue;
      const Eigen::Matrix3d& F = fundamental[va * nv + vb];
      for (std::size_t i = 0; i < points[va].size(); ++i) {
        const Eigen::Vector3d h1(points[va][i].x(), points[va][i].y(), 1.0);
        const Eigen::Vector3d l2 = F * h1;
        const double l2n = l2.head<2>().norm();
        for (std::size_t j = 0; j < points[vb].size(); ++j) {
          if (coverage.Covered(va, i, vb, j)) continue;
          const Eigen::Vector3d h2(points[vb][j].x(), points[vb][j].y(), 1.0);
          if (std::abs(h2.dot(l2)) / l2n > 2.0 * options.max_epipolar_px) continue;  // quick
          if (SymmetricEpipolarDistance(F, points[va][i], points[vb][j]) >
              options.max_epipolar_px) {
            continue;
          }
          obs = {{va, points[va][i]}, {vb, points[vb][j]}};
          const Eigen::Vector3d X = TriangulateLinear(views, obs);
          if (!X.allFinite() || !DepthInRange(views[va], X, options) ||
              !DepthInRange(views[vb], X, options)) {
            continue;
          }
          if (stats != nullptr) ++stats->candidates;
          Candidate c;
          if (!GrowCandidate(views, points, va, static_cast<int>(i), vb, static_cast<int>(j), X,
                             options, triangulation, &c)) {
            continue;
          }
          coverage.Cover(c.detection);
          candidates.push_back(std::move(c));
        }
      }
    }
  }
  return candidates;
}

// A candidate some of whose points were taken, from its free ones when enough remain (at least
// three views); false otherwise.
bool RetryWithFreePoints(const std::vector<ProjectionMatrix>& views,
                         const std::vector<std::vector<Eigen::Vector2d>>& points,
                         const Candidate& c, const std::vector<std::vector<char>>& used,
                         const CorrespondenceOptions& options,
                         const TriangulationOptions& triangulation, FramePoint* p) {
  const int nv = static_cast<int>(views.size());
  std::vector<ViewObservation> obs;
  std::vector<int> detection(nv, -1);
  for (int v = 0; v < nv; ++v) {
    if (c.detection[v] >= 0 && !used[v][c.detection[v]]) {
      obs.push_back({v, points[v][c.detection[v]]});
      detection[v] = c.detection[v];
    }
  }
  if (static_cast<int>(obs.size()) < std::max(options.min_views, 3)) return false;
  const TriangulatedPoint t =
      RefineDroppingOutliers(views, options, triangulation, &obs, &detection);
  if (!t.valid || t.max_reprojection_px > options.max_reprojection_px ||
      static_cast<int>(obs.size()) < std::max(options.min_views, 3)) {
    return false;
  }
  p->position = t.position;
  p->rms_reprojection_px = t.rms_reprojection_px;
  p->detection = detection;
  return true;
}

std::vector<FramePoint> MatchMultiView(const std::vector<ProjectionMatrix>& views,
                                       const std::vector<Eigen::Matrix3d>& fundamental,
                                       const std::vector<std::vector<Eigen::Vector2d>>& points,
                                       const CorrespondenceOptions& options,
                                       const TriangulationOptions& triangulation,
                                       CorrespondenceStats* stats) {
  const int nv = static_cast<int>(views.size());
  std::vector<Candidate> candidates =
      ProposeCandidates(views, fundamental, points, options, triangulation, stats);
  // Greedy: most views first, then the smallest reprojection error; each 2D point used once.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.views != y.views ? x.views > y.views : x.rms < y.rms;
  });
  std::vector<std::vector<char>> used(nv);
  for (int v = 0; v < nv; ++v) used[v].assign(points[v].size(), 0);
  std::vector<FramePoint> out;
  for (const Candidate& c : candidates) {
    bool free = true;
    for (int v = 0; v < nv && free; ++v) free = c.detection[v] < 0 || !used[v][c.detection[v]];
    FramePoint p;
    if (free) {
      p.position = c.position;
      p.rms_reprojection_px = c.rms;
      p.detection = c.detection;
    } else if (!RetryWithFreePoints(views, points, c, used, options, triangulation, &p)) {
      continue;
    }
    for (int v = 0; v < nv; ++v) {
      if (p.detection[v] >= 0) used[v][p.detection[v]] = 1;
    }
    out.push_back(std::move(p));
  }
  if (stats != nullptr) stats->accepted += static_cast<int>(out.size());
  return out;
}

}  // namespace

FrameMatcher::FrameMatcher(std::vector<ProjectionMatrix> views,
                           const CorrespondenceOptions& options,
                           const TriangulationOptions& triangulation)
    : views_(std::move(views)), options_(options), triangulation_(triangulation) {
  const std::size_t n = views_.size();
  fundamental_.assign(n * n, Eigen::Matrix3d::Zero());
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      fundamental_[a * n + b] = FundamentalFromProjections(views_[a], views_[b]);
    }
  }
}

std::vector<FramePoint> FrameMatcher::Match(const std::vector<std::vector<Eigen::Vector2d>>& points,
                                            CorrespondenceStats* stats) const {
  if (views_.size() < 2 || points.size() != views_.size()) return {};
  if (views_.size() == 2) {
    return MatchStereo(views_, fundamental_[1], points, options_, triangulation_, stats);
  }
  return MatchMultiView(views_, fundamental_, points, options_, triangulation_, stats);
}

std::vector<FramePoint> MatchAndTriangulate(const std::vector<ProjectionMatrix>& views,
                                            const std::vector<std::vector<Eigen::Vector2d>>& points,
                                            const CorrespondenceOptions& options,
                                            const TriangulationOptions& triangulation,
                                            CorrespondenceStats* stats) {
  return FrameMatcher(views, options, triangulation).Match(points, stats);
}

}  // namespace labial
