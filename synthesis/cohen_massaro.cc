#include "synthesis/cohen_massaro.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"

namespace labial {
namespace {

constexpr int kBlockSize = 6;  // target, log alpha, log theta-, log theta+, offset, logit rho

std::string SegmentSymbol(const Phone& p) { return p.pause ? std::string(kPauseSymbol) : p.symbol; }

struct Segment {
  double centre = 0.0;
  int block = 0;  // index into the frame's parameter blocks
};

// |tau|^c with a smooth floor so that derivatives exist at tau = 0 for c <= 1.
template <typename T>
T AbsPow(const T& tau, double c) {
  using std::pow;
  using std::sqrt;
  return pow(sqrt(tau * tau + T(1e-8)), c);
}

template <typename T>
T ModelValue(const std::vector<Segment>& segments, const std::vector<bool>& resistant,
             T const* const* blocks, double t, double c) {
  using std::exp;
  const std::size_t n = segments.size();
  std::vector<T> dom(n), shape(n);
  for (std::size_t s = 0; s < n; ++s) {
    const T* b = blocks[segments[s].block];
    const T tau = T(t) - (T(segments[s].centre) + b[4]);
    const T theta = tau < T(0.0) ? exp(b[2]) : exp(b[3]);
    shape[s] = exp(-theta * AbsPow(tau, c));
    dom[s] = exp(b[1]) * shape[s];
  }
  T num(0.0), den(1e-12);
  for (std::size_t j = 0; j < n; ++j) {
    T d = dom[j];
    for (std::size_t s = 0; s < n; ++s) {
      if (s == j || !resistant[segments[s].block]) continue;
      const T rho = T(1.0) / (T(1.0) + exp(-blocks[segments[s].block][5]));
      d = d * (T(1.0) - rho * shape[s]);
    }
    num += d * blocks[segments[j].block][0];
    den += d;
  }
  return num / den;
}

struct FrameResidual {
  std::vector<Segment> segments;
  std::vector<bool> resistant;  // per block
  double t, measured, c;
  template <typename T>
  bool operator()(T const* const* blocks, T* residual) const {
    residual[0] = ModelValue(segments, resistant, blocks, t, c) - T(measured);
    return true;
  }
};

bool ClosureTarget(const Inventory& inventory, const std::string& symbol, LabialParam param) {
  const Phoneme* p = inventory.Find(symbol);
  return p != nullptr && p->Target(param) == TargetHint::kClosed;
}

}  // namespace

bool CohenMassaroOptions::Check() const {
  return exponent > 0.0 && window_s > 0.0 && frame_stride >= 1 && max_iterations >= 1 &&
         num_threads >= 1;
}

std::string CohenMassaroSummary::BriefReport() const {
  std::string s = fmt::format("Cohen & Massaro fit in {:.1f} s:", time_s);
  for (LabialParam p : kAllLabialParams) {
    const int i = static_cast<int>(p);
    s += fmt::format(" {} rms {:.2f} -> {:.2f} mm ({} frames, {} it);", LabialParamName(p),
                     initial_rms_mm[i], final_rms_mm[i], residuals[i], iterations[i]);
  }
  return s;
}

const CohenMassaroPhoneme* CohenMassaroModel::Find(LabialParam param,
                                                   const std::string& phoneme) const {
  const auto& m = phonemes_[static_cast<int>(param)];
  auto it = m.find(phoneme);
  return it == m.end() ? nullptr : &it->second;
}

bool CohenMassaroModel::IsResistant(LabialParam param, const std::string& phoneme) const {
  return resistant_[static_cast<int>(param)].count(phoneme) > 0;
}

CohenMassaroModel CohenMassaroModel::Fit(const std::vector<TrainingItem>& items,
                                         const ReferenceSet& refset, const Inventory& inventory,
                                         const CohenMassaroOptions& options,
                                         CohenMassaroSummary* summary) {
  if (!options.Check()) throw UsageError("Cohen & Massaro options are invalid");
  const auto started = std::chrono::steady_clock::now();
  CohenMassaroModel model;
  model.options_ = options;
  CohenMassaroSummary local;
  for (LabialParam param : kAllLabialParams) {
    const int pi = static_cast<int>(param);
    const ParamRange& range = refset.ranges[pi];
    model.available_[pi] = range.available;
    model.default_target_[pi] = range.available ? 0.5 * (range.min_mm + range.max_mm) : 0.0;
    if (!range.available) continue;
    auto& table = model.phonemes_[pi];
    // Parameters of every phoneme seen in training, initialised from the statistics.
    for (const TrainingItem& item : items) {
      for (const Phone& p : item.phones.phones) {
        const std::string s = SegmentSymbol(p);
        if (table.count(s)) continue;
        CohenMassaroPhoneme ph;
        const PhonemeStats* st = refset.FindStats(s, param);
        ph.target = (st != nullptr && st->all.count > 0 && std::isfinite(st->all.centre_mean_mm))
                        ? st->all.centre_mean_mm
                        : model.default_target_[pi];
        if (options.resistance && !p.pause && ClosureTarget(inventory, s, param)) {
          ph.resistance_logit = 0.0;
          model.resistant_[pi].insert(s);
        }
        table[s] = ph;
      }
    }
    std::vector<std::string> symbols;
    std::map<std::string, int> block_of;
    for (auto& [s, ph] : table) {
      block_of[s] = static_cast<int>(symbols.size());
      symbols.push_back(s);
    }
    std::vector<std::array<double, kBlockSize>> values(symbols.size());
    for (std::size_t b = 0; b < symbols.size(); ++b) {
      const CohenMassaroPhoneme& ph = table[symbols[b]];
      values[b] = {
          ph.target,   ph.log_alpha,       ph.log_theta_anticipation, ph.log_theta_carryover,
          ph.offset_s, ph.resistance_logit};
    }
    ceres::Problem problem;
    std::size_t residuals = 0;
    for (const TrainingItem& item : items) {
      const ParamTracks& tr = item.params;
      if (!tr.available[pi] || tr.num_frames() == 0) continue;
      const std::vector<Phone>& ph = item.phones.phones;
      for (std::size_t f = 0; f < tr.num_frames(); f += options.frame_stride) {
        const double v = tr.values(static_cast<Eigen::Index>(f), pi);
        if (!std::isfinite(v)) continue;
        const double t = tr.time(f);
        if (ph.empty() || t < ph.front().start_s || t > ph.back().end_s) continue;
        auto* functor = new FrameResidual;
        functor->t = t;
        functor->measured = v;
        functor->c = options.exponent;
        std::vector<double*> blocks;
        std::map<int, int> local_block;
        for (const Phone& p : ph) {
          const double centre = 0.5 * (p.start_s + p.end_s);
          if (std::abs(centre - t) > options.window_s) continue;
          const int global = block_of[SegmentSymbol(p)];
          auto it = local_block.find(global);
          if (it == local_block.end()) {
            it = local_block.emplace(global, static_cast<int>(blocks.size())).first;
            blocks.push_back(values[global].data());
            functor->resistant.push_back(model.resistant_[pi].count(symbols[global]) > 0);
          }
          functor->segments.push_back({centre, it->second});
        }
        if (functor->segments.empty()) {
          delete functor;
          continue;
        }
        auto* cost = new ceres::DynamicAutoDiffCostFunction<FrameResidual, 8>(functor);
        for (std::size_t b = 0; b < blocks.size(); ++b) cost->AddParameterBlock(kBlockSize);
        cost->SetNumResiduals(1);
        problem.AddResidualBlock(cost, nullptr, blocks);
        ++residuals;
      }
    }
    local.residuals[pi] = residuals;
    if (residuals == 0) continue;
    const double span = std::max(range.span_mm(), 1e-3);
    for (std::size_t b = 0; b < symbols.size(); ++b) {
      double* x = values[b].data();
      if (!problem.HasParameterBlock(x)) continue;
      problem.SetParameterLowerBound(x, 0, range.min_mm - 0.25 * span);
      problem.SetParameterUpperBound(x, 0, range.max_mm + 0.25 * span);
      problem.SetParameterLowerBound(x, 1, -4.0);
      problem.SetParameterUpperBound(x, 1, 4.0);
      for (int k : {2, 3}) {
        problem.SetParameterLowerBound(x, k, std::log(1.0));
        problem.SetParameterUpperBound(x, k, std::log(500.0));
      }
      problem.SetParameterLowerBound(x, 4, -0.1);
      problem.SetParameterUpperBound(x, 4, 0.1);
      if (model.resistant_[pi].count(symbols[b])) {
        problem.SetParameterLowerBound(x, 5, -8.0);
        problem.SetParameterUpperBound(x, 5, 8.0);
      } else {
        problem.SetManifold(x, new ceres::SubsetManifold(kBlockSize, {5}));
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    so.max_num_iterations = options.max_iterations;
    so.num_threads = options.num_threads;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary cs;
    ceres::Solve(so, &problem, &cs);
    local.initial_rms_mm[pi] = std::sqrt(2.0 * cs.initial_cost / static_cast<double>(residuals));
    local.final_rms_mm[pi] = std::sqrt(2.0 * cs.final_cost / static_cast<double>(residuals));
    local.iterations[pi] = static_cast<int>(cs.iterations.size());
    for (std::size_t b = 0; b < symbols.size(); ++b) {
      CohenMassaroPhoneme& ph = table[symbols[b]];
      const auto& x = values[b];
      ph = {x[0], x[1], x[2], x[3], x[4], x[5]};
    }
  }
  local.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Log().info("{}", local.BriefReport());
  if (summary != nullptr) *summary = local;
  return model;
}

ParamTracks CohenMassaroModel::Predict(const PhoneSequence& phones, double start_s,
                                       std::size_t num_frames, double rate_hz) const {
  ParamTracks out;
  out.rate_hz = rate_hz;
  out.start_s = start_s;
  out.values = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(num_frames), kNumLabialParams,
                                         std::numeric_limits<double>::quiet_NaN());
  const std::vector<Phone>& ph = phones.phones;
  for (LabialParam param : kAllLabialParams) {
    const int pi = static_cast<int>(param);
    if (!available_[pi]) {
      out.available[pi] = false;
      continue;
    }
    // Blocks per segment: the fitted phoneme, or a neutral default for unseen phonemes.
    std::vector<std::array<double, kBlockSize>> blocks(ph.size());
    std::vector<const double*> pointers(ph.size());
    std::vector<bool> resistant(ph.size());
    std::vector<Segment> all(ph.size());
    for (std::size_t s = 0; s < ph.size(); ++s) {
      const std::string sym = SegmentSymbol(ph[s]);
      const CohenMassaroPhoneme* p = Find(param, sym);
      CohenMassaroPhoneme d;
      d.target = default_target_[pi];
      d.log_alpha = -2.0;  // unseen: weak dominance
      if (p == nullptr) p = &d;
      blocks[s] = {
          p->target,   p->log_alpha,       p->log_theta_anticipation, p->log_theta_carryover,
          p->offset_s, p->resistance_logit};
      pointers[s] = blocks[s].data();
      resistant[s] = IsResistant(param, sym);
      all[s] = {0.5 * (ph[s].start_s + ph[s].end_s), static_cast<int>(s)};
    }
    std::size_t lo = 0;
    for (std::size_t f = 0; f < num_frames; ++f) {
      const double t = start_s + static_cast<double>(f) / rate_hz;
      while (lo < all.size() && all[lo].centre < t - options_.window_s) ++lo;
      std::vector<Segment> near;
      for (std::size_t s = lo; s < all.size() && all[s].centre <= t + options_.window_s; ++s) {
        near.push_back(all[s]);
      }
      double v = default_target_[pi];
      if (!near.empty())
        v = ModelValue<double>(near, resistant, pointers.data(), t, options_.exponent);
      out.values(static_cast<Eigen::Index>(f), pi) = v;
    }
  }
  return out;
}

}  // namespace labial
