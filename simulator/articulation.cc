#include "simulator/articulation.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "simulator/gestural.h"
#include "simulator/ohman.h"
#include "simulator/random.h"

namespace labial::sim {

bool ArticulationOptions::Check() const { return rate_hz > 0 && substeps >= 1; }

namespace internal {

double GestureOnset(const std::vector<ArticulatorySegment>& segs, int j, int k,
                    const Speaker& speaker) {
  const double on = segs[k].start_s;
  if (j < 0) return std::max(segs.front().start_s, on - speaker.lead_s);
  const double prev_end = segs[j].end_s;
  const double prev_centre = 0.5 * (segs[j].start_s + segs[j].end_s);
  double t = on;
  switch (speaker.strategy) {
    case Strategy::kTimeLocked:
      t = on - speaker.lead_s;
      break;
    case Strategy::kLookAhead:
      t = prev_end - speaker.look_ahead_s;
      break;
    case Strategy::kExpansionist:
      t = on - std::max(speaker.lead_s, speaker.expansion * (on - prev_end));
      break;
  }
  return std::clamp(t, prev_centre, on);
}

void DampedStep(double target, double w, double dt, double* x, double* v) {
  const double e0 = *x - target;
  const double a = *v + w * e0;
  const double decay = std::exp(-w * dt);
  *x = target + (e0 + a * dt) * decay;
  *v = (*v - w * a * dt) * decay;
}

void CheckSegments(const std::vector<ArticulatorySegment>& segs) {
  if (segs.empty()) throw DataError("articulation: no segments");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (!(segs[i].end_s > segs[i].start_s)) {
      throw DataError(fmt::format("articulation: segment {} '{}' has end {} <= start {}", i,
                                  segs[i].symbol, segs[i].end_s, segs[i].start_s));
    }
    if (i > 0 && std::abs(segs[i].start_s - segs[i - 1].end_s) > 1e-9) {
      throw DataError(
          fmt::format("articulation: segment {} '{}' starts at {} but the previous ends at {}", i,
                      segs[i].symbol, segs[i].start_s, segs[i - 1].end_s));
    }
  }
}

Eigen::Index FrameCount(const std::vector<ArticulatorySegment>& segs, double rate_hz) {
  const double t0 = segs.front().start_s;
  const double t1 = segs.back().end_s;
  return static_cast<Eigen::Index>(std::floor((t1 - t0) * rate_hz + 1e-9)) + 1;
}

void ApplyCouplingAndContact(const Speaker& speaker, ParamTracks* params) {
  constexpr int kLA = static_cast<int>(LabialParam::kLA);
  constexpr int kPR = static_cast<int>(LabialParam::kPR);
  constexpr int kST = static_cast<int>(LabialParam::kST);
  for (Eigen::Index f = 0; f < params->values.rows(); ++f) {
    auto row = params->values.row(f);
    row(kST) -= speaker.st_per_pr * (row(kPR) - speaker.rest_mm[kPR]);
    row(kLA) = std::max(speaker.closure_mm, row(kLA));
  }
}

}  // namespace internal

namespace {

using internal::DampedStep;
using internal::GestureOnset;

// Per parameter, a gesture for each constraining phone, timed by the strategy, with the
// token-to-token variability drawn from `rng`.
std::array<std::vector<Gesture>, kNumLabialParams> TargetApproximationGestures(
    const std::vector<ArticulatorySegment>& segs, const Speaker& speaker,
    const ArticulationOptions& options, Rng* rng) {
  std::array<std::vector<Gesture>, kNumLabialParams> gestures;
  std::vector<PhoneTargets> targets(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) targets[i] = speaker.Targets(segs[i].phone);

  // Gestures per parameter, with token-to-token variability.
  for (int p = 0; p < kNumLabialParams; ++p) {
    int prev = -1;
    double prev_onset = -1e9;
    for (int k = 0; k < static_cast<int>(segs.size()); ++k) {
      const ParamTarget& t = targets[k][p];
      if (!t.constrains) continue;
      Gesture g;
      g.segment = k;
      g.onset_s = GestureOnset(segs, prev, k, speaker);
      g.target_mm = t.value_mm;
      g.stiffness_per_s = t.stiffness_per_s;
      const bool adapt = speaker.strategy != Strategy::kTimeLocked && prev >= 0 &&
                         segs[k].phone.kind != PhoneClass::Kind::kSilence;
      if (adapt) {
        // Look-ahead and expansionist movements spread over the time they have: about 98 % of
        // the way (w t = 6) by reach_fraction into the segment.
        const double reach = segs[k].start_s +
                             speaker.reach_fraction * (segs[k].end_s - segs[k].start_s) - g.onset_s;
        g.stiffness_per_s =
            std::clamp(6.0 / std::max(reach, 1e-3), speaker.min_stiffness_per_s, t.stiffness_per_s);
      }
      if (options.variability && segs[k].phone.kind != PhoneClass::Kind::kSilence) {
        g.target_mm += rng->Normal(0.0, speaker.target_sd_mm[p]);
        g.onset_s += rng->Normal(0.0, speaker.onset_sd_s);
        g.stiffness_per_s *= std::max(0.5, 1.0 + rng->Normal(0.0, speaker.stiffness_sd));
      }
      g.onset_s = std::max(g.onset_s, prev_onset + 0.005);
      prev_onset = g.onset_s;
      gestures[p].push_back(g);
      prev = k;
    }
  }
  return gestures;
}

Articulation ArticulateTargetApproximation(const std::vector<ArticulatorySegment>& segs,
                                           const Speaker& speaker,
                                           const ArticulationOptions& options, std::uint64_t seed) {
  Rng rng(seed);
  Articulation out;
  out.gestures = TargetApproximationGestures(segs, speaker, options, &rng);
  const double t0 = segs.front().start_s;
  const Eigen::Index frames = internal::FrameCount(segs, options.rate_hz);
  out.params.rate_hz = options.rate_hz;
  out.params.start_s = t0;
  out.params.values.resize(frames, kNumLabialParams);
  const double dt = 1.0 / (options.rate_hz * options.substeps);
  for (int p = 0; p < kNumLabialParams; ++p) {
    const auto& gs = out.gestures[p];
    double x = speaker.rest_mm[p];
    double v = 0.0;
    double target = speaker.rest_mm[p];
    double w = speaker.silence_stiffness_per_s;
    std::size_t next = 0;
    double t = t0;
    for (Eigen::Index f = 0; f < frames; ++f) {
      const double tf = t0 + static_cast<double>(f) / options.rate_hz;
      // Integrate from t to tf, switching gestures at their onsets.
      while (t < tf - 1e-12) {
        while (next < gs.size() && gs[next].onset_s <= t + 1e-12) {
          target = gs[next].target_mm;
          w = gs[next].stiffness_per_s;
          ++next;
        }
        double h = std::min(dt, tf - t);
        if (next < gs.size() && gs[next].onset_s < t + h) h = std::max(gs[next].onset_s - t, 1e-9);
        DampedStep(target, w, h, &x, &v);
        t += h;
      }
      while (next < gs.size() && gs[next].onset_s <= t + 1e-12) {
        target = gs[next].target_mm;
        w = gs[next].stiffness_per_s;
        ++next;
      }
      out.params.values(f, p) = x;
    }
  }
  internal::ApplyCouplingAndContact(speaker, &out.params);
  return out;
}

}  // namespace

Articulation Articulate(const std::vector<ArticulatorySegment>& segs, const Speaker& speaker,
                        const ArticulationOptions& options, std::uint64_t seed) {
  internal::CheckSegments(segs);
  switch (speaker.model) {
    case SpeakerModel::kTargetApproximation:
      return ArticulateTargetApproximation(segs, speaker, options, seed);
    case SpeakerModel::kOhman:
      return ArticulateOhman(segs, speaker, options, seed);
    case SpeakerModel::kGestural:
      return ArticulateGestural(segs, speaker, options, seed);
  }
  throw DataError("articulation: unknown speaker model");
}

}  // namespace labial::sim
