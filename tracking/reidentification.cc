#include "tracking/reidentification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/io/fingerprint.h"
#include "core/log.h"
#include "tracking/assignment.h"

namespace labial {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rounds of decisions; each accepts at least one candidate or ends them.
constexpr int kMaxRounds = 100;

// A candidate identity assignment: a run of (frame, point) pairs, in increasing frames.
struct Candidate {
  int hint = -1;  // the marker the tracker proposed, -1 for a tracklet of unassigned points
  std::vector<int> frames;
  std::vector<int> point;
  bool open = true;
};

// A learnt rigid partner of a marker.
struct Partner {
  int marker = 0;
  double median_mm = 0.0;
  double spread_mm = 0.0;     // 90th percentile of |distance - median|
  double tolerance_mm = 0.0;  // of one frame's distance
};

struct Evidence {
  bool overlaps = false;  // the marker is observed in one of the candidate's frames
  int checks = 0;
  int passes = 0;
  int partners = 0;     // distinct partners whose median distance agrees
  int disagreeing = 0;  // partners whose median distance over the candidate does not
};

// Runs of observed frames [first, last] whose inner gaps are at most `bridge` frames.
std::vector<std::pair<int, int>> ObservedRuns(const std::vector<int>& observed, int bridge) {
  std::vector<std::pair<int, int>> runs;
  int last_seen = -1;
  for (int f = 0; f < static_cast<int>(observed.size()); ++f) {
    if (observed[f] < 0) continue;
    if (runs.empty() || f - last_seen - 1 > bridge) {
      runs.emplace_back(f, f);
    } else {
      runs.back().second = f;
    }
    last_seen = f;
  }
  return runs;
}

// Constant-velocity alpha-beta filter of a point's position (as in the tracker).
struct Filter {
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  bool has_velocity = false;
  int miss = 0;

  Eigen::Vector3d Predict(const TrackletLinkOptions& o) const {
    return last + velocity * std::min(miss + 1, o.max_extrapolation_frames);
  }
  void Update(const Eigen::Vector3d& z, const TrackletLinkOptions& o) {
    if (!has_velocity) {
      velocity = (z - last) / (miss + 1);
      last = z;
      has_velocity = true;
    } else {
      const Eigen::Vector3d predicted = Predict(o);
      const Eigen::Vector3d innovation = z - predicted;
      last = predicted + o.position_gain * innovation;
      velocity += o.velocity_gain * innovation / (miss + 1);
    }
    miss = 0;
  }
};

// Tracklets of the points not `taken`: frame to frame, gated optimal assignment on the distance
// to each tracklet's prediction; a tracklet ends after `max_bridge_frames` unseen frames.
std::vector<Candidate> BuildTracklets(const std::vector<std::vector<Eigen::Vector3d>>& points,
                                      const std::vector<std::vector<char>>& taken,
                                      const TrackletLinkOptions& link) {
  std::vector<Candidate> tracklets;
  struct Active {
    int id;
    Filter filter;
  };
  std::vector<Active> active;
  for (int f = 0; f < static_cast<int>(points.size()); ++f) {
    std::vector<int> free;
    for (int j = 0; j < static_cast<int>(points[f].size()); ++j) {
      if (!taken[f][j]) free.push_back(j);
    }
    active.erase(
        std::remove_if(active.begin(), active.end(),
                       [&](const Active& a) { return a.filter.miss > link.max_bridge_frames; }),
        active.end());
    Eigen::MatrixXd cost(active.size(), free.size());
    for (std::size_t a = 0; a < active.size(); ++a) {
      const Eigen::Vector3d predicted = active[a].filter.Predict(link);
      const double gate = std::min(
          link.max_gate_mm, link.gate_mm + link.gate_growth_mm_per_frame * active[a].filter.miss);
      for (std::size_t k = 0; k < free.size(); ++k) {
        const double d = (points[f][free[k]] - predicted).norm() / gate;
        cost(a, k) = d < 1.0 ? d * d : kInf;
      }
    }
    const std::vector<int> assigned = SolveAssignment(cost, kInf, 0.5);
    std::vector<char> used(free.size(), 0);
    for (std::size_t a = 0; a < active.size(); ++a) {
      const int k = assigned[a];
      if (k < 0) {
        ++active[a].filter.miss;
        continue;
      }
      used[k] = 1;
      const int j = free[k];
      active[a].filter.Update(points[f][j], link);
      tracklets[active[a].id].frames.push_back(f);
      tracklets[active[a].id].point.push_back(j);
    }
    for (std::size_t k = 0; k < free.size(); ++k) {
      if (used[k]) continue;
      Candidate c;
      c.frames.push_back(f);
      c.point.push_back(free[k]);
      tracklets.push_back(std::move(c));
      Active a{static_cast<int>(tracklets.size()) - 1, Filter()};
      a.filter.last = points[f][free[k]];
      active.push_back(a);
    }
  }
  return tracklets;
}

// Partners of each marker from the frames where both were observed.
std::vector<std::vector<Partner>> LearnPartners(
    const std::vector<std::vector<Eigen::Vector3d>>& points,
    const std::vector<std::vector<int>>& assigned, const ReidentificationOptions& options,
    int* pairs) {
  const int m = static_cast<int>(assigned.size());
  std::vector<std::vector<Partner>> partners(m);
  *pairs = 0;
  std::vector<double> d, dev;
  for (int a = 0; a < m; ++a) {
    for (int b = a + 1; b < m; ++b) {
      d.clear();
      for (std::size_t f = 0; f < points.size(); ++f) {
        const int ja = assigned[a][f], jb = assigned[b][f];
        if (ja >= 0 && jb >= 0) d.push_back((points[f][ja] - points[f][jb]).norm());
      }
      if (static_cast<int>(d.size()) < options.min_pair_frames) continue;
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      const double median = d[d.size() / 2];
      dev.resize(d.size());
      for (std::size_t k = 0; k < d.size(); ++k) dev[k] = std::abs(d[k] - median);
      const std::size_t p90 = std::min(dev.size() - 1, dev.size() * 9 / 10);
      std::nth_element(dev.begin(), dev.begin() + p90, dev.end());
      const double spread = dev[p90];
      if (spread > options.rigid_spread_mm) continue;
      const double tolerance =
          std::max(options.min_tolerance_mm, options.tolerance_factor * spread);
      partners[a].push_back({b, median, spread, tolerance});
      partners[b].push_back({a, median, spread, tolerance});
      ++*pairs;
    }
  }
  return partners;
}

Evidence Evaluate(const std::vector<std::vector<Eigen::Vector3d>>& points, const Candidate& c,
                  int marker, const std::vector<std::vector<int>>& assigned,
                  const std::vector<Partner>& partners, const ReidentificationOptions& options) {
  const int min_partner_checks = std::max(3, options.min_checks / 4);
  const double min_tolerance_mm = options.min_tolerance_mm;
  Evidence e;
  for (int f : c.frames) {
    if (assigned[marker][f] >= 0) {
      e.overlaps = true;
      return e;
    }
  }
  std::vector<double> residuals;
  for (const Partner& p : partners) {
    residuals.clear();
    for (std::size_t k = 0; k < c.frames.size(); ++k) {
      const int f = c.frames[k];
      const int j = assigned[p.marker][f];
      if (j < 0) continue;
      const double r = (points[f][c.point[k]] - points[f][j]).norm() - p.median_mm;
      residuals.push_back(r);
      ++e.checks;
      e.passes += std::abs(r) <= p.tolerance_mm;
    }
    if (static_cast<int>(residuals.size()) < min_partner_checks) continue;
    // Over many frames the noise averages out: the candidate's median distance to the partner
    // must be the learnt one, to within the pair's spread (a neighbour at a similar distance
    // passes most single-frame checks, not this one).
    std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2, residuals.end());
    const double median = residuals[residuals.size() / 2];
    if (std::abs(median) <= std::max(min_tolerance_mm, p.spread_mm)) {
      ++e.partners;
    } else {
      ++e.disagreeing;
    }
  }
  return e;
}

// Enough checks, and at least one partner seen in enough of the candidate's frames for a verdict.
bool Decisive(const Evidence& e, const ReidentificationOptions& o) {
  return !e.overlaps && e.checks >= o.min_checks && e.partners + e.disagreeing >= 1;
}

bool Fits(const Evidence& e, const ReidentificationOptions& o) {
  return Decisive(e, o) && e.passes >= o.min_pass_share * e.checks && e.partners > e.disagreeing &&
         e.partners >= o.min_partners;
}

// The tracker's own hypothesis is undone only against clear evidence: most single-frame checks
// fail and more partners disagree than agree (pairs learnt over a short window may not be rigid
// over the whole recording, e.g. lips against the head at rest).
bool Contradicts(const Evidence& e, const ReidentificationOptions& o) {
  return Decisive(e, o) && e.passes < o.min_pass_share * e.checks && e.disagreeing > e.partners;
}

bool Overlap(const Candidate& a, const Candidate& b) {
  if (a.frames.back() < b.frames.front() || b.frames.back() < a.frames.front()) return false;
  std::size_t i = 0, j = 0;
  while (i < a.frames.size() && j < b.frames.size()) {
    if (a.frames[i] == b.frames[j]) return true;
    if (a.frames[i] < b.frames[j]) {
      ++i;
    } else {
      ++j;
    }
  }
  return false;
}

// Whether the candidate continues one of the marker's runs: it starts (or ends) within
// `max_bridge_frames` unseen frames of an observation of the marker, near where that run's motion
// leads (twice the widest gate: the tracker itself did not link them).
bool Continues(const std::vector<std::vector<Eigen::Vector3d>>& points, const Candidate& c,
               const std::vector<int>& observed, const TrackletLinkOptions& link) {
  const int frames = static_cast<int>(observed.size());
  for (int direction : {-1, +1}) {
    const int end = direction < 0 ? c.frames.front() : c.frames.back();
    const int end_point = direction < 0 ? c.point.front() : c.point.back();
    for (int g = 0; g <= link.max_bridge_frames; ++g) {
      const int f0 = end + direction * (g + 1);
      if (f0 < 0 || f0 >= frames) break;
      if (observed[f0] < 0) continue;
      const Eigen::Vector3d& x0 = points[f0][observed[f0]];
      Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // per frame, towards the candidate
      for (int h = 1; h <= link.max_bridge_frames + 1; ++h) {
        const int f1 = f0 - direction * h;
        if (f1 < 0 || f1 >= frames) break;
        if (observed[f1] >= 0) {
          velocity = (x0 - points[f1][observed[f1]]) / h;
          break;
        }
      }
      const int ahead = std::min(g + 1, std::max(1, link.max_extrapolation_frames));
      const Eigen::Vector3d predicted = x0 + velocity * ahead;
      if ((points[end][end_point] - predicted).norm() <= 2.0 * link.max_gate_mm) return true;
      break;  // the nearest observation on this side decides it
    }
  }
  return false;
}

void Accept(const Candidate& c, int marker, std::vector<std::vector<int>>* assigned) {
  for (std::size_t k = 0; k < c.frames.size(); ++k) (*assigned)[marker][c.frames[k]] = c.point[k];
}

}  // namespace

bool ReidentificationOptions::Check() const {
  return rigid_spread_mm > 0 && min_pair_frames >= 2 && min_tolerance_mm > 0 &&
         tolerance_factor >= 0 && min_checks >= 1 && min_pass_share > 0 && min_pass_share <= 1 &&
         min_partners >= 1 && min_tracklet_frames >= 1;
}

std::map<std::string, std::string> ReidentificationOptions::ToMap() const {
  return {{"enabled", OptionValue(enabled)},
          {"rigid_spread_mm", OptionValue(rigid_spread_mm)},
          {"min_pair_frames", OptionValue(min_pair_frames)},
          {"min_tolerance_mm", OptionValue(min_tolerance_mm)},
          {"tolerance_factor", OptionValue(tolerance_factor)},
          {"min_checks", OptionValue(min_checks)},
          {"min_pass_share", OptionValue(min_pass_share)},
          {"min_partners", OptionValue(min_partners)},
          {"min_tracklet_frames", OptionValue(min_tracklet_frames)}};
}

namespace {

using FramePoints = std::vector<std::vector<Eigen::Vector3d>>;
using Assignment = std::vector<std::vector<int>>;  // [marker][frame]: point index, -1 unseen

// 1. The tracker's runs: those through the labelled frame are trusted (assigned), the others are
// candidates hinting at their marker; every point they hold is marked taken.
std::vector<Candidate> SplitRuns(const Assignment& point_of, int label_frame,
                                 const TrackletLinkOptions& link, Assignment* assigned,
                                 std::vector<std::vector<char>>* taken) {
  std::vector<Candidate> candidates;
  for (int i = 0; i < static_cast<int>(point_of.size()); ++i) {
    const std::vector<int>& obs = point_of[i];
    for (const auto& [first, last] : ObservedRuns(obs, link.max_bridge_frames)) {
      const bool trusted = first <= label_frame && label_frame <= last;
      Candidate c;
      c.hint = i;
      for (int f = first; f <= last; ++f) {
        if (obs[f] < 0) continue;
        (*taken)[f][obs[f]] = 1;
        if (trusted) {
          (*assigned)[i][f] = obs[f];
        } else {
          c.frames.push_back(f);
          c.point.push_back(obs[f]);
        }
      }
      if (!trusted) candidates.push_back(std::move(c));
    }
  }
  return candidates;
}

// Per candidate, the markers it fits; a candidate whose hint the partners contradict loses it
// (*changed then).
std::vector<std::vector<int>> FittingMarkers(const FramePoints& points,
                                             std::vector<Candidate>* candidates,
                                             const Assignment& assigned,
                                             const std::vector<std::vector<Partner>>& partners,
                                             const ReidentificationOptions& options,
                                             ReidentificationSummary* summary, bool* changed) {
  const int m = static_cast<int>(assigned.size());
  std::vector<std::vector<int>> fits(candidates->size());
  for (std::size_t c = 0; c < candidates->size(); ++c) {
    Candidate& cand = (*candidates)[c];
    if (!cand.open) continue;
    for (int i = 0; i < m; ++i) {
      const Evidence e = Evaluate(points, cand, i, assigned, partners[i], options);
      if (Fits(e, options)) {
        fits[c].push_back(i);
      } else if (i == cand.hint && Contradicts(e, options)) {
        // The tracker's hypothesis, contradicted by the partners: an anonymous candidate now.
        Log().debug(
            "re-identification: marker {}'s run of frames {}-{} rejected: {} of {} distance "
            "checks pass, {} partners agree, {} disagree",
            i, cand.frames.front(), cand.frames.back(), e.passes, e.checks, e.partners,
            e.disagreeing);
        cand.hint = -1;
        ++summary->rejected_runs;
        *changed = true;
      }
    }
  }
  return fits;
}

// The marker candidate c is given, or -1 when ambiguous. A candidate that fits one marker is
// given it unless another candidate in the same frames fits it too; then, or when it fits several
// markers, only the continuation of the marker's own run (Continues) is, provided no competitor
// continues it as well.
int UniqueMarker(const FramePoints& points, const std::vector<Candidate>& candidates,
                 const std::vector<std::vector<int>>& fits, std::size_t c,
                 const Assignment& assigned, const TrackletLinkOptions& link) {
  int i = fits[c][0];
  bool continues = Continues(points, candidates[c], assigned[i], link);
  bool unique = true;
  if (fits[c].size() > 1) {
    int continued = 0;
    for (int k : fits[c]) {
      if (Continues(points, candidates[c], assigned[k], link)) {
        i = k;
        ++continued;
      }
    }
    unique = continued == 1;
    continues = true;
  }
  for (std::size_t o = 0; o < candidates.size() && unique; ++o) {
    if (o == c || !candidates[o].open) continue;
    if (std::find(fits[o].begin(), fits[o].end(), i) != fits[o].end() &&
        Overlap(candidates[c], candidates[o])) {
      unique = continues && !Continues(points, candidates[o], assigned[i], link);
    }
  }
  // Decisions of this round may have taken the marker's frames since `fits` was computed.
  for (int f : candidates[c].frames) unique = unique && assigned[i][f] < 0;
  return unique ? i : -1;
}

// One round's decisions: each open candidate with a unique marker is given it. True when any was.
bool DecideRound(const FramePoints& points, const std::vector<std::vector<int>>& fits,
                 const TrackletLinkOptions& link, std::vector<Candidate>* candidates,
                 Assignment* assigned, ReidentificationSummary* summary) {
  bool changed = false;
  summary->ambiguous = 0;
  for (std::size_t c = 0; c < candidates->size(); ++c) {
    if (!(*candidates)[c].open || fits[c].empty()) continue;
    const int i = UniqueMarker(points, *candidates, fits, c, *assigned, link);
    Candidate& cand = (*candidates)[c];
    if (i < 0) {
      Log().debug(
          "re-identification: frames {}-{} left unlabelled as ambiguous: they fit {} "
          "marker(s), or another candidate in the same frames fits theirs",
          cand.frames.front(), cand.frames.back(), fits[c].size());
      ++summary->ambiguous;
      continue;
    }
    Log().debug("re-identification: frames {}-{} ({} observed) given marker {}{}",
                cand.frames.front(), cand.frames.back(), cand.frames.size(), i,
                cand.hint == i ? " (verified)" : "");
    Accept(cand, i, assigned);
    cand.open = false;
    changed = true;
    if (cand.hint == i) {
      ++summary->verified_runs;
    } else {
      ++summary->reidentified;
      summary->reidentified_frames += static_cast<long>(cand.frames.size());
    }
  }
  return changed;
}

// 5. The tracker's remaining hint runs, not contradicted, are kept unless they fit another
// marker or another candidate in the same frames fits their marker as well.
void KeepRemainingHints(const FramePoints& points,
                        const std::vector<std::vector<Partner>>& partners,
                        const ReidentificationOptions& options, std::vector<Candidate>* candidates,
                        Assignment* assigned, ReidentificationSummary* summary) {
  const int m = static_cast<int>(assigned->size());
  for (std::size_t c = 0; c < candidates->size(); ++c) {
    Candidate& cand = (*candidates)[c];
    if (!cand.open || cand.hint < 0) continue;
    const int h = cand.hint;
    const Evidence e = Evaluate(points, cand, h, *assigned, partners[h], options);
    if (e.overlaps || Contradicts(e, options)) continue;
    bool other = false;
    for (int i = 0; i < m && !other; ++i) {
      other = i != h && Fits(Evaluate(points, cand, i, *assigned, partners[i], options), options);
    }
    for (std::size_t o = 0; o < candidates->size() && !other; ++o) {
      other = o != c && (*candidates)[o].open && Overlap(cand, (*candidates)[o]) &&
              Fits(Evaluate(points, (*candidates)[o], h, *assigned, partners[h], options), options);
    }
    if (other) continue;
    Accept(cand, h, assigned);
    cand.open = false;
    ++(Fits(e, options) ? summary->verified_runs : summary->unverified_runs);
  }
}

}  // namespace

void Reidentify(const std::vector<std::vector<Eigen::Vector3d>>& points, int label_frame,
                const TrackletLinkOptions& link, const ReidentificationOptions& options,
                std::vector<std::vector<int>>* point_of, ReidentificationSummary* summary) {
  *summary = ReidentificationSummary();
  const int m = static_cast<int>(point_of->size());
  const int frames = static_cast<int>(points.size());
  Assignment assigned(m, std::vector<int>(frames, -1));
  std::vector<std::vector<char>> taken(frames);
  for (int f = 0; f < frames; ++f) taken[f].assign(points[f].size(), 0);
  std::vector<Candidate> candidates = SplitRuns(*point_of, label_frame, link, &assigned, &taken);
  // 3. Tracklets of the points no marker took.
  for (Candidate& c : BuildTracklets(points, taken, link)) {
    if (static_cast<int>(c.frames.size()) < options.min_tracklet_frames) continue;
    candidates.push_back(std::move(c));
    ++summary->tracklets;
  }
  // 4. Decisions, repeated while they change the observations.
  std::vector<std::vector<Partner>> partners;
  for (int round = 0; round < kMaxRounds; ++round) {
    partners = LearnPartners(points, assigned, options, &summary->rigid_pairs);
    bool changed = false;
    const std::vector<std::vector<int>> fits =
        FittingMarkers(points, &candidates, assigned, partners, options, summary, &changed);
    changed = DecideRound(points, fits, link, &candidates, &assigned, summary) || changed;
    if (!changed) break;
  }
  KeepRemainingHints(points, partners, options, &candidates, &assigned, summary);
  *point_of = std::move(assigned);
}

}  // namespace labial
