#include "simulator/gestural.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "simulator/random.h"

namespace labial::sim {
namespace {

constexpr int kTasks = kNumLabialParams;  // lip gap (LA - closure), PR, ST, JA
constexpr int kArticulators = 5;          // jaw, lower lip on the jaw, upper lip, PR, ST
constexpr int kGap = static_cast<int>(LabialParam::kLA);
constexpr int kJaw = 0, kLowerLip = 1, kUpperLip = 2;
// Substeps of the articulators' integration per ArticulationOptions substep: lip contact is a
// stiff force.
constexpr int kIntegrationRefinement = 4;

using Vector5 = Eigen::Matrix<double, kArticulators, 1>;
using Vector4 = Eigen::Matrix<double, kTasks, 1>;
using Matrix45 = Eigen::Matrix<double, kTasks, kArticulators>;
using Matrix5 = Eigen::Matrix<double, kArticulators, kArticulators>;

// One gesture of the score on one tract variable.
struct ScoreGesture {
  double onset_s, offset_s, ramp_s;
  double target, stiffness_per_s, strength;

  double End() const { return offset_s + ramp_s; }
  double Activation(double t) const {
    if (t <= onset_s || t >= End()) return 0.0;
    if (t < onset_s + ramp_s) return (t - onset_s) / ramp_s;
    if (t <= offset_s) return 1.0;
    return (End() - t) / ramp_s;
  }
};

// The score of one tract variable (gestures by onset) and a cursor past those that have ended.
struct TaskScore {
  std::vector<ScoreGesture> gestures;
  std::size_t first_live = 0;

  // Blended target and stiffness of the active gestures and their total activation (<= 1).
  void Blend(double t, double* target, double* stiffness, double* activation) {
    while (first_live < gestures.size() && gestures[first_live].End() <= t) ++first_live;
    double weight = 0.0, weighted_target = 0.0, weighted_stiffness = 0.0, sum_a = 0.0;
    for (std::size_t i = first_live; i < gestures.size() && gestures[i].onset_s < t; ++i) {
      const ScoreGesture& g = gestures[i];
      const double a = g.Activation(t);
      if (a <= 0.0) continue;
      weight += a * g.strength;
      weighted_target += a * g.strength * g.target;
      weighted_stiffness += a * g.strength * g.stiffness_per_s;
      sum_a += a;
    }
    *activation = std::min(1.0, sum_a);
    if (weight > 0.0) {
      *target = weighted_target / weight;
      *stiffness = weighted_stiffness / weight;
    }
  }
};

// The gestural score: per tract variable, one gesture per constraining phone.
std::array<TaskScore, kTasks> Score(const std::vector<ArticulatorySegment>& segs,
                                    const Speaker& speaker, const ArticulationOptions& options,
                                    Rng* rng, std::array<std::vector<Gesture>, kTasks>* listed) {
  const GesturalParams& gp = speaker.gestural;
  std::vector<PhoneTargets> targets(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) targets[i] = speaker.Targets(segs[i].phone);
  std::array<TaskScore, kTasks> score;
  for (int p = 0; p < kTasks; ++p) {
    int prev = -1;
    for (int k = 0; k < static_cast<int>(segs.size()); ++k) {
      const ParamTarget& t = targets[k][p];
      if (!t.constrains) continue;
      const ArticulatorySegment& seg = segs[k];
      const PhoneClass::Kind kind = seg.phone.kind;
      const int before = prev;
      prev = k;
      if (kind == PhoneClass::Kind::kSilence) continue;  // the neutral attractor's time
      const bool consonant = kind == PhoneClass::Kind::kConsonant;
      ScoreGesture g;
      g.ramp_s = gp.activation_ramp_s;
      g.onset_s = consonant ? seg.start_s - gp.consonant_lead_s
                            : internal::GestureOnset(segs, before, k, speaker);
      g.offset_s = consonant ? seg.end_s - 0.5 * gp.activation_ramp_s : seg.end_s + gp.release_s;
      g.target = p == kGap ? t.value_mm - speaker.closure_mm : t.value_mm;
      g.stiffness_per_s = t.stiffness_per_s;
      g.strength = consonant ? gp.consonant_strength : gp.vowel_strength;
      if (options.variability) {
        g.target += rng->Normal(0.0, speaker.target_sd_mm[p]);
        const double shift = rng->Normal(0.0, speaker.onset_sd_s);
        g.onset_s += shift;
        g.offset_s += shift;
        g.stiffness_per_s *= std::max(0.5, 1.0 + rng->Normal(0.0, speaker.stiffness_sd));
      }
      g.offset_s = std::max(g.offset_s, g.onset_s + g.ramp_s);
      score[p].gestures.push_back(g);
      Gesture listed_gesture;
      listed_gesture.segment = k;
      listed_gesture.onset_s = g.onset_s;
      listed_gesture.offset_s = g.End();
      listed_gesture.target_mm = p == kGap ? g.target + speaker.closure_mm : g.target;
      listed_gesture.stiffness_per_s = g.stiffness_per_s;
      listed_gesture.weight = g.strength;
      (*listed)[p].push_back(listed_gesture);
    }
    std::stable_sort(
        score[p].gestures.begin(), score[p].gestures.end(),
        [](const ScoreGesture& a, const ScoreGesture& b) { return a.onset_s < b.onset_s; });
  }
  return score;
}

// The jaw/lips structure: tract variables z = J theta, articulator weights, rest posture.
struct Structure {
  Matrix45 jacobian = Matrix45::Zero();
  Vector5 weights;
  Vector5 rest;
  double neutral_per_s = 0.0;
  double contact_per_s = 0.0;

  explicit Structure(const Speaker& s) {
    const GesturalParams& gp = s.gestural;
    constexpr int kPR = static_cast<int>(LabialParam::kPR);
    constexpr int kST = static_cast<int>(LabialParam::kST);
    constexpr int kJA = static_cast<int>(LabialParam::kJA);
    jacobian(kGap, kJaw) = gp.jaw_lip_ratio;
    jacobian(kGap, kLowerLip) = 1.0;
    jacobian(kGap, kUpperLip) = 1.0;
    jacobian(kPR, 3) = 1.0;
    jacobian(kST, 4) = 1.0;
    jacobian(kJA, kJaw) = 1.0;
    weights << gp.jaw_weight, 1.0, 1.0, 1.0, 1.0;
    const double gap = s.rest_mm[kGap] - s.closure_mm;
    rest << s.rest_mm[kJA], 0.6 * gap - gp.jaw_lip_ratio * s.rest_mm[kJA], 0.4 * gap,
        s.rest_mm[kPR], s.rest_mm[kST];
    neutral_per_s = gp.neutral_stiffness_per_s;
    contact_per_s = gp.contact_stiffness_per_s;
  }

  // Articulator accelerations: the neutral attractor, corrected towards each task's critically
  // damped acceleration by weighted least squares (task weight grows with its activation and
  // makes a fully active task exact to ~0.1 %), plus the lips' contact force.
  Vector5 Acceleration(const Vector5& x, const Vector5& v, const Vector4& target,
                       const Vector4& stiffness, const Vector4& activation) const {
    const Vector5 neutral = -2.0 * neutral_per_s * v - neutral_per_s * neutral_per_s * (x - rest);
    const Vector4 z = jacobian * x;
    const Vector4 zv = jacobian * v;
    Vector4 wanted =
        (-2.0 * stiffness.array() * zv.array() - stiffness.array().square() * (z - target).array())
            .matrix();
    Vector4 task_weight;
    for (int i = 0; i < kTasks; ++i) {
      task_weight(i) = activation(i) / (1.0 - activation(i) + 1e-3);
      if (activation(i) <= 0.0) wanted(i) = 0.0;
    }
    const Matrix5 h =
        Matrix5(weights.asDiagonal()) + jacobian.transpose() * task_weight.asDiagonal() * jacobian;
    const Vector5 g =
        jacobian.transpose() * task_weight.asDiagonal() * (wanted - jacobian * neutral);
    Vector5 a = neutral + h.ldlt().solve(g);
    // Lip contact: the tissue pushes the lips apart once the gap closes (never pulls).
    if (z(kGap) < 0.0) {
      const double force =
          std::max(0.0, -contact_per_s * contact_per_s * z(kGap) - 2.0 * contact_per_s * zv(kGap));
      a(kLowerLip) += 0.5 * force;
      a(kUpperLip) += 0.5 * force;
    }
    return a;
  }
};

}  // namespace

Articulation ArticulateGestural(const std::vector<ArticulatorySegment>& segs,
                                const Speaker& speaker, const ArticulationOptions& options,
                                std::uint64_t seed) {
  internal::CheckSegments(segs);
  Rng rng(seed);
  Articulation out;
  std::array<TaskScore, kTasks> score = Score(segs, speaker, options, &rng, &out.gestures);
  const Structure structure(speaker);

  const double t0 = segs.front().start_s;
  const Eigen::Index frames = internal::FrameCount(segs, options.rate_hz);
  out.params.rate_hz = options.rate_hz;
  out.params.start_s = t0;
  out.params.values.resize(frames, kNumLabialParams);
  const int steps = options.substeps * kIntegrationRefinement;
  const double dt = 1.0 / (options.rate_hz * steps);
  Vector5 x = structure.rest;
  Vector5 v = Vector5::Zero();
  Vector4 target = structure.jacobian * structure.rest;
  Vector4 stiffness = Vector4::Constant(structure.neutral_per_s);
  Vector4 activation = Vector4::Zero();
  auto record = [&](Eigen::Index f) {
    const Vector4 z = structure.jacobian * x;
    for (int p = 0; p < kTasks; ++p) out.params.values(f, p) = z(p);
    out.params.values(f, kGap) += speaker.closure_mm;
  };
  record(0);
  for (Eigen::Index f = 1; f < frames; ++f) {
    const double start = t0 + static_cast<double>(f - 1) / options.rate_hz;
    for (int s = 0; s < steps; ++s) {
      const double t = start + (s + 0.5) * dt;
      for (int p = 0; p < kTasks; ++p) {
        score[p].Blend(t, &target(p), &stiffness(p), &activation(p));
      }
      // Semi-implicit Euler.
      v += dt * structure.Acceleration(x, v, target, stiffness, activation);
      x += dt * v;
    }
    record(f);
  }
  internal::ApplyCouplingAndContact(speaker, &out.params);
  return out;
}

}  // namespace labial::sim
