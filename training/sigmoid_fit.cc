#include "training/sigmoid_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "training/sigmoid_cost.h"

namespace labial {
namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    m = 0.5 *
        (m + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

// Running median over 5 samples (shorter at the ends): initial values that a glitch cannot move.
std::vector<double> MedianFilter5(const std::vector<double>& v) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::size_t a = i >= 2 ? i - 2 : 0, b = std::min(v.size(), i + 3);
    out[i] = Median(std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(a),
                                        v.begin() + static_cast<std::ptrdiff_t>(b)));
  }
  return out;
}

// First time, scanning forward, at which the samples cross `level` (linear interpolation between
// the two samples around the crossing); NaN when they never do.
double CrossingTime(const std::vector<double>& t, const std::vector<double>& v, double level,
                    bool rising) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double a = v[i - 1] - level, b = v[i] - level;
    const bool crosses = rising ? (a < 0.0 && b >= 0.0) : (a > 0.0 && b <= 0.0);
    if (crosses) {
      const double f = a / (a - b);
      return t[i - 1] + f * (t[i] - t[i - 1]);
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kNone:
      return nullptr;
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
    case RobustLoss::kSoftL1:
      return new ceres::SoftLOneLoss(scale);
  }
  return nullptr;
}

struct Solved {
  double p[4];
  int iterations = 0;
  bool usable = false;
  std::string message;
};

Solved Solve(const std::vector<double>& t, const std::vector<double>& v, const double start[4],
             bool hold_c_t0, double lo_c, double hi_c, double lo_t0, double hi_t0,
             double loss_scale_mm, double floor, double lo_level,
             const SigmoidFitOptions& options) {
  Solved out;
  std::copy(start, start + 4, out.p);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (std::size_t i = 0; i < t.size(); ++i) {
    problem.AddResidualBlock(internal::SigmoidResidual::Create(t[i], v[i], floor),
                             MakeLoss(options.loss, loss_scale_mm), out.p);
  }
  if (std::isfinite(lo_level)) {
    problem.SetParameterLowerBound(out.p, 0, lo_level);
    problem.SetParameterLowerBound(out.p, 1, lo_level);
  }
  if (hold_c_t0) {
    problem.SetManifold(out.p, new ceres::SubsetManifold(4, {2, 3}));
  } else {
    problem.SetParameterLowerBound(out.p, 2, lo_c);
    problem.SetParameterUpperBound(out.p, 2, hi_c);
    problem.SetParameterLowerBound(out.p, 3, lo_t0);
    problem.SetParameterUpperBound(out.p, 3, hi_t0);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.usable = summary.IsSolutionUsable() && std::isfinite(out.p[0]) && std::isfinite(out.p[1]) &&
               std::isfinite(out.p[2]) && std::isfinite(out.p[3]);
  out.message = summary.message;
  return out;
}

double Rms(const std::vector<double>& t, const std::vector<double>& v, const Sigmoid& s,
           double floor) {
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double r = std::max(s.Eval(t[i]), floor) - v[i];
    sum += r * r;
  }
  return std::sqrt(sum / static_cast<double>(t.size()));
}

double Mean(const std::vector<double>& x) {
  double s = 0.0;
  for (double a : x) s += a;
  return x.empty() ? 0.0 : s / static_cast<double>(x.size());
}

double SampleSd(const std::vector<double>& x) {
  if (x.size() < 2) return 0.0;
  const double m = Mean(x);
  double s = 0.0;
  for (double a : x) s += (a - m) * (a - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

}  // namespace

const char* RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
    case RobustLoss::kSoftL1:
      return "soft_l1";
  }
  return "none";
}

bool ParseRobustLoss(const std::string& name, RobustLoss* loss) {
  for (RobustLoss l :
       {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy, RobustLoss::kSoftL1}) {
    if (name == RobustLossName(l)) {
      *loss = l;
      return true;
    }
  }
  return false;
}

bool SigmoidFitOptions::Check() const {
  return min_c_per_s > 0.0 && max_c_per_s > min_c_per_s && loss_scale_percent > 0.0 &&
         max_iterations > 0 && max_rms_percent > 0.0 && min_samples >= 4 &&
         max_gap_fraction >= 0.0 && max_gap_fraction < 1.0 && flat_amplitude_percent >= 0.0 &&
         flat_c_per_s >= min_c_per_s && flat_c_per_s <= max_c_per_s && t0_edge_fraction >= 0.0 &&
         t0_edge_fraction < 0.5 && max_virtual_percent >= 0.0;
}

SigmoidFit FitSigmoid(const TransitionSamples& samples, double range_mm,
                      const SigmoidFitOptions& options) {
  SigmoidFit fit;
  const double w0 = samples.window_begin_s, w1 = samples.window_end_s;
  if (!(w1 > w0) || !std::isfinite(w0) || !std::isfinite(w1)) {
    fit.reason = fmt::format("empty transition window [{:.4f}, {:.4f}] s", w0, w1);
    return fit;
  }
  if (!(range_mm > 0.0) || !std::isfinite(range_mm)) {
    fit.reason = fmt::format("parameter range {} mm is not positive", range_mm);
    return fit;
  }
  std::vector<double> t, v;
  std::size_t total = 0;
  for (std::size_t i = 0; i < samples.t.size() && i < samples.v.size(); ++i) {
    ++total;
    if (std::isfinite(samples.t[i]) && std::isfinite(samples.v[i])) {
      t.push_back(samples.t[i]);
      v.push_back(samples.v[i]);
    }
  }
  fit.num_samples = t.size();
  if (t.size() < options.min_samples) {
    fit.reason = fmt::format("{} finite samples in the window, fewer than {}", t.size(),
                             options.min_samples);
    return fit;
  }
  const double gap_fraction = 1.0 - static_cast<double>(t.size()) / static_cast<double>(total);
  if (gap_fraction > options.max_gap_fraction) {
    fit.reason = fmt::format("{:.0f} % of the window's samples are gaps (> {:.0f} %)",
                             100.0 * gap_fraction, 100.0 * options.max_gap_fraction);
    return fit;
  }

  // Initial values from the data: end levels from the medians of the first and last eighths,
  // t0 at the crossing of the mid level, c from the 25-75 % rise time.
  const std::vector<double> smooth = MedianFilter5(v);
  const std::size_t edge = std::max<std::size_t>(2, t.size() / 8);
  const double vi0 =
      Median(std::vector<double>(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(edge)));
  const double vf0 =
      Median(std::vector<double>(v.end() - static_cast<std::ptrdiff_t>(edge), v.end()));
  const bool rising = vf0 >= vi0;
  const double span = w1 - w0;
  auto clamp_t0 = [&](double x) {
    return std::isfinite(x) ? std::clamp(x, w0, w1) : 0.5 * (w0 + w1);
  };
  const double t_mid = clamp_t0(CrossingTime(t, smooth, 0.5 * (vi0 + vf0), rising));
  const double t25 = CrossingTime(t, smooth, vi0 + 0.25 * (vf0 - vi0), rising);
  const double t75 = CrossingTime(t, smooth, vi0 + 0.75 * (vf0 - vi0), rising);
  double c0 = 4.0 / span;  // a rise over about the window when the data say nothing better
  if (std::isfinite(t25) && std::isfinite(t75) && t75 > t25) c0 = 2.0 * std::log(3.0) / (t75 - t25);
  c0 = std::clamp(c0, options.min_c_per_s, options.max_c_per_s);

  const double loss_scale = options.loss_scale_percent / 100.0 * range_mm;
  const double flat_mm = options.flat_amplitude_percent / 100.0 * range_mm;
  const double floor = samples.floor_mm;
  const double lo_level = floor - options.max_virtual_percent / 100.0 * range_mm;
  bool flat = std::abs(vf0 - vi0) < flat_mm;
  bool at_edge = false;  // the free fit's t0 at the window's edge
  Solved solved;
  if (!flat) {
    const double start[4] = {vi0, vf0, c0, t_mid};
    solved = Solve(t, v, start, false, options.min_c_per_s, options.max_c_per_s, w0, w1, loss_scale,
                   floor, lo_level, options);
    if (solved.usable && std::abs(solved.p[1] - solved.p[0]) < flat_mm) flat = true;
    const double edge_s = options.t0_edge_fraction * span;
    at_edge = solved.usable && !flat && (solved.p[3] <= w0 + edge_s || solved.p[3] >= w1 - edge_s);
    if (at_edge && options.edge_fits_as_flat) flat = true;
  }
  if (flat) {
    // A flat transition at contact stays at the floor: nothing tells a depth beyond it.
    const double start[4] = {vi0, vf0, options.flat_c_per_s, 0.5 * (w0 + w1)};
    constexpr double kNoFloor = -std::numeric_limits<double>::infinity();
    solved = Solve(t, v, start, true, 0, 0, 0, 0, loss_scale, kNoFloor, kNoFloor, options);
  }
  fit.iterations = solved.iterations;
  fit.flat = flat;
  fit.at_edge = at_edge && flat;
  if (!solved.usable) {
    fit.reason = "solver failed: " + solved.message;
    return fit;
  }
  fit.sigmoid = Sigmoid{solved.p[0], solved.p[1], solved.p[2], solved.p[3]};
  fit.rms_mm = Rms(t, v, fit.sigmoid, floor);
  fit.rms_percent = 100.0 * fit.rms_mm / range_mm;
  if (fit.rms_percent > options.max_rms_percent) {
    fit.reason = fmt::format("RMS fit error {:.2f} % of range > {:.2f} %", fit.rms_percent,
                             options.max_rms_percent);
    return fit;
  }
  if (at_edge && !flat) {
    fit.reason =
        fmt::format("t0 at the edge of the transition window ({:.4f} s in [{:.4f}, {:.4f}])",
                    fit.sigmoid.t0, w0, w1);
    return fit;
  }
  fit.accepted = true;
  return fit;
}

ReferenceSigmoid MergeFits(const ReferenceKey& key, const std::vector<KeyedFit>& fits) {
  ReferenceSigmoid ref;
  ref.key = key;
  bool all_flat = true;
  for (const KeyedFit& f : fits) all_flat = all_flat && f.fit.flat;
  std::vector<double> vi, vf, c, frac, offset, gap, first, last, rms, rms_pc;
  for (const KeyedFit& f : fits) {
    vi.push_back(f.fit.sigmoid.vi);
    vf.push_back(f.fit.sigmoid.vf);
    first.push_back(f.first_duration_s);
    last.push_back(f.last_duration_s);
    rms.push_back(f.fit.rms_mm);
    rms_pc.push_back(f.fit.rms_percent);
    ref.max_rms_percent = std::max(ref.max_rms_percent, f.fit.rms_percent);
    ref.num_samples += f.fit.num_samples;
    ref.source_items.push_back(f.item_id);
    const double g = std::max(0.0, f.onset_of_last_s - f.end_of_first_s);
    gap.push_back(g);
    if (f.fit.flat && !all_flat) continue;  // flat fits cannot tell c or t0
    c.push_back(f.fit.sigmoid.c);
    const double off = f.fit.sigmoid.t0 - f.end_of_first_s;
    offset.push_back(off);
    if (g > 1e-9) frac.push_back(off / g);
  }
  ref.vi = Mean(vi);
  ref.vf = Mean(vf);
  ref.c = Mean(c);
  ref.t0.t0_offset_s = Mean(offset);
  ref.t0.gap_s = Mean(gap);
  ref.t0.t0_fraction = frac.empty() ? 0.0 : Mean(frac);
  ref.first_duration_s = Mean(first);
  ref.last_duration_s = Mean(last);
  ref.rms_mm = Mean(rms);
  ref.rms_percent = Mean(rms_pc);
  ref.vi_sd = SampleSd(vi);
  ref.vf_sd = SampleSd(vf);
  ref.c_sd = SampleSd(c);
  ref.t0_fraction_sd = SampleSd(frac);
  ref.t0_offset_sd = SampleSd(offset);
  return ref;
}

}  // namespace labial
