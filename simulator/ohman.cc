#include "simulator/ohman.h"

#include <algorithm>
#include <cmath>

#include "simulator/random.h"

namespace labial::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// 0 before u = 0, 1 after u = 1, a raised cosine between.
double RaisedCosine(double u) { return 0.5 - 0.5 * std::cos(kPi * std::clamp(u, 0.0, 1.0)); }

bool IsAnchor(const ArticulatorySegment& s) { return s.phone.kind != PhoneClass::Kind::kConsonant; }

// The vowel-to-vowel movement of one parameter: the first anchor's value plus, for each pair of
// consecutive anchors, the step between them along a raised cosine from onset to offset
// (overlapping transitions add up).
struct VowelMovement {
  double initial = 0.0;
  struct Transition {
    double onset_s, offset_s, step_mm;
  };
  std::vector<Transition> transitions;

  double At(double t) const {
    double v = initial;
    for (const Transition& tr : transitions) {
      if (t <= tr.onset_s) break;  // onsets increase
      v += tr.step_mm * RaisedCosine((t - tr.onset_s) / (tr.offset_s - tr.onset_s));
    }
    return v;
  }
};

// One consonant's gesture on one parameter: s += k(t) w (c - s).
struct ConsonantGesture {
  double rise_start_s, onset_s, offset_s, fall_end_s;  // k: 0 -> 1 -> 1 -> 0
  double target_mm, weight;

  double K(double t) const {
    if (t <= rise_start_s || t >= fall_end_s) return 0.0;
    if (t < onset_s) return RaisedCosine((t - rise_start_s) / (onset_s - rise_start_s));
    if (t <= offset_s) return 1.0;
    return 1.0 - RaisedCosine((t - offset_s) / (fall_end_s - offset_s));
  }
};

struct ParamPlan {
  VowelMovement vowel;
  std::vector<ConsonantGesture> consonants;  // in time order
  double damping_per_s = 0.0;

  // The commanded value s(t).
  double Command(double t) const {
    double s = vowel.At(t);
    for (const ConsonantGesture& c : consonants) {
      const double k = c.K(t);
      if (k > 0.0) s += k * c.weight * (c.target_mm - s);
    }
    return s;
  }
};

// The vowel-to-vowel movement of parameter p: anchor targets (vowels with token variability,
// pauses at rest) and transitions timed by the speaker's strategy.
VowelMovement PlanVowelMovement(const std::vector<ArticulatorySegment>& segs,
                                const std::vector<PhoneTargets>& targets, int p,
                                const Speaker& speaker, const ArticulationOptions& options,
                                Rng* rng, std::vector<Gesture>* gestures) {
  VowelMovement m;
  int prev_anchor = -1;
  double prev_value = 0.0;
  int prev_constraining = -1;
  double prev_onset = -1e9;
  for (int k = 0; k < static_cast<int>(segs.size()); ++k) {
    const ArticulatorySegment& seg = segs[k];
    if (!IsAnchor(seg)) {
      if (targets[k][p].constrains) prev_constraining = k;
      continue;
    }
    double value = targets[k][p].value_mm;
    double onset = internal::GestureOnset(segs, prev_constraining, k, speaker);
    if (options.variability && seg.phone.kind != PhoneClass::Kind::kSilence) {
      value += rng->Normal(0.0, speaker.target_sd_mm[p]);
      onset += rng->Normal(0.0, speaker.onset_sd_s);
    }
    if (prev_anchor < 0) {
      m.initial = value;
    } else {
      onset = std::max(onset, prev_onset + 0.005);
      const double reach = seg.start_s + speaker.reach_fraction * (seg.end_s - seg.start_s);
      const double offset = std::max(reach, onset + 0.02);
      m.transitions.push_back({onset, offset, value - prev_value});
      Gesture g;
      g.segment = k;
      g.onset_s = onset;
      g.offset_s = offset;
      g.target_mm = value;
      g.weight = 0.0;
      gestures->push_back(g);
      prev_onset = onset;
    }
    prev_anchor = k;
    prev_value = value;
    prev_constraining = k;
  }
  return m;
}

// Consonant gestures of parameter p, with their k(t) timing and target variability.
std::vector<ConsonantGesture> PlanConsonants(const std::vector<ArticulatorySegment>& segs,
                                             const std::vector<PhoneTargets>& targets, int p,
                                             const Speaker& speaker,
                                             const ArticulationOptions& options, Rng* rng,
                                             std::vector<Gesture>* gestures) {
  std::vector<ConsonantGesture> out;
  const OhmanParams& o = speaker.ohman;
  for (int k = 0; k < static_cast<int>(segs.size()); ++k) {
    const ArticulatorySegment& seg = segs[k];
    const ParamTarget& t = targets[k][p];
    if (IsAnchor(seg) || !t.constrains || o.coarticulation[p] <= 0.0) continue;
    ConsonantGesture c;
    double rise = o.consonant_rise_s, fall = o.consonant_fall_s, shift = 0.0;
    c.target_mm = t.value_mm;
    if (options.variability) {
      c.target_mm += rng->Normal(0.0, speaker.target_sd_mm[p]);
      shift = rng->Normal(0.0, speaker.onset_sd_s);
      rise *= std::max(0.5, 1.0 + rng->Normal(0.0, speaker.stiffness_sd));
      fall *= std::max(0.5, 1.0 + rng->Normal(0.0, speaker.stiffness_sd));
    }
    c.onset_s = seg.start_s + shift;
    c.rise_start_s = c.onset_s - rise;
    c.offset_s = std::max(seg.end_s + shift, c.onset_s + 0.005);
    c.fall_end_s = c.offset_s + fall;
    c.weight = o.coarticulation[p];
    out.push_back(c);
    Gesture g;
    g.segment = k;
    g.onset_s = c.rise_start_s;
    g.offset_s = c.fall_end_s;
    g.target_mm = c.target_mm;
    g.weight = c.weight;
    gestures->push_back(g);
  }
  return out;
}

}  // namespace

Articulation ArticulateOhman(const std::vector<ArticulatorySegment>& segs, const Speaker& speaker,
                             const ArticulationOptions& options, std::uint64_t seed) {
  internal::CheckSegments(segs);
  Rng rng(seed);
  std::vector<PhoneTargets> targets(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) targets[i] = speaker.Targets(segs[i].phone);

  Articulation out;
  std::array<ParamPlan, kNumLabialParams> plans;
  for (int p = 0; p < kNumLabialParams; ++p) {
    ParamPlan& plan = plans[p];
    plan.vowel = PlanVowelMovement(segs, targets, p, speaker, options, &rng, &out.gestures[p]);
    plan.consonants = PlanConsonants(segs, targets, p, speaker, options, &rng, &out.gestures[p]);
    plan.damping_per_s = speaker.ohman.damping_per_s[p];
    if (options.variability) {
      plan.damping_per_s *= std::max(0.5, 1.0 + rng.Normal(0.0, speaker.stiffness_sd));
    }
    std::stable_sort(out.gestures[p].begin(), out.gestures[p].end(),
                     [](const Gesture& a, const Gesture& b) { return a.onset_s < b.onset_s; });
  }

  // Second-order damping of the commanded trajectory, exact per substep with the command at
  // the substep's midpoint.
  const double t0 = segs.front().start_s;
  const Eigen::Index frames = internal::FrameCount(segs, options.rate_hz);
  out.params.rate_hz = options.rate_hz;
  out.params.start_s = t0;
  out.params.values.resize(frames, kNumLabialParams);
  const double dt = 1.0 / (options.rate_hz * options.substeps);
  for (int p = 0; p < kNumLabialParams; ++p) {
    const ParamPlan& plan = plans[p];
    double x = plan.Command(t0);
    double v = 0.0;
    out.params.values(0, p) = x;
    for (Eigen::Index f = 1; f < frames; ++f) {
      const double start = t0 + static_cast<double>(f - 1) / options.rate_hz;
      for (int s = 0; s < options.substeps; ++s) {
        const double t = start + (s + 0.5) * dt;
        internal::DampedStep(plan.Command(t), plan.damping_per_s, dt, &x, &v);
      }
      out.params.values(f, p) = x;
    }
  }
  internal::ApplyCouplingAndContact(speaker, &out.params);
  return out;
}

}  // namespace labial::sim
