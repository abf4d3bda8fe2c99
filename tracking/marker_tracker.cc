#include "tracking/marker_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "core/error.h"
#include "core/io/fingerprint.h"
#include "core/log.h"
#include "core/numerics/smoothing_spline.h"
#include "tracking/assignment.h"
#include "tracking/rigid.h"

namespace labial {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Anchor triples tried per labelling frame (the largest template triangles first).
constexpr std::size_t kAnchorTriples = 8;

struct Labelling {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // template -> frame
  std::vector<int> point_of_marker;                        // -1 when not found
  int matched = 0;
  double rms = kInf;
};

// Assigns the posed template to the frame's points (gated) and refines the pose on the matches.
void ScoreHypothesis(const std::vector<Eigen::Vector3d>& points,
                     const std::vector<Eigen::Vector3d>& templ, const TrackerOptions& options,
                     Labelling* hypothesis) {
  const int m = static_cast<int>(templ.size());
  const int n = static_cast<int>(points.size());
  const double gate2 = options.template_gate_mm * options.template_gate_mm;
  for (int iteration = 0; iteration < 3; ++iteration) {
    Eigen::MatrixXd cost(m, n);
    for (int i = 0; i < m; ++i) {
      const Eigen::Vector3d p = hypothesis->pose * templ[i];
      for (int j = 0; j < n; ++j) {
        const double d2 = (points[j] - p).squaredNorm();
        cost(i, j) = d2 < gate2 ? d2 : kInf;
      }
    }
    hypothesis->point_of_marker = SolveAssignment(cost, kInf);
    int matched = 0;
    double sum = 0;
    Eigen::Matrix3Xd from(3, m), to(3, m);
    for (int i = 0; i < m; ++i) {
      const int j = hypothesis->point_of_marker[i];
      if (j < 0) continue;
      sum += cost(i, j);
      from.col(matched) = templ[i];
      to.col(matched) = points[j];
      ++matched;
    }
    hypothesis->matched = matched;
    hypothesis->rms = matched > 0 ? std::sqrt(sum / matched) : kInf;
    Eigen::Isometry3d refined;
    if (matched < 3 || !RigidAlign(from.leftCols(matched), to.leftCols(matched), &refined)) break;
    hypothesis->pose = refined;
  }
}

bool Better(const Labelling& a, const Labelling& b) {
  return a.matched != b.matched ? a.matched > b.matched : a.rms < b.rms;
}

Labelling LabelFrame(const std::vector<Eigen::Vector3d>& points,
                     const std::vector<Eigen::Vector3d>& templ, const std::vector<int>& anchors,
                     const TrackerOptions& options) {
  Labelling best;
  best.matched = 0;
  // Anchor triples: the largest triangles among the candidates, several of them, so that one
  // marker missing from the frame does not defeat the labelling.
  std::vector<int> pool = anchors;
  if (pool.size() < 3) {
    pool.resize(templ.size());
    for (std::size_t i = 0; i < templ.size(); ++i) pool[i] = static_cast<int>(i);
  }
  if (points.size() < 3) return best;
  struct Triple {
    double area;
    int a, b, c;
  };
  std::vector<Triple> triples;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    for (std::size_t j = i + 1; j < pool.size(); ++j) {
      for (std::size_t k = j + 1; k < pool.size(); ++k) {
        const double area =
            (templ[pool[j]] - templ[pool[i]]).cross(templ[pool[k]] - templ[pool[i]]).norm();
        if (area > 0) triples.push_back({area, pool[i], pool[j], pool[k]});
      }
    }
  }
  const std::size_t tries = std::min<std::size_t>(triples.size(), kAnchorTriples);
  std::partial_sort(triples.begin(), triples.begin() + static_cast<std::ptrdiff_t>(tries),
                    triples.end(),
                    [](const Triple& x, const Triple& y) { return x.area > y.area; });
  // Prefer triples of distinct markers: each marker in at most two of the tried triples.
  std::vector<int> uses(templ.size(), 0);
  const int n = static_cast<int>(points.size());
  const double tol = options.template_gate_mm;
  for (std::size_t t = 0, tried = 0; t < triples.size() && tried < tries; ++t) {
    const int a = triples[t].a, b = triples[t].b, c = triples[t].c;
    if (tried > 0 && (uses[a] >= 2 || uses[b] >= 2 || uses[c] >= 2)) continue;
    ++tried;
    ++uses[a];
    ++uses[b];
    ++uses[c];
    const double dab = (templ[a] - templ[b]).norm();
    const double dac = (templ[a] - templ[c]).norm();
    const double dbc = (templ[b] - templ[c]).norm();
    Eigen::Matrix3Xd from(3, 3), to(3, 3);
    from << templ[a], templ[b], templ[c];
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (j == i || std::abs((points[i] - points[j]).norm() - dab) > tol) continue;
        for (int k = 0; k < n; ++k) {
          if (k == i || k == j) continue;
          if (std::abs((points[i] - points[k]).norm() - dac) > tol ||
              std::abs((points[j] - points[k]).norm() - dbc) > tol) {
            continue;
          }
          to << points[i], points[j], points[k];
          Labelling h;
          if (!RigidAlign(from, to, &h.pose)) continue;
          ScoreHypothesis(points, templ, options, &h);
          if (Better(h, best)) best = h;
        }
      }
    }
    if (best.matched == static_cast<int>(templ.size())) break;
  }
  return best;
}

struct TrackState {
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // mm per frame
  int miss = 0;                                        // frames unseen since `last`
  bool known = false;
  bool has_velocity = false;
};

}  // namespace

bool TrackerOptions::Check() const {
  return template_gate_mm > 0 && label_search_frames >= 1 && gate_mm > 0 &&
         gate_growth_mm_per_frame >= 0 && max_gate_mm >= gate_mm && max_extrapolation_frames >= 0 &&
         max_fill_gap_s >= 0 && fill_context_frames >= 2 && position_gain > 0 &&
         position_gain <= 1 && velocity_gain >= 0 && velocity_gain <= 1 && reidentification.Check();
}

std::map<std::string, std::string> TrackerOptions::ToMap() const {
  std::map<std::string, std::string> map = {
      {"template_gate_mm", OptionValue(template_gate_mm)},
      {"label_search_frames", OptionValue(label_search_frames)},
      {"gate_mm", OptionValue(gate_mm)},
      {"gate_growth_mm_per_frame", OptionValue(gate_growth_mm_per_frame)},
      {"max_gate_mm", OptionValue(max_gate_mm)},
      {"max_extrapolation_frames", OptionValue(max_extrapolation_frames)},
      {"position_gain", OptionValue(position_gain)},
      {"velocity_gain", OptionValue(velocity_gain)},
      {"max_fill_gap_s", OptionValue(max_fill_gap_s)},
      {"fill_context_frames", OptionValue(fill_context_frames)}};
  for (const auto& [name, value] : reidentification.ToMap()) {
    map.emplace("reidentification." + name, value);
  }
  return map;
}

std::string TrackingSummary::BriefReport() const {
  std::ostringstream out;
  const long total = static_cast<long>(num_frames) * num_markers;
  out << num_markers << " markers x " << num_frames << " frames: " << marker_frames_observed
      << " observed (" << (total > 0 ? 100.0 * marker_frames_observed / total : 0.0) << " %), "
      << marker_frames_filled << " filled, " << marker_frames_missing << " missing; " << gaps.size()
      << " gaps; " << reacquisitions << " reacquisitions, " << identity_changes
      << " identity changes; re-identification: " << reidentification.rigid_pairs
      << " rigid pairs, " << reidentification.verified_runs << " runs verified, "
      << reidentification.rejected_runs << " rejected, " << reidentification.reidentified
      << " tracklets re-identified (" << reidentification.reidentified_frames << " frames), "
      << reidentification.ambiguous << " ambiguous; labelled at frame " << label_frame << " ("
      << labelled_markers << " markers, rms " << label_rms_mm << " mm)";
  return out.str();
}

std::vector<MarkerGap> FillShortGaps(MarkerTracks* tracks, const TrackerOptions& options) {
  std::vector<MarkerGap> gaps;
  const int frames = static_cast<int>(tracks->num_frames());
  const int max_fill =
      static_cast<int>(std::floor(options.max_fill_gap_s * tracks->rate_hz + 1e-9));
  for (int m = 0; m < static_cast<int>(tracks->num_markers()); ++m) {
    auto seen = [&](int f) { return std::isfinite(tracks->positions(f, 3 * m)); };
    int first = 0;
    while (first < frames && !seen(first)) ++first;
    if (first == frames) {
      if (frames > 0) gaps.push_back({m, 0, frames, false});
      continue;
    }
    int last = frames - 1;
    while (!seen(last)) --last;
    if (first > 0) gaps.push_back({m, 0, first, false});
    std::vector<MarkerGap> inner;
    for (int f = first; f <= last;) {
      if (seen(f)) {
        ++f;
        continue;
      }
      int g = f;
      while (!seen(g)) ++g;
      inner.push_back({m, f, g - f, false});
      f = g;
    }
    for (MarkerGap& gap : inner) {
      if (gap.num_frames <= max_fill) {
        // Context: observed frames on each side (measured values only, not filled ones).
        std::vector<int> context;
        for (int f = gap.first_frame - 1, n = 0; f >= first && n < options.fill_context_frames;
             --f) {
          if (seen(f)) {
            context.push_back(f);
            ++n;
          }
        }
        std::reverse(context.begin(), context.end());
        for (int f = gap.first_frame + gap.num_frames, n = 0;
             f <= last && n < options.fill_context_frames; ++f) {
          if (seen(f)) {
            context.push_back(f);
            ++n;
          }
        }
        Eigen::VectorXd x(context.size());
        for (std::size_t i = 0; i < context.size(); ++i) x[i] = context[i] / tracks->rate_hz;
        Eigen::MatrixXd fill(gap.num_frames, 3);
        bool ok = true;
        for (int k = 0; k < 3 && ok; ++k) {
          Eigen::VectorXd y(context.size());
          for (std::size_t i = 0; i < context.size(); ++i) {
            y[i] = tracks->positions(context[i], 3 * m + k);
          }
          try {
            const SmoothingSpline spline =
                SmoothingSpline::Fit(x, y, Eigen::VectorXd(), SmoothingSplineOptions());
            for (int f = 0; f < gap.num_frames; ++f) {
              fill(f, k) = spline.Evaluate((gap.first_frame + f) / tracks->rate_hz);
            }
          } catch (const std::exception& e) {
            Log().warn("marker {}: gap at frame {} not filled: {}", tracks->names[m],
                       gap.first_frame, e.what());
            ok = false;
          }
        }
        if (ok && fill.allFinite()) {
          tracks->positions.block(gap.first_frame, 3 * m, gap.num_frames, 3) = fill;
          gap.filled = true;
        }
      }
      gaps.push_back(gap);
    }
    if (last < frames - 1) gaps.push_back({m, last + 1, frames - 1 - last, false});
  }
  return gaps;
}

namespace {

using FramePoints = std::vector<std::vector<Eigen::Vector3d>>;
// point_of[marker][frame]: the index of the marker's point in that frame, -1 when unseen.
using PointOf = std::vector<std::vector<int>>;

// 1. Labelling: the best frame among the first label_search_frames where the template matches
// (all markers, else the most); throws DataError when none matches.
int FindLabelFrame(const FramePoints& points,
                   const std::vector<Eigen::Vector3d>& template_positions,
                   const std::vector<int>& anchor_markers, const TrackerOptions& options,
                   Labelling* label) {
  const int num_frames = static_cast<int>(points.size());
  const int m = static_cast<int>(template_positions.size());
  int label_frame = -1;
  const int search = std::min(num_frames, options.label_search_frames);
  for (int f = 0; f < search; ++f) {
    Labelling l = LabelFrame(points[f], template_positions, anchor_markers, options);
    if (l.matched >= 3 && (label_frame < 0 || Better(l, *label))) {
      *label = l;
      label_frame = f;
      if (l.matched == m) break;
    }
  }
  if (label_frame < 0) {
    throw DataError("labelling failed: the marker template matches no frame among the first " +
                    std::to_string(search) + " (template gate " +
                    std::to_string(options.template_gate_mm) + " mm)");
  }
  return label_frame;
}

// Every marker's state at the labelled frame (its point there, or where the aligned template
// puts it), its point recorded in *point_of; the frame's points left unassigned counted.
std::vector<TrackState> InitialStates(const std::vector<Eigen::Vector3d>& label_points,
                                      int label_frame, const Labelling& label,
                                      const std::vector<Eigen::Vector3d>& template_positions,
                                      double rate_hz, const TrackerOptions& options,
                                      PointOf* point_of, TrackingSummary* s) {
  const int m = static_cast<int>(template_positions.size());
  std::vector<char> taken_label(label_points.size(), 0);
  std::vector<TrackState> initial(m);
  for (int i = 0; i < m; ++i) {
    const int j = label.point_of_marker[i];
    if (j >= 0) {
      initial[i].last = label_points[j];
      initial[i].known = true;
      taken_label[j] = 1;
      (*point_of)[i][label_frame] = j;
    } else {
      // Not seen: expected where the aligned template puts it, with a wide gate.
      initial[i].last = label.pose * template_positions[i];
      // Unseen beyond the filled gaps: its first observation restarts the filter there.
      initial[i].miss = std::max(options.max_extrapolation_frames,
                                 static_cast<int>(std::floor(options.max_fill_gap_s * rate_hz))) +
                        1;
      initial[i].known = true;
    }
  }
  for (char t : taken_label) s->unassigned_points += t ? 0 : 1;
  return initial;
}

// A marker's state after it was seen at z.
void Observe(const Eigen::Vector3d& z, int max_fill, const TrackerOptions& options, TrackState* t) {
  if (t->miss > max_fill) {
    // Too long unseen for continuity to vouch for the velocity: restart the filter.
    t->last = z;
    t->velocity = Eigen::Vector3d::Zero();
    t->has_velocity = false;
  } else if (!t->has_velocity) {
    // Second observation: the velocity is measured directly (a fast marker, e.g. a foot
    // in gait, is lost at once while a zero velocity is filtered up).
    t->velocity = (z - t->last) / (t->miss + 1);
    t->last = z;
    t->has_velocity = true;
  } else {
    // Alpha-beta filter: the prediction corrected by the innovation, so that one noisy
    // point (a two-view triangulation) does not throw the next predictions off.
    const int ahead = std::min(t->miss + 1, options.max_extrapolation_frames);
    const Eigen::Vector3d predicted = t->last + t->velocity * ahead;
    const Eigen::Vector3d innovation = z - predicted;
    t->last = predicted + options.position_gain * innovation;
    t->velocity += options.velocity_gain * innovation / (t->miss + 1);
  }
  t->miss = 0;
}

// One frame: the markers' predictions assigned to its points within their gates.
std::vector<int> AssignFrame(const std::vector<Eigen::Vector3d>& pts,
                             const std::vector<TrackState>& state, const TrackerOptions& options) {
  const int m = static_cast<int>(state.size());
  const int n = static_cast<int>(pts.size());
  Eigen::MatrixXd cost(m, n);
  for (int i = 0; i < m; ++i) {
    const TrackState& t = state[i];
    const int ahead = std::min(t.miss + 1, options.max_extrapolation_frames);
    const Eigen::Vector3d predicted = t.last + t.velocity * ahead;
    const double gate =
        std::min(options.max_gate_mm, options.gate_mm + options.gate_growth_mm_per_frame * t.miss);
    for (int j = 0; j < n; ++j) {
      const double d = (pts[j] - predicted).norm() / gate;
      cost(i, j) = d < 1.0 ? d * d : kInf;
    }
  }
  return SolveAssignment(cost, kInf, 0.5);
}

// 2. Frame to frame from the labelled frame, in the direction `step` (+1 forward, -1 back).
void TrackFrom(const FramePoints& points, int label_frame, int step, std::vector<TrackState> state,
               int max_fill, const TrackerOptions& options, PointOf* point_of) {
  const int num_frames = static_cast<int>(points.size());
  for (int f = label_frame + step; f >= 0 && f < num_frames; f += step) {
    const std::vector<int> assigned = AssignFrame(points[f], state, options);
    for (std::size_t i = 0; i < state.size(); ++i) {
      const int j = assigned[i];
      if (j < 0) {
        ++state[i].miss;
        continue;
      }
      Observe(points[f][j], max_fill, options, &state[i]);
      (*point_of)[i][f] = j;
    }
  }
}

// 3. Re-identification after long gaps, with the tracker's own gates and filter.
void ReidentifyAfterGaps(const FramePoints& points, int label_frame, int max_fill,
                         const TrackerOptions& options, PointOf* point_of, TrackingSummary* s) {
  TrackletLinkOptions link;
  link.gate_mm = options.gate_mm;
  link.gate_growth_mm_per_frame = options.gate_growth_mm_per_frame;
  link.max_gate_mm = options.max_gate_mm;
  link.max_extrapolation_frames = options.max_extrapolation_frames;
  link.max_bridge_frames = max_fill;
  link.position_gain = options.position_gain;
  link.velocity_gain = options.velocity_gain;
  Reidentify(points, label_frame, link, options.reidentification, point_of, &s->reidentification);
}

// The assigned points into the tracks; observed marker-frames and unassigned points counted.
void WriteObservations(const FramePoints& points, const PointOf& point_of, int label_frame,
                       MarkerTracks* tracks, TrackingSummary* s) {
  const int num_frames = static_cast<int>(points.size());
  for (int f = 0; f < num_frames; ++f) {
    std::vector<char> taken(points[f].size(), 0);
    for (std::size_t i = 0; i < point_of.size(); ++i) {
      const int j = point_of[i][f];
      if (j < 0) continue;
      taken[j] = 1;
      tracks->positions.block<1, 3>(f, 3 * static_cast<Eigen::Index>(i)) = points[f][j].transpose();
      ++s->marker_frames_observed;
    }
    if (f != label_frame) {
      for (char t : taken) s->unassigned_points += t ? 0 : 1;
    }
  }
}

// Reacquisitions (observations after unseen frames inside the observed span) and identity
// changes: re-identification's unverified runs, or without it every reacquisition after a gap
// longer than the filled ones.
void CountReacquisitions(const PointOf& point_of, int max_fill, const TrackerOptions& options,
                         TrackingSummary* s) {
  for (const std::vector<int>& frames : point_of) {
    int previous = -1;
    for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
      if (frames[f] < 0) continue;
      if (previous >= 0 && f - previous > 1) {
        ++s->reacquisitions;
        if (!options.reidentification.enabled && f - previous - 1 > max_fill) {
          ++s->identity_changes;
        }
      }
      previous = f;
    }
  }
  if (options.reidentification.enabled) {
    s->identity_changes = s->reidentification.unverified_runs;
  }
}

}  // namespace

MarkerTracks TrackMarkers(const std::vector<std::vector<Eigen::Vector3d>>& points,
                          const std::vector<std::string>& names,
                          const std::vector<Eigen::Vector3d>& template_positions,
                          const std::vector<int>& anchor_markers, double rate_hz,
                          const TrackerOptions& options, TrackingSummary* summary) {
  if (!options.Check()) throw UsageError("TrackMarkers: invalid TrackerOptions");
  if (names.size() != template_positions.size() || names.empty()) {
    throw UsageError("TrackMarkers: one template position per marker name is required");
  }
  const int num_frames = static_cast<int>(points.size());
  const int m = static_cast<int>(names.size());
  MarkerTracks tracks;
  tracks.rate_hz = rate_hz;
  tracks.frame = MarkerFrame::kWorld;
  tracks.names = names;
  tracks.positions = Eigen::MatrixXd::Constant(num_frames, 3 * m, kGap);
  TrackingSummary local;
  TrackingSummary* s = summary != nullptr ? summary : &local;
  *s = TrackingSummary();
  s->num_frames = num_frames;
  s->num_markers = m;
  if (num_frames == 0) return tracks;

  Labelling label;
  const int label_frame =
      FindLabelFrame(points, template_positions, anchor_markers, options, &label);
  s->label_frame = label_frame;
  s->labelled_markers = label.matched;
  s->label_rms_mm = label.rms;
  PointOf point_of(m, std::vector<int>(num_frames, -1));
  const std::vector<TrackState> initial = InitialStates(
      points[label_frame], label_frame, label, template_positions, rate_hz, options, &point_of, s);
  const int max_fill = static_cast<int>(std::floor(options.max_fill_gap_s * rate_hz + 1e-9));
  for (int step : {+1, -1})
    TrackFrom(points, label_frame, step, initial, max_fill, options, &point_of);
  if (options.reidentification.enabled) {
    ReidentifyAfterGaps(points, label_frame, max_fill, options, &point_of, s);
  }
  WriteObservations(points, point_of, label_frame, &tracks, s);
  CountReacquisitions(point_of, max_fill, options, s);
  // 4. Gaps.
  s->gaps = FillShortGaps(&tracks, options);
  for (const MarkerGap& g : s->gaps) {
    (g.filled ? s->marker_frames_filled : s->marker_frames_missing) += g.num_frames;
  }
  return tracks;
}

}  // namespace labial
