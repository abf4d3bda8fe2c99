#include "synthesis/cohen_massaro.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"

namespace labial {
namespace {

// Parameters of one phoneme on one parameter, in this order.
enum Slot { kTarget = 0, kLogAlpha, kLogThetaAnt, kLogThetaCarry, kOffset, kLogitRho };
constexpr int kBlockSize = 6;
// Smoothing of |tau| at 0 so that |tau|^c is differentiable for c <= 1, s^2.
constexpr double kTauEps = 1e-8;
constexpr double kDenFloor = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string SegmentSymbol(const Phone& p) { return p.pause ? std::string(kPauseSymbol) : p.symbol; }

// One segment near a frame: its centre and its phoneme's parameter block (an index into the
// frame's blocks).
struct Segment {
  double centre = 0.0;
  int block = 0;
  bool resistant = false;
};

// Scratch space of ModelEval, reused across frames (no allocation per frame once grown).
struct Scratch {
  std::vector<double> shape, dom, rho, keep, tau, theta, a, da, g;
  std::vector<int> resistant;
  void Resize(std::size_t n) {
    if (shape.size() >= n) return;
    for (auto* v : {&shape, &dom, &rho, &keep, &tau, &theta, &a, &da, &g}) v->resize(n);
  }
};

// The model's value at t over `segments`; with `grad` (one kBlockSize row per block, zeroed by the
// caller), also its gradient with respect to every block's parameters (analytic).
//   D_s = exp(la) exp(-theta a_s), a_s = (tau_s^2 + eps)^(c/2), tau_s = t - centre_s - offset
//   D'_j = D_j prod_{s resistant, s != j} (1 - rho_s shape_s),  y = sum D'_j T_j / sum D'_j
double ModelEval(const Segment* segments, std::size_t n, const double* const* blocks, double t,
                 double c, Scratch* w, double* const* grad) {
  w->Resize(n);
  w->resistant.clear();
  for (std::size_t s = 0; s < n; ++s) {
    const double* b = blocks[segments[s].block];
    const double tau = t - segments[s].centre - b[kOffset];
    const double q = tau * tau + kTauEps;
    const double a = c == 1.0 ? std::sqrt(q) : std::pow(q, 0.5 * c);
    const double theta = std::exp(tau < 0.0 ? b[kLogThetaAnt] : b[kLogThetaCarry]);
    const double shape = std::exp(-theta * a);
    w->tau[s] = tau;
    w->theta[s] = theta;
    w->a[s] = a;
    w->da[s] = c * tau * a / q;  // d a / d tau
    w->shape[s] = shape;
    w->dom[s] = std::exp(b[kLogAlpha]) * shape;
    if (segments[s].resistant) {
      const double rho = 1.0 / (1.0 + std::exp(-b[kLogitRho]));
      w->rho[s] = rho;
      w->keep[s] = 1.0 - rho * shape;
      w->resistant.push_back(static_cast<int>(s));
    }
  }
  double num = 0.0, den = kDenFloor;
  for (std::size_t j = 0; j < n; ++j) {
    double d = w->dom[j];
    for (int s : w->resistant) {
      if (static_cast<std::size_t>(s) != j) d *= w->keep[s];
    }
    w->dom[j] = d;  // D'_j from here on
    num += d * blocks[segments[j].block][kTarget];
    den += d;
  }
  const double y = num / den;
  if (grad == nullptr) return y;
  double g_sum = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double* b = blocks[segments[j].block];
    w->g[j] = w->dom[j] * (b[kTarget] - y) / den;  // dy / d log D'_j
    g_sum += w->g[j];
    double* row = grad[segments[j].block];
    if (row == nullptr) continue;
    row[kTarget] += w->dom[j] / den;
    row[kLogAlpha] += w->g[j];
  }
  for (std::size_t s = 0; s < n; ++s) {
    double* row = grad[segments[s].block];
    if (row == nullptr) continue;
    double dlog_shape = w->g[s];  // through D_s itself
    if (segments[s].resistant) {
      // Through every other segment's resistance factor (1 - rho_s shape_s).
      const double others = g_sum - w->g[s];
      const double keep = std::max(w->keep[s], 1e-300);
      dlog_shape -= others * w->rho[s] * w->shape[s] / keep;
      row[kLogitRho] -= others * w->shape[s] / keep * w->rho[s] * (1.0 - w->rho[s]);
    }
    const double ta = w->theta[s] * w->a[s];
    row[w->tau[s] < 0.0 ? kLogThetaAnt : kLogThetaCarry] += dlog_shape * (-ta);
    row[kOffset] += dlog_shape * w->theta[s] * w->da[s];
  }
  return y;
}

// One training frame: residual = model(t) - measured, with its analytic Jacobian.
class FrameResidual final : public ceres::CostFunction {
 public:
  // `floor`: the model's value is taken as max(value, floor) (lip contact; -inf for none).
  FrameResidual(std::vector<Segment> segments, int num_blocks, double t, double measured, double c,
                double floor)
      : segments_(std::move(segments)), t_(t), measured_(measured), c_(c), floor_(floor) {
    set_num_residuals(1);
    for (int b = 0; b < num_blocks; ++b) mutable_parameter_block_sizes()->push_back(kBlockSize);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    thread_local Scratch scratch;
    ZeroJacobians(jacobians);
    double value =
        ModelEval(segments_.data(), segments_.size(), parameters, t_, c_, &scratch, jacobians);
    if (value < floor_) {
      // Held at contact: the value no longer depends on the parameters.
      value = floor_;
      ZeroJacobians(jacobians);
    }
    residuals[0] = value - measured_;
    return std::isfinite(residuals[0]);
  }

 private:
  void ZeroJacobians(double** jacobians) const {
    if (jacobians == nullptr) return;
    for (std::size_t b = 0; b < parameter_block_sizes().size(); ++b) {
      if (jacobians[b] != nullptr) std::fill(jacobians[b], jacobians[b] + kBlockSize, 0.0);
    }
  }

  std::vector<Segment> segments_;
  double t_, measured_, c_, floor_;
};

// Weak prior on one block: weight * (x - x0) per slot (the target scaled by the range).
class PriorCost final : public ceres::SizedCostFunction<kBlockSize, kBlockSize> {
 public:
  PriorCost(const std::array<double, kBlockSize>& x0, const std::array<double, kBlockSize>& weight)
      : x0_(x0), weight_(weight) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    for (int k = 0; k < kBlockSize; ++k) residuals[k] = weight_[k] * (parameters[0][k] - x0_[k]);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0], jacobians[0] + kBlockSize * kBlockSize, 0.0);
      for (int k = 0; k < kBlockSize; ++k) jacobians[0][k * kBlockSize + k] = weight_[k];
    }
    return true;
  }

 private:
  std::array<double, kBlockSize> x0_, weight_;
};

// Half the sum of squared frame residuals (Ceres's cost of those blocks, the priors left out).
double FrameCost(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& ids) {
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = ids;
  double cost = 0.0;
  problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr);
  return cost;
}

bool ClosureTarget(const Inventory& inventory, const std::string& symbol, LabialParam param) {
  const Phoneme* p = inventory.Find(symbol);
  return p != nullptr && p->Target(param) == TargetHint::kClosed;
}

std::array<double, kBlockSize> ToBlock(const CohenMassaroPhoneme& p) {
  return {p.target,   p.log_alpha,       p.log_theta_anticipation, p.log_theta_carryover,
          p.offset_s, p.resistance_logit};
}

}  // namespace

double CohenMassaroValue(const std::vector<CohenMassaroSegment>& segments, double t,
                         double exponent, std::vector<std::array<double, 6>>* gradient) {
  static_assert(kBlockSize == 6);
  const std::size_t n = segments.size();
  std::vector<std::array<double, kBlockSize>> blocks(n);
  std::vector<const double*> pointers(n);
  std::vector<Segment> local(n);
  for (std::size_t s = 0; s < n; ++s) {
    blocks[s] = ToBlock(segments[s].phoneme);
    pointers[s] = blocks[s].data();
    local[s] = {segments[s].centre_s, static_cast<int>(s), segments[s].resistant};
  }
  Scratch scratch;
  if (gradient == nullptr) {
    return ModelEval(local.data(), n, pointers.data(), t, exponent, &scratch, nullptr);
  }
  gradient->assign(n, std::array<double, kBlockSize>{});
  std::vector<double*> rows(n);
  for (std::size_t s = 0; s < n; ++s) rows[s] = (*gradient)[s].data();
  return ModelEval(local.data(), n, pointers.data(), t, exponent, &scratch, rows.data());
}

std::map<std::string, std::string> CohenMassaroOptions::ToMap() const {
  const auto d = [](double x) { return fmt::format("{}", x); };
  return {
      {"exponent", d(exponent)},
      {"window_s", d(window_s)},
      {"frame_stride", fmt::format("{}", frame_stride)},
      {"max_frames", fmt::format("{}", max_frames)},
      {"max_iterations", fmt::format("{}", max_iterations)},
      {"prior_weight", d(prior_weight)},
      {"resistance", resistance ? "true" : "false"},
      {"lip_contact", lip_contact ? "true" : "false"},
      {"contact_mm", d(contact_mm)},
  };
}

bool CohenMassaroOptions::Check() const {
  return exponent > 0.0 && window_s > 0.0 && frame_stride >= 1 && max_frames >= 1 &&
         max_iterations >= 1 && num_threads >= 1 && prior_weight >= 0.0 &&
         std::isfinite(prior_weight) && contact_mm >= 0.0 && std::isfinite(contact_mm);
}

std::string CohenMassaroSummary::BriefReport() const {
  std::string s = fmt::format("Cohen & Massaro fit in {:.2f} s:", time_s);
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

DominanceModelData CohenMassaroModel::ToData() const {
  DominanceModelData d;
  d.fitted = true;
  d.exponent = options_.exponent;
  d.window_s = options_.window_s;
  d.available = available_;
  d.default_target_mm = default_target_;
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (const auto& [symbol, ph] : phonemes_[p]) {
      d.phonemes[p].push_back(DominancePhoneme{
          symbol, ph.target, ph.log_alpha, ph.log_theta_anticipation, ph.log_theta_carryover,
          ph.offset_s, ph.resistance_logit, resistant_[p].count(symbol) > 0});
    }
  }
  return d;
}

CohenMassaroModel CohenMassaroModel::FromData(const DominanceModelData& d) {
  if (!d.fitted)
    throw DataError("", "/models/dominance", "the reference set has no dominance model");
  CohenMassaroModel model;
  model.options_.exponent = d.exponent;
  model.options_.window_s = d.window_s;
  model.available_ = d.available;
  model.default_target_ = d.default_target_mm;
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (const DominancePhoneme& ph : d.phonemes[p]) {
      model.phonemes_[p][ph.phoneme] =
          CohenMassaroPhoneme{ph.target_mm,           ph.log_alpha, ph.log_theta_anticipation,
                              ph.log_theta_carryover, ph.offset_s,  ph.resistance_logit};
      if (ph.resistant) model.resistant_[p].insert(ph.phoneme);
    }
  }
  return model;
}

bool CohenMassaroModel::IsResistant(LabialParam param, const std::string& phoneme) const {
  return resistant_[static_cast<int>(param)].count(phoneme) > 0;
}

namespace {

using PhonemeTable = std::map<std::string, CohenMassaroPhoneme>;

// The pause's starting target on parameter pi: the mean value over the middle fifth of each
// training pause of at least 0.15 s, averaged over those pauses; none without such a pause.
//
// The pause is a segment like any other here, centred on its middle: its target starts from the
// mean value there, not from the reference set's rest posture (measured where a pause is farthest
// from speech, for labial's phrase boundaries): the baseline keeps the statistics it was designed
// with.
std::optional<double> PauseTarget(const std::vector<TrainingItem>& items, int pi) {
  double pause_sum = 0.0;
  std::size_t pause_count = 0;
  for (const TrainingItem& item : items) {
    const ParamTracks& tr = item.params;
    if (!tr.available[pi] || tr.num_frames() == 0) continue;
    for (const Phone& p : item.phones.phones) {
      if (!p.pause || p.duration_s() < 0.15) continue;
      const double mid = 0.5 * (p.start_s + p.end_s), half = 0.1 * p.duration_s();
      double sum = 0.0;
      int n = 0;
      for (std::size_t f = 0; f < tr.num_frames(); ++f) {
        const double t = tr.time(f);
        if (t < mid - half - 1e-9 || t > mid + half + 1e-9) continue;
        const double v = tr.values(static_cast<Eigen::Index>(f), pi);
        if (std::isfinite(v)) sum += v, ++n;
      }
      if (n > 0) pause_sum += sum / n, ++pause_count;
    }
  }
  if (pause_count == 0) return std::nullopt;
  return pause_sum / static_cast<double>(pause_count);
}

// Each phoneme's mean value at its centre over `items` on parameter pi (TrainingOptions::
// centre_fraction of the set's training), on the measured clock: the statistics the set holds
// are the paper's, read its lag after the phones (ReferenceSet::lag_s).
std::map<std::string, double> CentreMeans(const std::vector<TrainingItem>& items,
                                          const ReferenceSet& refset, int pi) {
  double fraction = TrainingOptions().centre_fraction;
  const std::optional<double> v = refset.metadata.NumericTrainingOption("centre_fraction");
  if (v && *v > 0.0 && *v <= 1.0) fraction = *v;
  std::map<std::string, std::pair<double, std::size_t>> sums;
  for (const TrainingItem& item : items) {
    if (!item.params.available[pi] || item.params.num_frames() == 0) continue;
    for (const Phone& p : item.phones.phones) {
      if (p.pause) continue;
      const double v = CentreValue(item.params, pi, p.start_s, p.end_s, fraction);
      if (!std::isfinite(v)) continue;
      auto& [sum, n] = sums[p.symbol];
      sum += v, ++n;
    }
  }
  std::map<std::string, double> means;
  for (const auto& [symbol, s] : sums) means[symbol] = s.first / static_cast<double>(s.second);
  return means;
}

// Every phoneme seen in training (pauses included), initialised from the data: the target from
// the phoneme's mean at its centre (CentreMeans; pauses: PauseTarget), else the range's middle;
// closure phonemes resistant (with options.resistance).
void InitPhonemes(const std::vector<TrainingItem>& items, const ReferenceSet& refset,
                  const Inventory& inventory, const CohenMassaroOptions& options, LabialParam param,
                  double default_target, PhonemeTable* table, std::set<std::string>* resistant) {
  const std::optional<double> pause_target = PauseTarget(items, static_cast<int>(param));
  const std::map<std::string, double> centre = CentreMeans(items, refset, static_cast<int>(param));
  for (const TrainingItem& item : items) {
    for (const Phone& p : item.phones.phones) {
      const std::string s = SegmentSymbol(p);
      if (table->count(s)) continue;
      CohenMassaroPhoneme ph;
      const auto mean = p.pause ? centre.end() : centre.find(s);
      ph.target = mean != centre.end()      ? mean->second
                  : p.pause && pause_target ? *pause_target
                                            : default_target;
      if (options.resistance && !p.pause && ClosureTarget(inventory, s, param)) {
        ph.resistance_logit = 0.0;
        resistant->insert(s);
      }
      (*table)[s] = ph;
    }
  }
}

// The parameter blocks Ceres optimises: one per phoneme, in symbol order.
struct PhonemeBlocks {
  std::vector<std::string> symbols;
  std::map<std::string, int> block_of;
  std::vector<std::array<double, kBlockSize>> values;
  std::vector<std::array<double, kBlockSize>> prior;  // the priors' centres (PriorCost's x0)
  std::vector<bool> resistant;
};

PhonemeBlocks MakeBlocks(const PhonemeTable& table, const std::set<std::string>& resistant) {
  PhonemeBlocks out;
  for (const auto& [s, ph] : table) {
    out.block_of[s] = static_cast<int>(out.symbols.size());
    out.symbols.push_back(s);
    out.values.push_back(ToBlock(ph));
    out.prior.push_back(out.values.back());
    out.resistant.push_back(resistant.count(s) > 0);
  }
  return out;
}

// The stride that keeps at most max_frames frames of parameter pi (at least frame_stride).
std::size_t FrameStride(const std::vector<TrainingItem>& items, int pi,
                        const CohenMassaroOptions& options) {
  std::size_t total = 0;
  for (const TrainingItem& item : items) {
    if (item.params.available[pi]) total += item.params.num_frames();
  }
  return std::max<std::size_t>(static_cast<std::size_t>(options.frame_stride),
                               (total + options.max_frames - 1) / options.max_frames);
}

// One residual per stride-th finite frame of parameter pi within the item's phones, over the
// segments whose centre is within window_s of the frame (each phoneme's block once per residual).
// Returns the residuals' ids.
std::vector<ceres::ResidualBlockId> AddFrameResiduals(const std::vector<TrainingItem>& items,
                                                      int pi, std::size_t stride, double floor,
                                                      const CohenMassaroOptions& options,
                                                      PhonemeBlocks* b, ceres::Problem* problem) {
  std::vector<ceres::ResidualBlockId> ids;
  std::vector<Segment> segments;
  std::vector<double*> blocks;
  std::vector<int> local_block(b->symbols.size(), -1);
  for (const TrainingItem& item : items) {
    const ParamTracks& tr = item.params;
    const std::vector<Phone>& ph = item.phones.phones;
    if (!tr.available[pi] || tr.num_frames() == 0 || ph.empty()) continue;
    std::vector<double> centres(ph.size());
    std::vector<int> global(ph.size());
    for (std::size_t s = 0; s < ph.size(); ++s) {
      centres[s] = 0.5 * (ph[s].start_s + ph[s].end_s);
      global[s] = b->block_of.at(SegmentSymbol(ph[s]));
    }
    std::size_t lo = 0;
    for (std::size_t f = 0; f < tr.num_frames(); f += stride) {
      const double v = tr.values(static_cast<Eigen::Index>(f), pi);
      if (!std::isfinite(v)) continue;
      const double t = tr.time(f);
      if (t < ph.front().start_s || t > ph.back().end_s) continue;
      while (lo < ph.size() && centres[lo] < t - options.window_s) ++lo;
      segments.clear();
      blocks.clear();
      for (std::size_t s = lo; s < ph.size() && centres[s] <= t + options.window_s; ++s) {
        int& lb = local_block[global[s]];
        if (lb < 0) {
          lb = static_cast<int>(blocks.size());
          blocks.push_back(b->values[global[s]].data());
        }
        segments.push_back({centres[s], lb, static_cast<bool>(b->resistant[global[s]])});
      }
      for (std::size_t s = lo; s < ph.size() && centres[s] <= t + options.window_s; ++s) {
        local_block[global[s]] = -1;
      }
      if (segments.empty()) continue;
      ids.push_back(problem->AddResidualBlock(
          new FrameResidual(segments, static_cast<int>(blocks.size()), t, v, options.exponent,
                            v <= floor + options.contact_mm ? floor : -kInf),
          nullptr, blocks));
    }
  }
  return ids;
}

// Each phoneme block in the problem gets its weak prior (towards its initial target, log alpha
// 0, log theta 3, offset 0) and its bounds; a non-resistant phoneme's rho is held constant.
void AddPriorsAndBounds(const ParamRange& range, const CohenMassaroOptions& options,
                        PhonemeBlocks* b, ceres::Problem* problem) {
  const double span = std::max(range.span_mm(), 1e-3);
  for (std::size_t k = 0; k < b->symbols.size(); ++k) {
    double* x = b->values[k].data();
    if (!problem->HasParameterBlock(x)) continue;
    const bool resistant = b->resistant[k];
    if (options.prior_weight > 0.0) {
      const double w = options.prior_weight;
      std::array<double, kBlockSize> x0 = b->prior[k];
      x0[kLogAlpha] = 0.0;
      x0[kLogThetaAnt] = x0[kLogThetaCarry] = 3.0;
      x0[kOffset] = 0.0;
      const std::array<double, kBlockSize> weight = {w, w, w, w, w * 10.0, resistant ? w : 0.0};
      problem->AddResidualBlock(new PriorCost(x0, weight), nullptr, x);
    }
    problem->SetParameterLowerBound(x, kTarget, range.min_mm - 0.25 * span);
    problem->SetParameterUpperBound(x, kTarget, range.max_mm + 0.25 * span);
    problem->SetParameterLowerBound(x, kLogAlpha, -4.0);
    problem->SetParameterUpperBound(x, kLogAlpha, 4.0);
    for (int s : {kLogThetaAnt, kLogThetaCarry}) {
      problem->SetParameterLowerBound(x, s, std::log(4.0));
      problem->SetParameterUpperBound(x, s, std::log(500.0));
    }
    problem->SetParameterLowerBound(x, kOffset, -0.1);
    problem->SetParameterUpperBound(x, kOffset, 0.1);
    if (resistant) {
      problem->SetParameterLowerBound(x, kLogitRho, -8.0);
      problem->SetParameterUpperBound(x, kLogitRho, 8.0);
    } else {
      problem->SetManifold(x, new ceres::SubsetManifold(kBlockSize, {kLogitRho}));
    }
  }
}

ceres::Solver::Options SolverOptions(const CohenMassaroOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-4;  // relative cost change: ~0.01 % of the cost per step
  std::string why;
  // Without a sparse library, the dense solver.
  if (!so.IsValid(&why)) so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  return so;
}

// Fits parameter `param`'s phonemes on the items' frames, from the table's values into *table,
// the priors centred on `prior`'s values (the table's when null), each frame's model value held
// at `floor` when the frame is at lip contact (AddFrameResiduals); the frames fitted, the RMS
// before and after and the iterations into *summary, the final cost (frames and priors) into
// *final_cost when given. Returns whether any frame was fitted (else the table keeps its values).
bool FitParam(const std::vector<TrainingItem>& items, const ParamRange& range, LabialParam param,
              double floor, const CohenMassaroOptions& options, const PhonemeTable* prior,
              PhonemeTable* table, const std::set<std::string>& resistant,
              CohenMassaroSummary* summary, double* final_cost = nullptr) {
  const int pi = static_cast<int>(param);
  PhonemeBlocks blocks = MakeBlocks(*table, resistant);
  if (prior != nullptr) {
    for (std::size_t k = 0; k < blocks.symbols.size(); ++k) {
      blocks.prior[k] = ToBlock(prior->at(blocks.symbols[k]));
    }
  }
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  const std::vector<ceres::ResidualBlockId> frames = AddFrameResiduals(
      items, pi, FrameStride(items, pi, options), floor, options, &blocks, &problem);
  summary->residuals[pi] = frames.size();
  if (frames.empty()) return false;
  AddPriorsAndBounds(range, options, &blocks, &problem);
  const double n = static_cast<double>(frames.size());
  const double initial_cost = FrameCost(problem, frames);
  ceres::Solver::Summary cs;
  ceres::Solve(SolverOptions(options), &problem, &cs);
  summary->initial_rms_mm[pi] = std::sqrt(2.0 * initial_cost / n);
  summary->final_rms_mm[pi] = std::sqrt(2.0 * FrameCost(problem, frames) / n);
  summary->iterations[pi] = static_cast<int>(cs.iterations.size());
  if (final_cost != nullptr) *final_cost = cs.final_cost;
  for (std::size_t b = 0; b < blocks.symbols.size(); ++b) {
    const auto& x = blocks.values[b];
    (*table)[blocks.symbols[b]] = {x[0], x[1], x[2], x[3], x[4], x[5]};
  }
  return true;
}

}  // namespace

CohenMassaroModel CohenMassaroModel::Fit(const std::vector<TrainingItem>& items,
                                         const ReferenceSet& refset, const Inventory& inventory,
                                         const CohenMassaroOptions& options,
                                         CohenMassaroSummary* summary) {
  if (!options.Check()) throw UsageError("Cohen & Massaro options are invalid");
  const auto started = std::chrono::steady_clock::now();
  CohenMassaroModel model;
  model.options_ = options;
  CohenMassaroSummary local;
  bool any_frame = false;
  // The parameters are independent: each its own phonemes and its own least-squares problem.
  for (LabialParam param : kAllLabialParams) {
    const int pi = static_cast<int>(param);
    const ParamRange& range = refset.ranges[pi];
    model.available_[pi] = range.available;
    model.default_target_[pi] = range.available ? 0.5 * (range.min_mm + range.max_mm) : 0.0;
    if (!range.available) continue;
    InitPhonemes(items, refset, inventory, options, param, model.default_target_[pi],
                 &model.phonemes_[pi], &model.resistant_[pi]);
    PhonemeTable& table = model.phonemes_[pi];
    const bool contact =
        options.lip_contact && param == LabialParam::kLA && std::isfinite(refset.closure.la_mm);
    if (!contact) {
      any_frame = FitParam(items, range, param, -kInf, options, nullptr, &table,
                           model.resistant_[pi], &local) ||
                  any_frame;
      continue;
    }
    // Lip contact: the censored cost is not smooth where a frame meets contact, and a descent can
    // stall there, from the statistics or from the plain fit's optimum, depending on the speaker.
    // Both descents are made; the lower final cost (frames and priors) is kept, ties to the first.
    const PhonemeTable initial = table;
    PhonemeTable warm = table;
    CohenMassaroSummary plain_summary = local, warm_summary;
    if (!FitParam(items, range, param, -kInf, options, nullptr, &warm, model.resistant_[pi],
                  &plain_summary)) {
      continue;
    }
    any_frame = true;
    warm_summary = plain_summary;
    double cold_cost = kInf, warm_cost = kInf;
    FitParam(items, range, param, refset.closure.la_mm, options, nullptr, &table,
             model.resistant_[pi], &local, &cold_cost);
    FitParam(items, range, param, refset.closure.la_mm, options, &initial, &warm,
             model.resistant_[pi], &warm_summary, &warm_cost);
    if (warm_cost < cold_cost) {
      table = std::move(warm);
      local.final_rms_mm[pi] = warm_summary.final_rms_mm[pi];
      local.iterations[pi] = plain_summary.iterations[pi] + warm_summary.iterations[pi];
    }
  }
  if (!any_frame) throw DataError("Cohen & Massaro fit: no training item has frames to fit on");
  local.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Log().info("{}", local.BriefReport());
  if (summary != nullptr) *summary = local;
  return model;
}

ParamTracks CohenMassaroModel::Predict(const PhoneSequence& phones, double start_s,
                                       std::size_t num_frames, double rate_hz) const {
  return PredictFrames(phones, start_s, 0, num_frames, rate_hz);
}

ParamTracks CohenMassaroModel::PredictFrames(const PhoneSequence& phones, double start_s,
                                             std::size_t first_frame, std::size_t num_frames,
                                             double rate_hz) const {
  ParamTracks out;
  out.rate_hz = rate_hz;
  out.start_s = first_frame == 0 ? start_s : start_s + static_cast<double>(first_frame) / rate_hz;
  out.values = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(num_frames), kNumLabialParams,
                                         std::numeric_limits<double>::quiet_NaN());
  const std::vector<Phone>& ph = phones.phones;
  Scratch scratch;
  std::vector<std::array<double, kBlockSize>> blocks(ph.size());
  std::vector<const double*> pointers(ph.size());
  std::vector<Segment> all(ph.size());
  for (LabialParam param : kAllLabialParams) {
    const int pi = static_cast<int>(param);
    if (!available_[pi]) {
      out.available[pi] = false;
      continue;
    }
    // One block per segment: the fitted phoneme, or a weak neutral default for unseen phonemes.
    for (std::size_t s = 0; s < ph.size(); ++s) {
      const std::string sym = SegmentSymbol(ph[s]);
      const CohenMassaroPhoneme* p = Find(param, sym);
      CohenMassaroPhoneme d;
      d.target = default_target_[pi];
      d.log_alpha = -2.0;
      blocks[s] = ToBlock(p != nullptr ? *p : d);
      pointers[s] = blocks[s].data();
      all[s] = {0.5 * (ph[s].start_s + ph[s].end_s), static_cast<int>(s), IsResistant(param, sym)};
    }
    std::size_t lo = 0;
    for (std::size_t f = 0; f < num_frames; ++f) {
      const double t = start_s + static_cast<double>(first_frame + f) / rate_hz;
      while (lo < all.size() && all[lo].centre < t - options_.window_s) ++lo;
      std::size_t hi = lo;
      while (hi < all.size() && all[hi].centre <= t + options_.window_s) ++hi;
      double v = default_target_[pi];
      if (hi > lo) {
        v = ModelEval(all.data() + lo, hi - lo, pointers.data(), t, options_.exponent, &scratch,
                      nullptr);
      }
      out.values(static_cast<Eigen::Index>(f), pi) = v;
    }
  }
  return out;
}

}  // namespace labial
