#include "synthesis/window_model.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <thread>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"
#include "core/parallel.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Index of the first place and manner features (Place::kBilabial, Manner::kPlosive).
constexpr int kPlaceBase = 4, kNumPlaces = 12;
constexpr int kMannerBase = kPlaceBase + kNumPlaces, kNumManners = 8;
constexpr int kVoiced = kMannerBase + kNumManners;  // 24
constexpr int kOpenness = 25, kBackness = 26, kRounded = 27, kUnrounded = 28, kNasal = 29;

// The measured value of column p at time u, linearly interpolated between frames; NaN outside the
// track or next to a gap.
double ValueAt(const ParamTracks& tracks, int p, double u) {
  const double x = (u - tracks.start_s) * tracks.rate_hz;
  const double n = static_cast<double>(tracks.num_frames());
  if (!(x > -1e-6) || !(x < n - 1.0 + 1e-6)) return kNaN;
  const double nearest = std::round(x);
  if (std::abs(x - nearest) < 1e-6) return tracks.values(static_cast<Eigen::Index>(nearest), p);
  const auto i = static_cast<Eigen::Index>(std::floor(x));
  const double w = x - static_cast<double>(i);
  return (1.0 - w) * tracks.values(i, p) + w * tracks.values(i + 1, p);
}

// The model's input layout for a largest context Kmax: offsets j = -Kmax..Kmax, F features each,
// then the constant. A context K <= Kmax is the contiguous block of offsets -K..K.
struct Layout {
  int features = 0;
  int max_context = 0;
  int Size() const { return (2 * max_context + 1) * features + 1; }
  int Intercept() const { return Size() - 1; }
  // The indices of context K in the full layout: its offsets' block, then the constant.
  std::vector<Eigen::Index> Indices(int k) const {
    std::vector<Eigen::Index> idx;
    const int begin = (max_context - k) * features, end = (max_context + k + 1) * features;
    for (int i = begin; i < end; ++i) idx.push_back(i);
    idx.push_back(Intercept());
    return idx;
  }
};

// The sparse inputs of one window: (index in the layout, value).
using SparseRow = std::vector<std::pair<int, double>>;

class SparseCells {
 public:
  explicit SparseCells(const WindowFeatures& features) {
    const Eigen::MatrixXd& s = features.Static();
    nonzero_.resize(static_cast<std::size_t>(s.rows()));
    for (Eigen::Index c = 0; c < s.rows(); ++c) {
      for (Eigen::Index f = 0; f < s.cols(); ++f) {
        if (s(c, f) != 0.0) nonzero_[static_cast<std::size_t>(c)].push_back({int(f), s(c, f)});
      }
    }
  }
  void Append(const WindowFeatures::Cell& cell, int base, SparseRow* row) const {
    for (const auto& [f, v] : nonzero_[static_cast<std::size_t>(cell.code)]) {
      row->push_back({base + f, v});
    }
    row->push_back({base + WindowFeatures::kPosition, cell.position});
    row->push_back({base + WindowFeatures::kDuration, cell.duration});
  }

 private:
  std::vector<std::vector<std::pair<int, double>>> nonzero_;
};

// The averaged window of one parameter as one filter over offsets m = -(K + L) .. K + L:
// filter(m + K + L, f) = (1 / (2L + 1)) sum_{l = -L..L, |m + l| <= K} W((m + l + K) F + f, l + L).
void ComposeFilter(const Eigen::MatrixXd& w, int k, int l_max, int features,
                   Eigen::MatrixXd* filter, double* bias) {
  const int m_max = k + l_max;
  filter->setZero(2 * m_max + 1, features);
  const double scale = 1.0 / (2.0 * l_max + 1.0);
  double b = 0.0;
  for (int l = -l_max; l <= l_max; ++l) {
    const Eigen::Index col = l + l_max;
    b += w(w.rows() - 1, col);
    for (int j = -k; j <= k; ++j) {
      const int m = j - l;
      filter->row(m + m_max) += scale * w.block((j + k) * features, col, features, 1).transpose();
    }
  }
  *bias = scale * b;
}

// A filter's value over cells at offsets -m_max..m_max (cells.size() == 2 m_max + 1 for the
// filter's own m_max, or larger and centred), through the static features' products `table`
// (offsets x codes).
double FilterValue(const Eigen::MatrixXd& filter, const Eigen::MatrixXd& table, double bias,
                   const WindowFeatures::Cell* cells, int cells_m_max) {
  const int m_max = static_cast<int>(filter.rows() / 2);
  double y = bias;
  for (int m = -m_max; m <= m_max; ++m) {
    const WindowFeatures::Cell& c = cells[m + cells_m_max];
    const Eigen::Index r = m + m_max;
    y += table(r, c.code) + c.position * filter(r, WindowFeatures::kPosition) +
         c.duration * filter(r, WindowFeatures::kDuration);
  }
  return y;
}

// One held-out frame: the cells around it and the measured values.
struct HeldOutFrame {
  std::vector<WindowFeatures::Cell> cells;  // offsets -m_max..m_max
  std::array<double, kNumLabialParams> measured{};
};

// The accumulated normal equations of one group of items.
struct Normal {
  Eigen::MatrixXd gram;  // upper triangle accumulated, symmetrised before use
  Eigen::MatrixXd xty;   // layout x (4 (2 Lmax + 1)): parameter-major, then l = -Lmax..Lmax
  std::size_t n = 0;
  std::array<double, kNumLabialParams> lo{}, hi{};
};

int Middle(std::size_t n) { return static_cast<int>(n / 2); }

}  // namespace

std::vector<std::string> WindowFeatures::Names() const {
  std::vector<std::string> names = [] {
    std::vector<std::string> n = {"pause", "vowel", "semivowel", "consonant"};
    for (int p = static_cast<int>(Place::kBilabial); p <= static_cast<int>(Place::kGlottal); ++p) {
      n.push_back(std::string("place=") + FeatureName(static_cast<Place>(p)));
    }
    for (int m = static_cast<int>(Manner::kPlosive); m <= static_cast<int>(Manner::kTap); ++m) {
      n.push_back(std::string("manner=") + FeatureName(static_cast<Manner>(m)));
    }
    for (const char* s : {"voiced", "openness", "backness", "rounded", "unrounded", "nasal",
                          "position", "duration"}) {
      n.emplace_back(s);
    }
    return n;
  }();
  for (const Phoneme& p : inventory_.phonemes()) names.push_back("phoneme=" + p.symbol);
  return names;
}

WindowFeatures::WindowFeatures(const Inventory& inventory) : inventory_(inventory) {
  static_assert(kPlaceBase + kNumPlaces == kMannerBase && kNasal + 1 == kPosition &&
                kPosition + 1 == kDuration);
  const std::vector<Phoneme>& phonemes = inventory.phonemes();
  const int f = kDuration + 1 + static_cast<int>(phonemes.size());
  static_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(phonemes.size()) + 1, f);
  for (std::size_t i = 0; i < phonemes.size(); ++i) {
    const Phoneme& ph = phonemes[i];
    auto row = static_.row(static_cast<Eigen::Index>(i));
    row(1 + static_cast<int>(ph.phoneme_class)) = 1.0;
    if (ph.place != Place::kNone) row(kPlaceBase + static_cast<int>(ph.place) - 1) = 1.0;
    if (ph.manner != Manner::kNone) row(kMannerBase + static_cast<int>(ph.manner) - 1) = 1.0;
    if (ph.voicing == Voicing::kVoiced) row(kVoiced) = 1.0;
    if (ph.height != Height::kNone) {
      row(kOpenness) =
          (static_cast<int>(ph.height) - static_cast<int>(Height::kClose)) /
          static_cast<double>(static_cast<int>(Height::kOpen) - static_cast<int>(Height::kClose));
    }
    if (ph.backness != Backness::kNone) {
      row(kBackness) = 0.5 * (static_cast<int>(ph.backness) - static_cast<int>(Backness::kFront));
    }
    if (ph.rounding == Rounding::kRounded) row(kRounded) = 1.0;
    if (ph.rounding == Rounding::kUnrounded) row(kUnrounded) = 1.0;
    if (ph.nasal) row(kNasal) = 1.0;
    row(kDuration + 1 + static_cast<Eigen::Index>(i)) = 1.0;
  }
  static_(PauseCode(), 0) = 1.0;
}

WindowFeatures::Cell WindowFeatures::At(const std::vector<Phone>& phones, double t) const {
  Cell cell{PauseCode(), 0.5, 3.0};
  // The last phone starting at or before t.
  auto it = std::upper_bound(phones.begin(), phones.end(), t,
                             [](double x, const Phone& p) { return x < p.start_s; });
  if (it == phones.begin()) return cell;
  const Phone& p = *(it - 1);
  if (t > p.end_s) return cell;  // in a gap, or after the last phone
  if (!p.pause) {
    const int index = inventory_.Index(p.symbol);
    if (index < 0) {
      throw DataError(
          "", "phone at " + fmt::format("{:.3f} s", p.start_s),
          "symbol '" + p.symbol + "' is not in the " + inventory_.language() + " inventory");
    }
    cell.code = index;
  }
  const double d = p.duration_s();
  cell.position = d > 0.0 ? std::clamp((t - p.start_s) / d, 0.0, 1.0) : 0.5;
  cell.duration = std::min(3.0, d / 0.1);
  return cell;
}

bool WindowModelOptions::Check() const {
  if (!(step_s > 0.0) || !std::isfinite(step_s) || frame_stride < 1 || threads < 0) return false;
  if (context_steps.empty() || output_steps.empty() || ridge.empty()) return false;
  for (int k : context_steps) {
    if (k < 0 || k > 50) return false;
  }
  for (int l : output_steps) {
    if (l < 0 || l > 50) return false;
  }
  for (double r : ridge) {
    if (!(r > 0.0) || !std::isfinite(r)) return false;
  }
  return true;
}

std::map<std::string, std::string> WindowModelOptions::ToMap() const {
  const auto list = [](const auto& values) {
    std::string out;
    for (const auto v : values) out += fmt::format("{:.17g},", static_cast<double>(v));
    return out;
  };
  return {{"step_s", fmt::format("{:.17g}", step_s)},
          {"context_steps", list(context_steps)},
          {"output_steps", list(output_steps)},
          {"ridge", list(ridge)},
          {"frame_stride", std::to_string(frame_stride)}};
}

std::string WindowCandidate::Name() const {
  return fmt::format("K {}, L {}, lambda {:g}", context_steps, output_steps, ridge);
}

double WindowModelSummary::HeldOutRmseMm(int p) const {
  if (folds == 0 || chosen[p] >= candidates.size()) return kNaN;
  const WindowCandidate& c = candidates[chosen[p]];
  return c.frames[p] > 0 ? std::sqrt(c.sse_mm2[p] / static_cast<double>(c.frames[p])) : kNaN;
}

std::string WindowModelSummary::BriefReport() const {
  std::string out = fmt::format(
      "Window model: {} training windows of up to {} inputs, {} in {:.2f} s\n", samples, features,
      folds > 0
          ? fmt::format("{}-fold cross-validation over {} candidates", folds, candidates.size())
          : std::string("no cross-validation"),
      time_s);
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    if (chosen[pi] >= candidates.size()) continue;
    out += fmt::format("  {}: {} (held-out RMSE {:.3f} mm)\n", LabialParamName(p),
                       candidates[chosen[pi]].Name(), HeldOutRmseMm(pi));
  }
  return out;
}

std::vector<int> ItemFolds(const std::vector<const TrainingItem*>& items, int folds) {
  std::vector<int> fold_of(items.size(), -1);
  if (folds < 2) return fold_of;
  const auto usable = [&](std::size_t k) {
    return items[k]->phones.num_phonemes() > 0 && items[k]->params.num_frames() > 0;
  };
  std::vector<std::size_t> dealt;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (usable(k) && items[k]->category == ItemCategory::kSentence) dealt.push_back(k);
  }
  if (dealt.size() < static_cast<std::size_t>(folds)) {
    dealt.clear();
    for (std::size_t k = 0; k < items.size(); ++k) {
      if (usable(k)) dealt.push_back(k);
    }
    if (dealt.size() < static_cast<std::size_t>(folds)) return fold_of;
  }
  std::sort(dealt.begin(), dealt.end(),
            [&](std::size_t a, std::size_t b) { return items[a]->id < items[b]->id; });
  for (std::size_t s = 0; s < dealt.size(); ++s) {
    fold_of[dealt[s]] = static_cast<int>(s % static_cast<std::size_t>(folds));
  }
  return fold_of;
}

namespace {

// Everything the fit shares between its steps.
struct FitContext {
  const std::vector<const TrainingItem*>& items;
  const std::vector<int>& fold_of;
  int folds = 0;
  const WindowModelOptions& options;
  const WindowFeatures& features;
  const std::vector<double>& fold_contact_mm;  // per fold, or empty
  Layout layout;
  int max_output = 0;
  std::array<bool, kNumLabialParams> modelled{};
  int Columns() const { return kNumLabialParams * (2 * max_output + 1); }
  int Column(int p, int l) const { return p * (2 * max_output + 1) + l + max_output; }
};

// Step 1: the normal equations of every group (fold 0 .. folds - 1, then the items never held
// out), from training windows at every frame_stride-th frame.
std::vector<Normal> Accumulate(const FitContext& cx) {
  const int groups = cx.folds + 1;
  const int d = cx.layout.Size();
  std::vector<Normal> normal(static_cast<std::size_t>(groups));
  for (Normal& n : normal) {
    n.gram = Eigen::MatrixXd::Zero(d, d);
    n.xty = Eigen::MatrixXd::Zero(d, cx.Columns());
    n.lo.fill(std::numeric_limits<double>::infinity());
    n.hi.fill(-std::numeric_limits<double>::infinity());
  }
  const SparseCells sparse(cx.features);
  const double step = cx.options.step_s;
  const int k_max = cx.layout.max_context, l_max = cx.max_output;
  SparseRow row;
  std::vector<double> y(static_cast<std::size_t>(cx.Columns()));
  for (std::size_t i = 0; i < cx.items.size(); ++i) {
    const TrainingItem& item = *cx.items[i];
    const ParamTracks& tr = item.params;
    if (tr.num_frames() == 0 || item.phones.num_phonemes() == 0) continue;
    Normal& g = normal[static_cast<std::size_t>(cx.fold_of[i] < 0 ? cx.folds : cx.fold_of[i])];
    for (std::size_t f = 0; f < tr.num_frames();
         f += static_cast<std::size_t>(cx.options.frame_stride)) {
      const double t = tr.time(f);
      bool valid = true;
      std::fill(y.begin(), y.end(), 0.0);
      for (int p = 0; p < kNumLabialParams && valid; ++p) {
        if (!cx.modelled[p]) continue;
        for (int l = -l_max; l <= l_max && valid; ++l) {
          const double v = ValueAt(tr, p, t + l * step);
          valid = std::isfinite(v);
          y[static_cast<std::size_t>(cx.Column(p, l))] = v;
        }
      }
      if (!valid) continue;
      row.clear();
      for (int j = -k_max; j <= k_max; ++j) {
        sparse.Append(cx.features.At(item.phones.phones, t + j * step),
                      (j + k_max) * cx.layout.features, &row);
      }
      row.push_back({cx.layout.Intercept(), 1.0});
      std::sort(row.begin(), row.end());
      for (std::size_t a = 0; a < row.size(); ++a) {
        const auto [ia, va] = row[a];
        for (std::size_t b = a; b < row.size(); ++b) g.gram(ia, row[b].first) += va * row[b].second;
        for (int c = 0; c < cx.Columns(); ++c) g.xty(ia, c) += va * y[static_cast<std::size_t>(c)];
      }
      for (int p = 0; p < kNumLabialParams; ++p) {
        if (!cx.modelled[p]) continue;
        const double v = y[static_cast<std::size_t>(cx.Column(p, 0))];
        g.lo[p] = std::min(g.lo[p], v);
        g.hi[p] = std::max(g.hi[p], v);
      }
      ++g.n;
    }
  }
  for (Normal& n : normal) n.gram.triangularView<Eigen::StrictlyLower>() = n.gram.transpose();
  return normal;
}

// Sums of the groups, leaving one out (-1: none).
Normal Combine(const std::vector<Normal>& groups, int leave_out) {
  Normal out;
  out.gram = Eigen::MatrixXd::Zero(groups[0].gram.rows(), groups[0].gram.cols());
  out.xty = Eigen::MatrixXd::Zero(groups[0].xty.rows(), groups[0].xty.cols());
  out.lo.fill(std::numeric_limits<double>::infinity());
  out.hi.fill(-std::numeric_limits<double>::infinity());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (static_cast<int>(g) == leave_out) continue;
    out.gram += groups[g].gram;
    out.xty += groups[g].xty;
    out.n += groups[g].n;
    for (int p = 0; p < kNumLabialParams; ++p) {
      out.lo[p] = std::min(out.lo[p], groups[g].lo[p]);
      out.hi[p] = std::max(out.hi[p], groups[g].hi[p]);
    }
  }
  return out;
}

// The ridge solution of context K for every output column: (G/n + lambda D) W = X^T Y / n, D the
// identity but for the constant.
Eigen::MatrixXd Solve(const Normal& normal, const Layout& layout, int k, double ridge) {
  const std::vector<Eigen::Index> idx = layout.Indices(k);
  const double n = static_cast<double>(std::max<std::size_t>(1, normal.n));
  Eigen::MatrixXd a = normal.gram(idx, idx) / n;
  a.diagonal().array() += ridge;
  a(a.rows() - 1, a.cols() - 1) -= ridge;
  // A tiny floor keeps features never seen in training (all-zero rows) determined.
  a.diagonal().array() += 1e-12;
  const Eigen::MatrixXd b = normal.xty(idx, Eigen::all) / n;
  return a.llt().solve(b);
}

// The held-out frames of one fold: every frame of its items, with the cells around it.
std::vector<HeldOutFrame> HeldOut(const FitContext& cx, int fold) {
  std::vector<HeldOutFrame> out;
  const int m_max = cx.layout.max_context + cx.max_output;
  for (std::size_t i = 0; i < cx.items.size(); ++i) {
    if (cx.fold_of[i] != fold) continue;
    const TrainingItem& item = *cx.items[i];
    const ParamTracks& tr = item.params;
    for (std::size_t f = 0; f < tr.num_frames(); ++f) {
      HeldOutFrame h;
      bool any = false;
      for (int p = 0; p < kNumLabialParams; ++p) {
        h.measured[p] = cx.modelled[p] ? tr.values(static_cast<Eigen::Index>(f), p) : kNaN;
        any = any || std::isfinite(h.measured[p]);
      }
      if (!any) continue;
      const double t = tr.time(f);
      for (int m = -m_max; m <= m_max; ++m) {
        h.cells.push_back(cx.features.At(item.phones.phones, t + m * cx.options.step_s));
      }
      out.push_back(std::move(h));
    }
  }
  return out;
}

// Step 2: one fold's held-out errors for every candidate (K-major, then L, then lambda).
std::vector<WindowCandidate> EvaluateFold(const FitContext& cx, const std::vector<Normal>& groups,
                                          int fold) {
  const Normal train = Combine(groups, fold);
  const std::vector<HeldOutFrame> held = HeldOut(cx, fold);
  // The held-out LA stops at the fold's lip contact, as synthesis stops it.
  const double contact =
      cx.fold_contact_mm.empty() ? kNaN : cx.fold_contact_mm[static_cast<std::size_t>(fold)];
  const int m_cells = cx.layout.max_context + cx.max_output;
  std::vector<WindowCandidate> out;
  Eigen::MatrixXd filter, table;
  for (int k : cx.options.context_steps) {
    for (int l : cx.options.output_steps) {
      for (double ridge : cx.options.ridge) {
        WindowCandidate c{k, l, ridge, {}, {}};
        out.push_back(c);
      }
    }
  }
  for (std::size_t ki = 0; ki < cx.options.context_steps.size(); ++ki) {
    const int k = cx.options.context_steps[ki];
    for (std::size_t ri = 0; ri < cx.options.ridge.size(); ++ri) {
      const Eigen::MatrixXd w_all = Solve(train, cx.layout, k, cx.options.ridge[ri]);
      for (std::size_t li = 0; li < cx.options.output_steps.size(); ++li) {
        const int l = cx.options.output_steps[li];
        WindowCandidate& c =
            out[(ki * cx.options.output_steps.size() + li) * cx.options.ridge.size() + ri];
        for (int p = 0; p < kNumLabialParams; ++p) {
          if (!cx.modelled[p]) continue;
          const Eigen::MatrixXd w = w_all.middleCols(cx.Column(p, -l), 2 * l + 1);
          double bias = 0.0;
          ComposeFilter(w, k, l, cx.layout.features, &filter, &bias);
          table = filter * cx.features.Static().transpose();
          for (const HeldOutFrame& h : held) {
            if (!std::isfinite(h.measured[p])) continue;
            double y = FilterValue(filter, table, bias, h.cells.data(), m_cells);
            y = std::clamp(y, train.lo[p], train.hi[p]);
            if (p == static_cast<int>(LabialParam::kLA) && y < contact) y = contact;
            c.sse_mm2[p] += (y - h.measured[p]) * (y - h.measured[p]);
            ++c.frames[p];
          }
        }
      }
    }
  }
  return out;
}

// The fit's shared state: the layout of the largest K and L, and the parameters modelled (those
// every item with frames and phonemes has). Throws DataError when no item has both.
FitContext MakeContext(const std::vector<const TrainingItem*>& items,
                       const std::vector<int>& fold_of, int folds,
                       const WindowModelOptions& options, const WindowFeatures& features,
                       const std::vector<double>& fold_contact_mm) {
  FitContext cx{items, fold_of, folds, options, features, fold_contact_mm, {}, 0, {}};
  cx.layout.features = features.Size();
  cx.layout.max_context =
      *std::max_element(options.context_steps.begin(), options.context_steps.end());
  cx.max_output = *std::max_element(options.output_steps.begin(), options.output_steps.end());
  cx.modelled.fill(true);
  bool any = false;
  for (const TrainingItem* item : items) {
    if (item->params.num_frames() == 0 || item->phones.num_phonemes() == 0) continue;
    any = true;
    for (int p = 0; p < kNumLabialParams; ++p)
      cx.modelled[p] = cx.modelled[p] && item->params.available[p];
  }
  if (!any) throw DataError("window model: no training item has frames and phonemes");
  return cx;
}

// Step 2, the cross-validation: one job per fold (EvaluateFold), in parallel, summed in fold
// order (the figures do not depend on the number of threads). A failure is rethrown as
// ParallelFor does (core/parallel.h): the lowest failed fold's.
std::vector<WindowCandidate> CrossValidate(const FitContext& cx,
                                           const std::vector<Normal>& groups) {
  const int folds = cx.folds;
  std::vector<std::vector<WindowCandidate>> per_fold(static_cast<std::size_t>(folds));
  ParallelFor(per_fold.size(), cx.options.threads,
              [&](std::size_t f) { per_fold[f] = EvaluateFold(cx, groups, static_cast<int>(f)); });
  std::vector<WindowCandidate> candidates = per_fold[0];
  for (std::size_t f = 1; f < per_fold.size(); ++f) {
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        candidates[c].sse_mm2[p] += per_fold[f][c].sse_mm2[p];
        candidates[c].frames[p] += per_fold[f][c].frames[p];
      }
    }
  }
  return candidates;
}

// Per parameter, the candidate of least pooled held-out MSE (ties: the earlier candidate).
std::array<std::size_t, kNumLabialParams> ChooseCandidates(
    const std::vector<WindowCandidate>& candidates) {
  std::array<std::size_t, kNumLabialParams> chosen{};
  for (int p = 0; p < kNumLabialParams; ++p) {
    std::size_t best = 0;
    double best_mse = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const WindowCandidate& w = candidates[c];
      if (w.frames[p] == 0) continue;
      const double mse = w.sse_mm2[p] / static_cast<double>(w.frames[p]);
      if (mse < best_mse - 1e-15) best = c, best_mse = mse;
    }
    chosen[p] = best;
  }
  return chosen;
}

// The held-out predictions of fold `fold`'s items at each parameter's chosen candidate, from the
// model trained without the fold, on each item's own grid, into (*out)[i] for item i (the
// evaluation of EvaluateFold for that candidate, kept per frame).
void PredictHeldOut(const FitContext& cx, const std::vector<Normal>& groups,
                    const WindowModelSummary& summary, int fold, std::vector<ParamTracks>* out) {
  const Normal train = Combine(groups, fold);
  const int m_cells = cx.layout.max_context + cx.max_output;
  Eigen::MatrixXd filter, table;
  std::vector<WindowFeatures::Cell> cells;
  for (std::size_t i = 0; i < cx.items.size(); ++i) {
    if (cx.fold_of[i] != fold) continue;
    const ParamTracks& measured = cx.items[i]->params;
    ParamTracks& tr = (*out)[i];
    tr.rate_hz = measured.rate_hz;
    tr.start_s = measured.start_s;
    tr.values = Eigen::MatrixXd::Constant(measured.values.rows(), kNumLabialParams, kNaN);
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!cx.modelled[p]) continue;
    const WindowCandidate& c = summary.candidates[summary.chosen[p]];
    const Eigen::MatrixXd w =
        Solve(train, cx.layout, c.context_steps, c.ridge)
            .middleCols(cx.Column(p, -c.output_steps), 2 * c.output_steps + 1);
    double bias = 0.0;
    ComposeFilter(w, c.context_steps, c.output_steps, cx.layout.features, &filter, &bias);
    table = filter * cx.features.Static().transpose();
    for (std::size_t i = 0; i < cx.items.size(); ++i) {
      if (cx.fold_of[i] != fold) continue;
      const TrainingItem& item = *cx.items[i];
      ParamTracks& tr = (*out)[i];
      tr.available[p] = true;
      for (std::size_t f = 0; f < item.params.num_frames(); ++f) {
        const double t = item.params.time(f);
        cells.clear();
        for (int m = -m_cells; m <= m_cells; ++m) {
          cells.push_back(cx.features.At(item.phones.phones, t + m * cx.options.step_s));
        }
        const double y = FilterValue(filter, table, bias, cells.data(), m_cells);
        tr.values(static_cast<Eigen::Index>(f), p) = std::clamp(y, train.lo[p], train.hi[p]);
      }
    }
  }
}

// Step 3: the final model of each modelled parameter on every item, at its chosen candidate.
// Throws DataError when no frame gives a training window.
WindowModelData FitFinal(const FitContext& cx, const std::vector<Normal>& groups,
                         WindowModelSummary* summary) {
  const Normal all = Combine(groups, -1);
  if (all.n == 0) throw DataError("window model: no training window (every frame has a gap)");
  summary->samples = all.n;
  WindowModelData data;
  data.fitted = true;
  data.step_s = cx.options.step_s;
  data.features = cx.features.Names();
  data.method =
      cx.folds >= 2
          ? fmt::format(
                "K, L and lambda per parameter by {}-fold "
                "cross-validation over {} candidates, {} training windows",
                cx.folds, summary->candidates.size(), all.n)
          : fmt::format("K, L and lambda as given (no folds), {} training windows", all.n);
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!cx.modelled[p]) continue;
    const WindowCandidate& c = summary->candidates[summary->chosen[p]];
    WindowParamModel& m = data.params[p];
    m.fitted = true;
    m.context_steps = c.context_steps;
    m.output_steps = c.output_steps;
    m.ridge = c.ridge;
    m.min_mm = all.lo[p];
    m.max_mm = all.hi[p];
    m.weights = Solve(all, cx.layout, c.context_steps, c.ridge)
                    .middleCols(cx.Column(p, -c.output_steps), 2 * c.output_steps + 1);
  }
  return data;
}

}  // namespace

WindowModelData FitWindowModel(const std::vector<const TrainingItem*>& items,
                               const std::vector<int>& fold_of, int folds,
                               const Inventory& inventory, const WindowModelOptions& options,
                               WindowModelSummary* summary_out, std::vector<ParamTracks>* held_out,
                               const std::vector<double>& fold_contact_mm) {
  if (!options.Check()) throw UsageError("window model options are invalid");
  if (fold_of.size() != items.size()) throw UsageError("window model: one fold per item");
  const auto started = std::chrono::steady_clock::now();
  if (folds < 2) folds = 0;
  for (int f : fold_of) {
    if (f < -1 || f >= std::max(folds, 0) || (folds == 0 && f != -1)) {
      throw UsageError(fmt::format("window model: fold {} out of 0..{}", f, folds - 1));
    }
  }
  const WindowFeatures features(inventory);
  if (!fold_contact_mm.empty() && fold_contact_mm.size() != static_cast<std::size_t>(folds)) {
    throw UsageError("window model: one lip contact per fold");
  }
  const FitContext cx = MakeContext(items, fold_of, folds, options, features, fold_contact_mm);

  // Step 1: every group's normal equations, once; the folds' trainings are sums of them.
  const std::vector<Normal> groups = Accumulate(cx);
  WindowModelSummary summary;
  summary.folds = folds;
  summary.features = static_cast<std::size_t>(cx.layout.Size());
  if (folds >= 2) {
    summary.candidates = CrossValidate(cx, groups);
    summary.chosen = ChooseCandidates(summary.candidates);
  } else {
    // No folds: the first K, the middle L and lambda.
    WindowCandidate c{options.context_steps.front(),
                      options.output_steps[Middle(options.output_steps.size())],
                      options.ridge[Middle(options.ridge.size())],
                      {},
                      {}};
    summary.candidates.push_back(c);
    summary.chosen.fill(0);
  }
  if (held_out != nullptr) {
    held_out->assign(items.size(), ParamTracks{});
    if (folds >= 2) {
      ParallelFor(static_cast<std::size_t>(folds), options.threads, [&](std::size_t f) {
        PredictHeldOut(cx, groups, summary, static_cast<int>(f), held_out);
      });
    }
  }
  WindowModelData data = FitFinal(cx, groups, &summary);
  summary.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Log().debug("{}", summary.BriefReport());
  if (summary_out != nullptr) *summary_out = std::move(summary);
  return data;
}

WindowModel::WindowModel(const WindowModelData& data, const Inventory& inventory)
    : data_(data), features_(inventory) {
  if (!data.fitted) throw DataError("", "/models/window", "the reference set has no window model");
  if (data.features != features_.Names()) {
    throw DataError("", "/models/window/features",
                    "the window model's features are not this labial's (trained by another "
                    "version); retrain the reference set");
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    const WindowParamModel& m = data_.params[p];
    if (!m.fitted) continue;
    const int f = features_.Size();
    if (m.weights.rows() != (2 * m.context_steps + 1) * f + 1 ||
        m.weights.cols() != 2 * m.output_steps + 1) {
      throw DataError(
          "",
          fmt::format("/models/window/{}/weights", LabialParamName(static_cast<LabialParam>(p))),
          "weights of the wrong shape");
    }
    ComposeFilter(m.weights, m.context_steps, m.output_steps, f, &filters_[p], &bias_[p]);
    tables_[p] = filters_[p] * features_.Static().transpose();
  }
}

ParamTracks WindowModel::Predict(const PhoneSequence& phones, double start_s,
                                 std::size_t num_frames, double rate_hz) const {
  return PredictFrames(phones, start_s, 0, num_frames, rate_hz);
}

ParamTracks WindowModel::PredictFrames(const PhoneSequence& phones, double start_s,
                                       std::size_t first_frame, std::size_t num_frames,
                                       double rate_hz) const {
  ParamTracks out;
  out.rate_hz = rate_hz;
  out.start_s = first_frame == 0 ? start_s : start_s + static_cast<double>(first_frame) / rate_hz;
  out.values =
      Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(num_frames), kNumLabialParams, kNaN);
  int m_max = 0;
  for (int p = 0; p < kNumLabialParams; ++p) {
    out.available[p] = data_.params[p].fitted;
    if (!out.available[p]) continue;
    m_max = std::max(m_max, static_cast<int>(filters_[p].rows() / 2));
  }
  std::vector<WindowFeatures::Cell> cells(static_cast<std::size_t>(2 * m_max + 1));
  for (std::size_t f = 0; f < num_frames; ++f) {
    const double t = start_s + static_cast<double>(first_frame + f) / rate_hz;
    for (int m = -m_max; m <= m_max; ++m) {
      cells[static_cast<std::size_t>(m + m_max)] =
          features_.At(phones.phones, t + m * data_.step_s);
    }
    for (int p = 0; p < kNumLabialParams; ++p) {
      if (!out.available[p]) continue;
      const WindowParamModel& m = data_.params[p];
      const double y = FilterValue(filters_[p], tables_[p], bias_[p], cells.data(), m_max);
      out.values(static_cast<Eigen::Index>(f), p) = std::clamp(y, m.min_mm, m.max_mm);
    }
  }
  return out;
}

}  // namespace labial
