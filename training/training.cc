#include "training/training.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <regex>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"
#include "core/parallel.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int Index(LabialParam p) { return static_cast<int>(p); }

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s / static_cast<double>(v.size());
}

double SampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// Frames whose time lies in [a, b], clipped to the tracks.
std::pair<Eigen::Index, Eigen::Index> FrameRange(const ParamTracks& tracks, double a, double b) {
  const double first = std::ceil((a - tracks.start_s) * tracks.rate_hz - 1e-9);
  const double last = std::floor((b - tracks.start_s) * tracks.rate_hz + 1e-9);
  const Eigen::Index n = tracks.values.rows();
  const Eigen::Index f0 = static_cast<Eigen::Index>(std::max(0.0, first));
  const Eigen::Index f1 = static_cast<Eigen::Index>(std::min(static_cast<double>(n - 1), last));
  return {f0, f1};
}

struct Accumulator {
  std::size_t count = 0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double sum = 0.0;
  std::size_t samples = 0;
  std::vector<double> centres;

  void AddSegment(const ParamTracks& tracks, int col, double a, double b, double fraction) {
    auto [f0, f1] = FrameRange(tracks, a, b);
    bool any = false;
    for (Eigen::Index f = f0; f <= f1; ++f) {
      const double v = tracks.values(f, col);
      if (!std::isfinite(v)) continue;
      min = std::min(min, v);
      max = std::max(max, v);
      sum += v;
      ++samples;
      any = true;
    }
    const double c = CentreValue(tracks, col, a, b, fraction);
    if (std::isfinite(c)) {
      centres.push_back(c);
      if (!any) min = std::min(min, c), max = std::max(max, c), sum += c, ++samples;
    }
    if (any || std::isfinite(c)) ++count;
  }
  ValueStats ToStats() const {
    ValueStats s;
    s.count = count;
    if (samples == 0) return s;
    s.min_mm = min;
    s.max_mm = max;
    s.mean_mm = sum / static_cast<double>(samples);
    s.centre_mean_mm = centres.empty() ? kNaN : Mean(centres);
    s.centre_sd_mm = SampleSd(centres);
    return s;
  }
};

std::string Neighbour(const PhoneSequence& seq, std::size_t i, int step) {
  const long j = static_cast<long>(i) + step;
  if (j < 0 || j >= static_cast<long>(seq.phones.size())) return "#";
  const Phone& p = seq.phones[static_cast<std::size_t>(j)];
  return p.pause ? "#" : p.symbol;
}

bool IsPause(const Phone& p) { return p.pause || p.symbol == kPauseSymbol; }

bool IsVowelSymbol(const Inventory& inventory, const std::string& symbol) {
  const Phoneme* ph = inventory.Find(symbol);
  return ph != nullptr && ph->is_vowel();
}

struct FitJob {
  std::size_t item = 0;
  TransitionRecord record;
  TransitionSamples samples;
  double first_duration_s = 0.0;
  double last_duration_s = 0.0;
  SigmoidFit fit;
};

std::string ReasonCategory(const std::string& reason) {
  // Numbers (not digits inside words such as "t0") become N.
  static const std::regex number(R"((^|[^A-Za-z0-9_.])[-+]?[0-9]*\.?[0-9]+(e[-+]?[0-9]+)?)");
  std::string out = std::regex_replace(reason, number, "$1N");
  const std::size_t paren = out.find(" (");
  if (paren != std::string::npos) out = out.substr(0, paren);
  return out;
}

}  // namespace

double CentreValue(const ParamTracks& tracks, int col, double a, double b, double fraction) {
  const double mid = 0.5 * (a + b), half = 0.5 * fraction * (b - a);
  auto [f0, f1] = FrameRange(tracks, mid - half, mid + half);
  double sum = 0.0;
  int n = 0;
  for (Eigen::Index f = f0; f <= f1; ++f) {
    const double v = tracks.values(f, col);
    if (std::isfinite(v)) sum += v, ++n;
  }
  if (n > 0) return sum / n;
  const double pos = std::round((mid - tracks.start_s) * tracks.rate_hz);
  if (pos < 0 || pos >= static_cast<double>(tracks.values.rows())) return kNaN;
  return tracks.values(static_cast<Eigen::Index>(pos), col);
}

double TrainingOptions::AdoptSpreadPercent(LabialParam param) const {
  const double v = param_adopt_spread_percent[Index(param)];
  return std::isnan(v) ? adopt_spread_percent : v;
}

bool TrainingOptions::Check() const {
  for (double v : param_adopt_spread_percent) {
    if (!std::isnan(v) && !(v >= 0.0 && v <= release_spread_percent)) return false;
  }
  return fit.Check() && release_spread_percent > 0.0 && release_max_divergence >= 0.0 &&
         adopt_spread_percent >= 0.0 && adopt_spread_percent <= release_spread_percent &&
         min_occurrences >= 2 && st_on_pr_max_correlation >= -1.0 &&
         st_on_pr_max_correlation <= 0.0 && range_low_percentile >= 0.0 &&
         range_high_percentile <= 100.0 && range_low_percentile < range_high_percentile &&
         centre_fraction > 0.0 && centre_fraction <= 1.0 && min_transition_s >= 0.0 &&
         rest_min_pause_s >= 0.0 && pause_reach_s >= 0.0 && std::isfinite(pause_reach_s) &&
         max_lag_s >= 0.0 && max_lag_s <= 1.0 && lag_step_s >= 1e-3 && num_threads >= 0;
}

std::map<std::string, std::string> TrainingOptions::ToMap() const {
  auto d = [](double x) { return fmt::format("{}", x); };
  return {
      {"fit.min_c_per_s", d(fit.min_c_per_s)},
      {"fit.max_c_per_s", d(fit.max_c_per_s)},
      {"fit.loss", RobustLossName(fit.loss)},
      {"fit.loss_scale_percent", d(fit.loss_scale_percent)},
      {"fit.max_iterations", fmt::format("{}", fit.max_iterations)},
      {"fit.max_rms_percent", d(fit.max_rms_percent)},
      {"fit.min_samples", fmt::format("{}", fit.min_samples)},
      {"fit.max_gap_fraction", d(fit.max_gap_fraction)},
      {"fit.flat_amplitude_percent", d(fit.flat_amplitude_percent)},
      {"fit.flat_c_per_s", d(fit.flat_c_per_s)},
      {"fit.t0_edge_fraction", d(fit.t0_edge_fraction)},
      {"fit.edge_fits_as_flat", fit.edge_fits_as_flat ? "1" : "0"},
      {"fit.max_virtual_percent", d(fit.max_virtual_percent)},
      {"train_split_only", train_split_only ? "true" : "false"},
      {"refine_constraints", refine_constraints ? "true" : "false"},
      {"release_spread_percent", d(release_spread_percent)},
      {"release_max_divergence", d(release_max_divergence)},
      {"release_vowels", release_vowels ? "true" : "false"},
      {"adopt_spread_percent", d(adopt_spread_percent)},
      {"adopt_spread_percent.LA", d(AdoptSpreadPercent(LabialParam::kLA))},
      {"adopt_spread_percent.PR", d(AdoptSpreadPercent(LabialParam::kPR))},
      {"adopt_spread_percent.ST", d(AdoptSpreadPercent(LabialParam::kST))},
      {"adopt_spread_percent.JA", d(AdoptSpreadPercent(LabialParam::kJA))},
      {"min_occurrences", fmt::format("{}", min_occurrences)},
      {"lip_contact", lip_contact ? "true" : "false"},
      {"use_st_on_pr", use_st_on_pr ? "true" : "false"},
      {"st_on_pr_max_correlation", d(st_on_pr_max_correlation)},
      {"range_low_percentile", d(range_low_percentile)},
      {"range_high_percentile", d(range_high_percentile)},
      {"centre_fraction", d(centre_fraction)},
      {"min_transition_s", d(min_transition_s)},
      {"rest_min_pause_s", d(rest_min_pause_s)},
      {"pause_transitions", pause_transitions ? "true" : "false"},
      {"pause_reach_s", d(pause_reach_s)},
      {"measure_lag", measure_lag ? "true" : "false"},
      {"max_lag_s", d(max_lag_s)},
      {"lag_step_s", d(lag_step_s)},
  };
}

double ParamTrainingSummary::FitErrorPercentile(double q) const {
  return Percentile(fit_errors_percent, q);
}

std::map<std::string, std::size_t> TrainingSummary::RejectionReasons(LabialParam param) const {
  std::map<std::string, std::size_t> out;
  for (const TransitionRecord& t : transitions) {
    if (t.key.param == param && !t.accepted) ++out[ReasonCategory(t.reason)];
  }
  return out;
}

std::string TrainingSummary::BriefReport() const {
  std::string out =
      fmt::format("Training: {} items given, {} used, {} isolated vowels, {} phonemes, {:.2f} s\n",
                  items_given, items_used, vowel_items, phonemes, time_s);
  out += fmt::format("  lag behind the phones: LA {:.0f}, PR {:.0f}, ST {:.0f}, JA {:.0f} ms\n",
                     1e3 * lag_s[0], 1e3 * lag_s[1], 1e3 * lag_s[2], 1e3 * lag_s[3]);
  for (LabialParam p : kAllLabialParams) {
    const ParamTrainingSummary& s = params[Index(p)];
    if (!s.available) {
      out += fmt::format("  {}: not available in the recordings\n", LabialParamName(p));
      continue;
    }
    out += fmt::format(
        "  {}: {} transitions, {} fitted ({} flat, {} of them at the window's edge), {} rejected; "
        "{} references; fit error % of range: median {:.2f}, p90 {:.2f}, max {:.2f}\n",
        LabialParamName(p), s.transitions_found, s.transitions_fitted, s.transitions_flat,
        s.transitions_at_edge, s.transitions_rejected, s.references, s.FitErrorPercentile(50),
        s.FitErrorPercentile(90), s.FitErrorPercentile(100));
    for (const auto& [reason, n] : RejectionReasons(p)) {
      out += fmt::format("      rejected {:>5}: {}\n", n, reason);
    }
  }
  return out;
}

ConstraintTable PriorConstraintTable(const Inventory& inventory) {
  ConstraintTable table;
  for (LabialParam p : kAllLabialParams) {
    for (const Phoneme& ph : inventory.phonemes()) {
      ConstraintEntry e;
      e.phoneme = ph.symbol;
      e.param = p;
      e.prior = ph.Constrains(p);
      e.constrains = e.prior;
      e.spread_percent = kNaN;
      e.context_spread_percent = kNaN;
      e.reason = "prior";
      table.entries.push_back(std::move(e));
    }
  }
  return table;
}

double PauseAnchor(const std::vector<Phone>& phones, std::size_t i, double reach_s) {
  const Phone& p = phones[i];
  bool before = false, after = false;
  for (std::size_t k = 0; k < i && !before; ++k) before = !IsPause(phones[k]);
  for (std::size_t k = i + 1; k < phones.size() && !after; ++k) after = !IsPause(phones[k]);
  const double reach = std::max(0.0, reach_s);
  if (!before && after) return std::max(p.start_s, p.end_s - reach);
  if (before && !after) return std::min(p.end_s, p.start_s + reach);
  return 0.5 * (p.start_s + p.end_s);
}

std::vector<std::pair<std::size_t, std::size_t>> RelevantTransitions(
    const PhoneSequence& phones, LabialParam param, const ConstraintTable& constraints,
    double boundary_pause_s) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  bool have_previous = false;
  std::size_t previous = 0;
  for (std::size_t i = 0; i < phones.phones.size(); ++i) {
    const Phone& ph = phones.phones[i];
    if (IsPause(ph)) {
      if (ph.duration_s() >= boundary_pause_s) {
        // A phrase boundary: the end of one chain and the start of the next.
        if (have_previous && !IsPause(phones.phones[previous])) out.emplace_back(previous, i);
        previous = i;
        have_previous = true;
      } else {
        have_previous = false;  // a pause ends the chain
      }
      continue;
    }
    if (!constraints.Constrains(ph.symbol, param)) continue;
    if (have_previous) out.emplace_back(previous, i);
    previous = i;
    have_previous = true;
  }
  return out;
}

std::optional<SigmoidFit> SigmoidFitCache::Find(const Key& key) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = fits_.find(key);
  if (it == fits_.end()) return std::nullopt;
  ++hits_;
  return it->second;
}

void SigmoidFitCache::Put(const Key& key, const SigmoidFit& fit) {
  const std::lock_guard<std::mutex> lock(mutex_);
  fits_.emplace(key, fit);
}

std::size_t SigmoidFitCache::hits() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

std::size_t SigmoidFitCache::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return fits_.size();
}

namespace {

// The items to train on (the train split unless told otherwise), checked: tracks of frames x 4 at a
// positive rate, phones of the inventory that do not end before they start.
std::vector<const TrainingItem*> CheckedItems(const std::vector<TrainingItem>& all_items,
                                              const Inventory& inventory,
                                              const TrainingOptions& options,
                                              TrainingSummary* summary_out) {
  TrainingSummary& summary = *summary_out;
  std::vector<const TrainingItem*> items;
  for (const TrainingItem& item : all_items) {
    if (options.train_split_only && item.split != Split::kTrain) continue;
    const std::string place = "item " + item.id;
    if (!(item.params.rate_hz > 0.0)) {
      throw DataError({}, place,
                      fmt::format("parameter tracks have rate {} Hz", item.params.rate_hz));
    }
    if (item.params.values.rows() == 0 || item.params.values.cols() != kNumLabialParams) {
      throw DataError({}, place,
                      fmt::format("parameter tracks are {} x {}, expected frames x 4",
                                  item.params.values.rows(), item.params.values.cols()));
    }
    for (std::size_t i = 0; i < item.phones.phones.size(); ++i) {
      const Phone& ph = item.phones.phones[i];
      if (IsPause(ph)) continue;
      if (inventory.Find(ph.symbol) == nullptr) {
        throw DataError({}, place,
                        fmt::format("phone {} '{}' is not in the {} inventory", i + 1, ph.symbol,
                                    inventory.language()));
      }
      if (!(ph.end_s >= ph.start_s)) {
        throw DataError({}, place,
                        fmt::format("phone {} '{}' ends before it starts", i + 1, ph.symbol));
      }
    }
    if (!item.phones.phones.empty()) {
      const double end = item.phones.phones.back().end_s;
      const double track_end = item.params.start_s + item.params.duration_s();
      if (end > track_end + 2.0 / item.params.rate_hz) {
        Log().warn("item {}: the annotation ends at {:.3f} s, after the tracks ({:.3f} s)", item.id,
                   end, track_end);
      }
    }
    items.push_back(&item);
    summary.items_used++;
    if (item.category == ItemCategory::kVowel) summary.vowel_items++;
    summary.phonemes += item.phones.num_phonemes();
  }
  if (items.empty()) {
    throw DataError(options.train_split_only ? "no item of split 'train' to train on"
                                             : "no item to train on");
  }
  return items;
}

// 1. The range of each parameter over the training samples: the "% of range" denominators.
std::array<ParamRange, kNumLabialParams> MeasureRanges(
    const std::vector<const TrainingItem*>& items, const TrainingOptions& options) {
  std::array<ParamRange, kNumLabialParams> ranges;
  for (LabialParam p : kAllLabialParams) {
    const int c = Index(p);
    std::vector<double> values;
    for (const TrainingItem* item : items) {
      if (!item->params.available[c]) continue;
      for (Eigen::Index f = 0; f < item->params.values.rows(); ++f) {
        const double v = item->params.values(f, c);
        if (std::isfinite(v)) values.push_back(v);
      }
    }
    ParamRange& r = ranges[c];
    if (values.empty()) continue;
    r.min_mm = Percentile(values, options.range_low_percentile);
    r.max_mm = Percentile(values, options.range_high_percentile);
    r.available = r.span_mm() > 0.0;
  }
  return ranges;
}

// 2. Per-phoneme statistics (overall and by context, the rest posture as the pause symbol's) and
// the isolated-vowel references, into `set` (whose ranges are known).
void MeasurePhonemes(const std::vector<const TrainingItem*>& items, const Inventory& inventory,
                     const TrainingOptions& options, ReferenceSet* set_out) {
  ReferenceSet& set = *set_out;
  std::map<std::pair<int, std::string>, Accumulator> overall;
  std::map<std::pair<int, std::string>, std::map<std::string, Accumulator>> by_context;
  std::map<std::string, std::vector<std::pair<std::string, std::array<double, 4>>>> vowel_samples;
  for (const TrainingItem* item : items) {
    const PhoneSequence& seq = item->phones;
    for (std::size_t i = 0; i < seq.phones.size(); ++i) {
      const Phone& ph = seq.phones[i];
      if (IsPause(ph)) {
        // The rest posture: statistics of the pause symbol over the long pauses.
        if (ph.duration_s() < options.rest_min_pause_s) continue;
        // Measured around the pause's anchor (where it is farthest from speech), over
        // centre_fraction of the pause, within the pause.
        const double anchor = PauseAnchor(seq.phones, i, options.pause_reach_s);
        const double half = 0.5 * options.centre_fraction * ph.duration_s();
        const double a = std::clamp(anchor - half, ph.start_s, ph.end_s - 2.0 * half);
        for (LabialParam p : kAllLabialParams) {
          const int c = Index(p);
          if (!item->params.available[c] || !set.ranges[c].available) continue;
          // AddSegment's centre value is the mean over the middle centre_fraction of [a, b]:
          // here the whole sub-interval around the anchor.
          Accumulator& acc = overall[{c, std::string(kPauseSymbol)}];
          acc.AddSegment(item->params, c, a, a + 2.0 * half, 1.0);
        }
        continue;
      }
      const std::string context = Neighbour(seq, i, -1) + "_" + Neighbour(seq, i, +1);
      for (LabialParam p : kAllLabialParams) {
        const int c = Index(p);
        if (!item->params.available[c] || !set.ranges[c].available) continue;
        overall[{c, ph.symbol}].AddSegment(item->params, c, ph.start_s, ph.end_s,
                                           options.centre_fraction);
        by_context[{c, ph.symbol}][context].AddSegment(item->params, c, ph.start_s, ph.end_s,
                                                       options.centre_fraction);
      }
    }
    if (item->category == ItemCategory::kVowel) {
      // The item's vowel: its longest vowel segment.
      const Phone* best = nullptr;
      for (const Phone& ph : seq.phones) {
        if (IsPause(ph)) continue;
        const Phoneme* phon = inventory.Find(ph.symbol);
        if (phon != nullptr && phon->is_vowel() &&
            (best == nullptr || ph.duration_s() > best->duration_s())) {
          best = &ph;
        }
      }
      if (best == nullptr) {
        Log().warn("item {}: category vowel but no vowel in its phones; not a vowel reference",
                   item->id);
      } else {
        std::array<double, 4> v;
        for (int c = 0; c < kNumLabialParams; ++c) {
          v[c] = item->params.available[c] ? CentreValue(item->params, c, best->start_s,
                                                         best->end_s, options.centre_fraction)
                                           : kNaN;
        }
        vowel_samples[best->symbol].emplace_back(item->id, v);
      }
    }
  }
  for (const auto& [key, acc] : overall) {
    PhonemeStats s;
    s.param = static_cast<LabialParam>(key.first);
    s.phoneme = key.second;
    s.all = acc.ToStats();
    std::vector<double> context_means;
    for (const auto& [context, cacc] : by_context[key]) {
      s.by_context[context] = cacc.ToStats();
      if (!cacc.centres.empty()) context_means.push_back(Mean(cacc.centres));
    }
    s.context_sd_mm = SampleSd(context_means);
    set.phoneme_stats.push_back(std::move(s));
  }
  for (const auto& [phoneme, recs] : vowel_samples) {
    VowelReference v;
    v.phoneme = phoneme;
    v.count = recs.size();
    for (int c = 0; c < kNumLabialParams; ++c) {
      std::vector<double> x;
      for (const auto& r : recs) {
        if (std::isfinite(r.second[c])) x.push_back(r.second[c]);
      }
      v.mean_mm[c] = x.empty() ? kNaN : Mean(x);
      v.sd_mm[c] = x.empty() ? kNaN : SampleSd(x);
    }
    for (const auto& r : recs) v.source_items.push_back(r.first);
    set.vowels[phoneme] = std::move(v);
  }
}

// The distribution of a parameter's centre values over every phoneme segment (pauses aside),
// pooled from the per-phoneme statistics: their count-weighted mean, and the pooled variance
// (within and between phonemes).
struct GrandDistribution {
  double mean_mm = 0.0;
  double sd_mm = 0.0;
};

std::array<GrandDistribution, kNumLabialParams> GrandDistributions(const ReferenceSet& set) {
  std::array<GrandDistribution, kNumLabialParams> grand{};
  for (LabialParam p : kAllLabialParams) {
    double w = 0.0, sum = 0.0;
    for (const PhonemeStats& st : set.phoneme_stats) {
      if (st.param != p || st.phoneme == kPauseSymbol || st.all.count == 0) continue;
      if (!std::isfinite(st.all.centre_mean_mm)) continue;
      w += static_cast<double>(st.all.count);
      sum += static_cast<double>(st.all.count) * st.all.centre_mean_mm;
    }
    if (w == 0.0) continue;
    const double mean = sum / w;
    double var = 0.0;
    for (const PhonemeStats& st : set.phoneme_stats) {
      if (st.param != p || st.phoneme == kPauseSymbol || st.all.count == 0) continue;
      if (!std::isfinite(st.all.centre_mean_mm)) continue;
      const double dm = st.all.centre_mean_mm - mean;
      var +=
          static_cast<double>(st.all.count) * (st.all.centre_sd_mm * st.all.centre_sd_mm + dm * dm);
    }
    grand[Index(p)] = {mean, std::sqrt(var / w)};
  }
  return grand;
}

// 3. The constraint table: the inventory's prior, refined by the speaker's spreads (the rule at
// the top of training.h).
ConstraintTable RefineConstraints(const ReferenceSet& set, const Inventory& inventory,
                                  const TrainingOptions& options) {
  ConstraintTable table = PriorConstraintTable(inventory);
  const std::array<GrandDistribution, kNumLabialParams> grand = GrandDistributions(set);
  // KL(N(m, s) || N(mg, sg)) of one phoneme's centre values, nats; the spread is floored at 0.1 %
  // of the range (a phoneme seen in one context only).
  auto divergence = [&](const PhonemeStats& st) {
    const GrandDistribution& g = grand[Index(st.param)];
    const double floor = 1e-3 * set.ranges[Index(st.param)].span_mm();
    const double sp = std::max(st.all.centre_sd_mm, floor);
    const double sg = std::max(g.sd_mm, floor);
    const double dm = st.all.centre_mean_mm - g.mean_mm;
    return std::log(sg / sp) + (sp * sp + dm * dm) / (2.0 * sg * sg) - 0.5;
  };
  for (ConstraintEntry& e : table.entries) {
    const int c = Index(e.param);
    if (!set.ranges[c].available) {
      e.reason = "prior; parameter not available in the recordings";
      continue;
    }
    const PhonemeStats* s = set.FindStats(e.phoneme, e.param);
    if (s == nullptr || s->all.count == 0 || !std::isfinite(s->all.centre_mean_mm)) {
      e.reason = "prior; no data";
      continue;
    }
    const double span = set.ranges[c].span_mm();
    e.count = s->all.count;
    e.spread_percent = 100.0 * s->all.centre_sd_mm / span;
    e.context_spread_percent = 100.0 * s->context_sd_mm / span;
    if (!options.refine_constraints) {
      e.reason = "prior (refinement off)";
    } else if (e.count < options.min_occurrences) {
      e.reason = fmt::format("prior; {} occurrences < {}", e.count, options.min_occurrences);
    } else if (e.prior && e.spread_percent > options.release_spread_percent &&
               !options.release_vowels && IsVowelSymbol(inventory, e.phoneme)) {
      e.reason = fmt::format("prior kept: spread {:.1f} % > {:.1f} %, but a vowel keeps its target",
                             e.spread_percent, options.release_spread_percent);
    } else if (e.prior && e.spread_percent > options.release_spread_percent &&
               divergence(*s) <= options.release_max_divergence) {
      e.constrains = false;
      e.reason = fmt::format("prior released: spread {:.1f} % > {:.1f} %, divergence {:.2f} <= {}",
                             e.spread_percent, options.release_spread_percent, divergence(*s),
                             options.release_max_divergence);
    } else if (e.prior && e.spread_percent > options.release_spread_percent) {
      e.reason = fmt::format("prior kept: spread {:.1f} % > {:.1f} % but divergence {:.2f} > {}",
                             e.spread_percent, options.release_spread_percent, divergence(*s),
                             options.release_max_divergence);
    } else if (e.prior) {
      e.reason = fmt::format("prior confirmed: spread {:.1f} % <= {:.1f} %", e.spread_percent,
                             options.release_spread_percent);
    } else if (e.spread_percent <= options.AdoptSpreadPercent(e.param)) {
      e.constrains = true;
      e.reason = fmt::format("learnt: spread {:.1f} % <= {:.1f} %", e.spread_percent,
                             options.AdoptSpreadPercent(e.param));
    } else {
      e.reason = fmt::format("neutral: spread {:.1f} % > {:.1f} %", e.spread_percent,
                             options.AdoptSpreadPercent(e.param));
    }
  }
  return table;
}

// The interdependency of stretching on protrusion: ST = intercept + slope PR over the samples
// where both are available, used when the correlation is negative enough.
StOnPrDependency FitStOnPr(const std::vector<const TrainingItem*>& items,
                           const std::array<ParamRange, kNumLabialParams>& ranges,
                           const TrainingOptions& options) {
  StOnPrDependency d;
  const int pr = Index(LabialParam::kPR), st = Index(LabialParam::kST);
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  std::size_t n = 0;
  for (const TrainingItem* item : items) {
    if (!item->params.available[pr] || !item->params.available[st]) continue;
    for (Eigen::Index f = 0; f < item->params.values.rows(); ++f) {
      const double x = item->params.values(f, pr), y = item->params.values(f, st);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y, ++n;
    }
  }
  d.num_samples = n;
  if (n >= 3) {
    const double nn = static_cast<double>(n);
    const double vx = sxx - sx * sx / nn, vy = syy - sy * sy / nn, cxy = sxy - sx * sy / nn;
    if (vx > 0 && vy > 0) {
      d.slope = cxy / vx;
      d.intercept_mm = (sy - d.slope * sx) / nn;
      d.correlation = cxy / std::sqrt(vx * vy);
    }
  }
  d.used = options.use_st_on_pr && ranges[st].available && ranges[pr].available &&
           d.num_samples >= 3 && d.correlation <= options.st_on_pr_max_correlation;
  Log().debug("ST on PR: slope {:.3f} mm/mm, r = {:.3f} over {} samples: {}", d.slope,
              d.correlation, n, d.used ? "used" : "not used");
  return d;
}

// 4. The relevant transitions of every item and parameter, with the samples of their windows.
std::vector<FitJob> CollectTransitions(const std::vector<const TrainingItem*>& items,
                                       const ReferenceSet& set, const TrainingOptions& options) {
  std::vector<FitJob> jobs;
  for (std::size_t k = 0; k < items.size(); ++k) {
    const TrainingItem& item = *items[k];
    for (LabialParam p : kAllLabialParams) {
      const int c = Index(p);
      if (!item.params.available[c] || !set.ranges[c].available) continue;
      const double boundary = options.pause_transitions ? options.rest_min_pause_s
                                                        : std::numeric_limits<double>::infinity();
      for (const auto& [i, j] : RelevantTransitions(item.phones, p, set.constraints, boundary)) {
        const Phone& a = item.phones.phones[i];
        const Phone& b = item.phones.phones[j];
        FitJob job;
        job.item = k;
        job.record.item_id = item.id;
        job.record.key.param = p;
        for (std::size_t m = i; m <= j; ++m) {
          const Phone& ph = item.phones.phones[m];
          job.record.key.phonemes.push_back(IsPause(ph) ? std::string(kPauseSymbol) : ph.symbol);
        }
        auto node_time = [&](std::size_t m) {
          const Phone& ph = item.phones.phones[m];
          return IsPause(ph) ? PauseAnchor(item.phones.phones, m, options.pause_reach_s)
                             : 0.5 * (ph.start_s + ph.end_s);
        };
        job.record.window_begin_s = node_time(i);
        job.record.window_end_s = node_time(j);
        job.record.end_of_first_s = a.end_s;
        job.record.onset_of_last_s = b.start_s;
        job.first_duration_s = a.duration_s();
        job.last_duration_s = b.duration_s();
        job.samples.window_begin_s = job.record.window_begin_s;
        job.samples.window_end_s = job.record.window_end_s;
        if (p == LabialParam::kLA && options.lip_contact && std::isfinite(set.closure.la_mm)) {
          job.samples.floor_mm = set.closure.la_mm;
        }
        auto [f0, f1] = FrameRange(item.params, job.record.window_begin_s, job.record.window_end_s);
        for (Eigen::Index f = f0; f <= f1; ++f) {
          job.samples.t.push_back(item.params.time(static_cast<std::size_t>(f)));
          job.samples.v.push_back(item.params.values(f, c));
        }
        jobs.push_back(std::move(job));
      }
    }
  }
  return jobs;
}

// 5. A sigmoid fitted to each transition, in parallel (taken from `cache` when it holds the fit).
void FitTransitions(std::vector<FitJob>* jobs_io, const ReferenceSet& set,
                    const TrainingOptions& options, SigmoidFitCache* cache, Progress* progress) {
  std::vector<FitJob>& jobs = *jobs_io;
  ReportStart(progress, "fitting sigmoids", jobs.size());
  ParallelFor(jobs.size(), options.num_threads, [&](std::size_t k) {
    FitJob& job = jobs[k];
    const double span = set.ranges[Index(job.record.key.param)].span_mm();
    const double length = job.record.window_end_s - job.record.window_begin_s;
    if (length < options.min_transition_s) {
      job.fit.reason = fmt::format("transition of {:.1f} ms, shorter than {:.1f} ms", 1e3 * length,
                                   1e3 * options.min_transition_s);
    } else if (cache == nullptr) {
      job.fit = FitSigmoid(job.samples, span, options.fit);
    } else {
      const SigmoidFitCache::Key key{job.record.item_id,
                                     Index(job.record.key.param),
                                     job.record.window_begin_s,
                                     job.record.window_end_s,
                                     span,
                                     job.samples.floor_mm,
                                     set.lag_s[Index(job.record.key.param)]};
      if (std::optional<SigmoidFit> kept = cache->Find(key)) {
        job.fit = *std::move(kept);
      } else {
        job.fit = FitSigmoid(job.samples, span, options.fit);
        cache->Put(key, job.fit);
      }
    }
    ReportAdvance(progress);
  });
  ReportFinish(progress);
}

// The accepted fits of each key merged into its reference sigmoid; the transitions and fit errors
// into the summary.
void MergeByKey(std::vector<FitJob>* jobs, ReferenceSet* set_out, TrainingSummary* summary_out) {
  ReferenceSet& set = *set_out;
  TrainingSummary& summary = *summary_out;
  std::map<ReferenceKey, std::vector<KeyedFit>> by_key;
  for (LabialParam p : kAllLabialParams)
    summary.params[Index(p)].available = set.ranges[Index(p)].available;
  for (FitJob& job : *jobs) {
    ParamTrainingSummary& ps = summary.params[Index(job.record.key.param)];
    ps.transitions_found++;
    job.record.accepted = job.fit.accepted;
    job.record.flat = job.fit.flat;
    job.record.at_edge = job.fit.at_edge;
    job.record.rms_percent = job.fit.rms_percent;
    job.record.reason = job.fit.reason;
    if (job.fit.accepted) {
      ps.transitions_fitted++;
      if (job.fit.flat) ps.transitions_flat++;
      if (job.fit.at_edge) ps.transitions_at_edge++;
      ps.fit_errors_percent.push_back(job.fit.rms_percent);
      KeyedFit kf;
      kf.item_id = job.record.item_id;
      kf.fit = job.fit;
      kf.end_of_first_s = job.record.end_of_first_s;
      kf.onset_of_last_s = job.record.onset_of_last_s;
      kf.first_duration_s = job.first_duration_s;
      kf.last_duration_s = job.last_duration_s;
      by_key[job.record.key].push_back(std::move(kf));
    } else {
      ps.transitions_rejected++;
      Log().debug("item {}: {} [{:.3f}, {:.3f}] s not fitted: {}", job.record.item_id,
                  job.record.key.ToString(), job.record.window_begin_s, job.record.window_end_s,
                  job.record.reason);
    }
    summary.transitions.push_back(std::move(job.record));
  }
  for (const auto& [key, fits] : by_key) {
    set.sigmoids.emplace(key, MergeFits(key, fits));
    summary.params[Index(key.param)].references++;
  }
  for (ParamTrainingSummary& ps : summary.params) {
    std::sort(ps.fit_errors_percent.begin(), ps.fit_errors_percent.end());
  }
}

double Median(std::vector<double> values) { return Percentile(std::move(values), 50.0); }

// The frame of the lowest finite LA within the phone, tr.num_frames() when none.
std::size_t LowestLaFrame(const ParamTracks& tr, const Phone& p) {
  std::size_t lowest = tr.num_frames();
  for (std::size_t f = 0; f < tr.num_frames(); ++f) {
    const double t = tr.time(f), v = tr.values(static_cast<Eigen::Index>(f), 0);
    if (t < p.start_s - 1e-9 || t > p.end_s + 1e-9 || !std::isfinite(v)) continue;
    if (lowest == tr.num_frames() || v < tr.values(static_cast<Eigen::Index>(lowest), 0)) {
      lowest = f;
    }
  }
  return lowest;
}

}  // namespace

bool IsBilabial(const Phone& p, const Inventory& inventory) {
  const Phoneme* ph = p.pause ? nullptr : inventory.Find(p.symbol);
  return ph != nullptr && ph->Target(LabialParam::kLA) == TargetHint::kClosed;
}

std::pair<std::string, std::string> ContactNeighbourKeys(const Phone* phone,
                                                         const Inventory& inventory) {
  const Phoneme* ph = phone == nullptr || phone->pause ? nullptr : inventory.Find(phone->symbol);
  if (ph == nullptr) return {std::string(kPauseSymbol), "*pause"};
  return {ph->symbol, ph->is_vowel() ? "*vowel" : ph->is_semivowel() ? "*semivowel" : "*consonant"};
}

ContactTiming MeasureContactTiming(const std::vector<const TrainingItem*>& items,
                                   const Inventory& inventory, double closure_mm) {
  std::map<std::string, std::vector<double>> onsets, releases;
  std::vector<double> closing, opening;  // mm/s between consecutive frames
  for (const TrainingItem* item : items) {
    const ParamTracks& tr = item->params;
    if (!tr.available[0] || tr.num_frames() == 0) continue;
    for (Eigen::Index f = 1; f < tr.values.rows(); ++f) {
      const double d = (tr.values(f, 0) - tr.values(f - 1, 0)) * tr.rate_hz;
      if (d < 0.0) closing.push_back(-d);
      if (d > 0.0) opening.push_back(d);  // NaN in neither
    }
    const std::vector<Phone>& phones = item->phones.phones;
    const auto in_contact = [&](std::size_t f) {
      const double v = tr.values(static_cast<Eigen::Index>(f), 0);
      // At or below: real lips press on beyond the median closure while in contact.
      return std::isfinite(v) && v <= closure_mm + ContactTiming::kContactMm;
    };
    for (std::size_t k = 0; k < phones.size(); ++k) {
      const Phone& p = phones[k];
      if (!IsBilabial(p, inventory)) continue;
      const std::size_t lowest = LowestLaFrame(tr, p);
      if (lowest == tr.num_frames() || !in_contact(lowest)) continue;
      std::size_t first = lowest, last = lowest;
      while (first > 0 && in_contact(first - 1)) --first;
      while (last + 1 < tr.num_frames() && in_contact(last + 1)) ++last;
      // The contact's edges are where LA crosses the tolerance, interpolated between the edge
      // frame and its neighbour outside (the frames' own times put the onset late and the
      // release early by half a frame on average).
      const auto edge = [&](std::size_t in, std::size_t out) {
        const double a = tr.values(static_cast<Eigen::Index>(in), 0);
        const double b = tr.values(static_cast<Eigen::Index>(out), 0);
        const double w =
            std::isfinite(b) && b > a
                ? std::clamp((closure_mm + ContactTiming::kContactMm - a) / (b - a), 0.0, 1.0)
                : 0.0;
        return tr.time(in) + w * (tr.time(out) - tr.time(in));
      };
      const double onset_s = first > 0 ? edge(first, first - 1) : tr.time(first);
      const double release_s = last + 1 < tr.num_frames() ? edge(last, last + 1) : tr.time(last);
      const auto [before, before_class] =
          ContactNeighbourKeys(k > 0 ? &phones[k - 1] : nullptr, inventory);
      const auto [after, after_class] =
          ContactNeighbourKeys(k + 1 < phones.size() ? &phones[k + 1] : nullptr, inventory);
      for (const std::string& key : {before, before_class, std::string("*")})
        onsets[key].push_back(onset_s - p.start_s);
      for (const std::string& key : {after, after_class, std::string("*")})
        releases[key].push_back(release_s - p.end_s);
    }
  }
  ContactTiming timing;
  for (auto& [key, v] : onsets) timing.onset[key] = {Median(v), v.size()};
  for (auto& [key, v] : releases) timing.release[key] = {Median(v), v.size()};
  if (!closing.empty())
    timing.closing_mm_per_s = Percentile(std::move(closing), ContactTiming::kSpeedPercentile);
  if (!opening.empty())
    timing.opening_mm_per_s = Percentile(std::move(opening), ContactTiming::kSpeedPercentile);
  return timing;
}

ClosureMeasure MeasureClosure(const std::vector<const TrainingItem*>& items,
                              const Inventory& inventory) {
  std::vector<double> lowest;
  for (const TrainingItem* item : items) {
    const ParamTracks& tr = item->params;
    if (!tr.available[0] || tr.num_frames() == 0) continue;
    for (const Phone& p : item->phones.phones) {
      if (!IsBilabial(p, inventory)) continue;
      const std::size_t f = LowestLaFrame(tr, p);
      if (f < tr.num_frames()) lowest.push_back(tr.values(static_cast<Eigen::Index>(f), 0));
    }
  }
  ClosureMeasure c;
  c.segments = lowest.size();
  if (lowest.empty()) return c;
  c.la_mm = Median(std::move(lowest));
  c.timing = MeasureContactTiming(items, inventory, c.la_mm);
  return c;
}

std::array<double, kNumLabialParams> MeasureLag(const std::vector<const TrainingItem*>& items,
                                                const TrainingOptions& options) {
  std::array<double, kNumLabialParams> lag{};
  const int steps = static_cast<int>(std::floor(options.max_lag_s / options.lag_step_s + 1e-9));
  for (LabialParam p : kAllLabialParams) {
    const int c = Index(p);
    double best_share = -std::numeric_limits<double>::infinity();
    int best_step = 0;
    for (int k = 0; k <= steps; ++k) {
      const double d = k * options.lag_step_s;
      // Count, sum and sum of squares of the centre values per symbol.
      std::map<std::string, std::array<double, 3>> groups;
      for (const TrainingItem* item : items) {
        if (!item->params.available[c]) continue;
        for (const Phone& ph : item->phones.phones) {
          if (IsPause(ph)) continue;
          const double v =
              CentreValue(item->params, c, ph.start_s + d, ph.end_s + d, options.centre_fraction);
          if (!std::isfinite(v)) continue;
          std::array<double, 3>& g = groups[ph.symbol];
          g[0] += 1.0, g[1] += v, g[2] += v * v;
        }
      }
      // Over the phonemes seen at least min_occurrences times (a phoneme seen once explains its
      // own value at any lag).
      double n = 0.0, sum = 0.0, total_ss = 0.0, within_ss = 0.0;
      std::size_t used = 0;
      for (const auto& [symbol, g] : groups) {
        if (g[0] < static_cast<double>(options.min_occurrences)) continue;
        n += g[0], sum += g[1], total_ss += g[2];
        within_ss += g[2] - g[1] * g[1] / g[0];
        ++used;
      }
      if (used < 2) break;
      total_ss -= sum * sum / n;
      if (!(total_ss > 0.0)) break;
      const double share = 1.0 - within_ss / total_ss;
      if (share > best_share + 1e-12) best_share = share, lag[c] = d, best_step = k;
    }
    // A share still rising at the last lag tried has no maximum to measure: no lag.
    if (best_step == steps && steps > 0) lag[c] = 0.0;
  }
  return lag;
}

ParamTracks AdvanceTracks(const ParamTracks& tracks,
                          const std::array<double, kNumLabialParams>& lag_s) {
  ParamTracks out = tracks;
  const Eigen::Index n = tracks.values.rows();
  for (int c = 0; c < kNumLabialParams; ++c) {
    if (lag_s[c] == 0.0 || n == 0) continue;
    const double shift = lag_s[c] * tracks.rate_hz;  // frames
    for (Eigen::Index f = 0; f < n; ++f) {
      const double pos =
          std::clamp(static_cast<double>(f) + shift, 0.0, static_cast<double>(n - 1));
      const auto i = static_cast<Eigen::Index>(std::floor(pos));
      const double w = pos - static_cast<double>(i);
      const double a = tracks.values(i, c);
      out.values(f, c) = w == 0.0 || i + 1 >= n ? a : (1.0 - w) * a + w * tracks.values(i + 1, c);
    }
  }
  return out;
}

ReferenceSet TrainReferenceSet(const std::vector<TrainingItem>& all_items,
                               const Inventory& inventory, const TrainingOptions& options,
                               const ReferenceSetMetadata& metadata, Progress* progress,
                               TrainingSummary* summary_out) {
  return TrainReferenceSet(all_items, inventory, options, metadata, progress, summary_out, nullptr);
}

ReferenceSet TrainReferenceSet(const std::vector<TrainingItem>& all_items,
                               const Inventory& inventory, const TrainingOptions& options,
                               const ReferenceSetMetadata& metadata, Progress* progress,
                               TrainingSummary* summary_out, SigmoidFitCache* cache) {
  const auto started = std::chrono::steady_clock::now();
  if (!options.Check())
    throw UsageError("training options are out of range (TrainingOptions::Check)");
  TrainingSummary summary;
  summary.items_given = all_items.size();
  const std::vector<const TrainingItem*> items =
      CheckedItems(all_items, inventory, options, &summary);

  ReferenceSet set;
  set.metadata = metadata;
  set.metadata.format_version = ReferenceSet::kFormatVersion;
  set.metadata.training_options = options.ToMap();
  set.ranges = MeasureRanges(items, options);
  // The paper's model reads each parameter its lag after the phones: its statistics and
  // transitions on the tracks advanced by the lags. The ranges, the ST-on-PR dependency and the
  // lips' contact (which every model meets alike) stay on the measured clock.
  if (options.measure_lag) set.lag_s = MeasureLag(items, options);
  std::vector<TrainingItem> advanced;
  std::vector<const TrainingItem*> lagged = items;
  if (std::any_of(set.lag_s.begin(), set.lag_s.end(), [](double d) { return d != 0.0; })) {
    advanced.reserve(items.size());
    for (std::size_t k = 0; k < items.size(); ++k) {
      advanced.push_back(*items[k]);
      advanced.back().params = AdvanceTracks(items[k]->params, set.lag_s);
      lagged[k] = &advanced.back();
    }
  }
  MeasurePhonemes(lagged, inventory, options, &set);
  set.constraints = RefineConstraints(set, inventory, options);
  set.constraints.st_on_pr = FitStOnPr(items, set.ranges, options);
  set.closure = MeasureClosure(items, inventory);
  std::vector<FitJob> jobs = CollectTransitions(lagged, set, options);
  FitTransitions(&jobs, set, options, cache, progress);
  MergeByKey(&jobs, &set, &summary);
  summary.lag_s = set.lag_s;

  summary.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (summary_out != nullptr) *summary_out = std::move(summary);
  return set;
}

}  // namespace labial
