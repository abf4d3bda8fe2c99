#include "synthesis/evaluation.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#ifdef LABIAL_HAVE_PLOT
#include "plot/plot.h"
#endif

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Accumulators = std::array<AgreementAccumulator, kNumLabialParams>;

ModelScores Scores(const Accumulators& acc, const ReferenceSet& refset) {
  ModelScores s;
  double sum_rmse = 0.0, sum_r = 0.0;
  int n_rmse = 0, n_r = 0;
  for (int p = 0; p < kNumLabialParams; ++p) {
    s.params[p] = acc[p].Result(refset.ranges[p].span_mm());
    if (!refset.ranges[p].available || s.params[p].n == 0) continue;
    if (std::isfinite(s.params[p].rmse_percent)) {
      sum_rmse += s.params[p].rmse_percent;
      ++n_rmse;
    }
    if (std::isfinite(s.params[p].r)) {
      sum_r += s.params[p].r;
      ++n_r;
    }
  }
  s.rmse_percent = n_rmse ? sum_rmse / n_rmse : kNaN;
  s.r = n_r ? sum_r / n_r : kNaN;
  return s;
}

void Accumulate(const ParamTracks& predicted, const ParamTracks& measured, Accumulators* total,
                Accumulators* item) {
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!predicted.available[p] || !measured.available[p]) continue;
    (*total)[p].Add(predicted.values.col(p), measured.values.col(p));
    (*item)[p].Add(predicted.values.col(p), measured.values.col(p));
  }
}

void CountClosures(const ParamTracks& predicted, const PhoneSequence& phones,
                   const Inventory& inventory, double closure, double tolerance,
                   ClosureStats* stats) {
  if (!predicted.available[0]) return;
  for (const Phone& p : phones.phones) {
    if (p.pause) continue;
    const Phoneme* ph = inventory.Find(p.symbol);
    if (ph == nullptr || ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
    double lowest = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < predicted.num_frames(); ++f) {
      const double t = predicted.time(f);
      if (t < p.start_s || t > p.end_s) continue;
      lowest = std::min(lowest, predicted.values(static_cast<Eigen::Index>(f), 0));
    }
    if (!std::isfinite(lowest)) {
      // Shorter than a frame: the nearest frame.
      const double c = 0.5 * (p.start_s + p.end_s);
      const long f = std::lround((c - predicted.start_s) * predicted.rate_hz);
      if (f < 0 || f >= static_cast<long>(predicted.num_frames())) continue;
      lowest = predicted.values(f, 0);
    }
    ++stats->bilabials;
    if (std::abs(lowest - closure) <= tolerance) ++stats->within;
  }
}

nlohmann::json ScoresJson(const ModelScores& s) {
  nlohmann::json j;
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  j["overall"] = {{"rmse_percent", num(s.rmse_percent)}, {"r", num(s.r)}};
  for (LabialParam p : kAllLabialParams) {
    const TrackAgreement& a = s.params[static_cast<int>(p)];
    j["parameters"][LabialParamName(p)] = {{"rmse_percent", num(a.rmse_percent)},
                                           {"rmse_mm", num(a.rmse_mm)},
                                           {"r", num(a.r)},
                                           {"frames", a.n}};
  }
  return j;
}

std::string Cell(double x, const char* format) {
  return std::isfinite(x) ? fmt::format(fmt::runtime(format), x) : std::string("-");
}

}  // namespace

bool EvaluationOptions::Check() const {
  return synthesis.Check() && baseline.Check() && closure_tolerance_mm > 0.0;
}

std::string EvaluationSummary::Table() const {
  std::string t = "| model | overall RMSE % | overall r |";
  for (LabialParam p : kAllLabialParams)
    t += fmt::format(" {} RMSE % | {} r |", LabialParamName(p), LabialParamName(p));
  t += " bilabials within 1 mm |\n|---|---|---|";
  for (int p = 0; p < kNumLabialParams; ++p) t += "---|---|";
  t += "---|\n";
  auto row = [&](const std::string& name, const ModelScores& s, const ClosureStats* c) {
    std::string line =
        fmt::format("| {} | {} | {} |", name, Cell(s.rmse_percent, "{:.2f}"), Cell(s.r, "{:.3f}"));
    for (int p = 0; p < kNumLabialParams; ++p) {
      line += fmt::format(" {} | {} |", Cell(s.params[p].rmse_percent, "{:.2f}"),
                          Cell(s.params[p].r, "{:.3f}"));
    }
    line += c != nullptr
                ? fmt::format(" {:.1f} % ({}/{}) |", 100.0 * c->fraction(), c->within, c->bilabials)
                : std::string(" - |");
    return line + "\n";
  };
  t += row("labial", labial, &closure_labial);
  if (has_baseline) t += row("Cohen & Massaro + resistance", baseline, &closure_baseline);
  if (has_ablation) t += row("labial without amplitude adaptation", ablation, &closure_ablation);
  t += "| paper (Robert et al. 2007, 30 sentences) | 11.66 | 0.67 |";
  for (int p = 0; p < kNumLabialParams; ++p) t += " - | - |";
  t += " - |\n";
  return t;
}

std::string EvaluationSummary::BriefReport() const {
  std::string s = fmt::format(
      "{} test items ({} train): labial RMSE {:.2f} % r {:.3f}; bilabial closures within tolerance "
      "{:.1f} % ({}/{})",
      test_items, train_items, labial.rmse_percent, labial.r, 100.0 * closure_labial.fraction(),
      closure_labial.within, closure_labial.bilabials);
  if (has_baseline) {
    s += fmt::format("; baseline RMSE {:.2f} % r {:.3f}", baseline.rmse_percent, baseline.r);
  }
  if (has_ablation) {
    s += fmt::format("; ablation RMSE {:.2f} % r {:.3f}", ablation.rmse_percent, ablation.r);
  }
  return s + fmt::format(" ({:.1f} s)", time_s);
}

std::string EvaluationSummary::Json() const {
  nlohmann::json j = ScoresJson(labial);
  j["models"]["labial"] = ScoresJson(labial);
  if (has_baseline) j["models"]["baseline_cohen_massaro"] = ScoresJson(baseline);
  if (has_ablation) j["models"]["ablation_no_amplitude_adaptation"] = ScoresJson(ablation);
  j["models"]["paper"] = {{"overall", {{"rmse_percent", 11.66}, {"r", 0.67}}}};
  auto closure = [](const ClosureStats& c) {
    return nlohmann::json{{"bilabials", c.bilabials},
                          {"within", c.within},
                          {"fraction", c.fraction()},
                          {"closure_value_mm", c.closure_value_mm}};
  };
  j["bilabial_closure"] = {{"labial", closure(closure_labial)}};
  if (has_baseline) j["bilabial_closure"]["baseline"] = closure(closure_baseline);
  if (has_ablation) j["bilabial_closure"]["ablation"] = closure(closure_ablation);
  j["train_items"] = train_items;
  j["test_items"] = test_items;
  j["time_s"] = time_s;
  j["items"] = nlohmann::json::array();
  for (const ItemEvaluation& it : items) {
    nlohmann::json e = ScoresJson(it.labial);
    e["id"] = it.id;
    e["duration_s"] = it.duration_s;
    e["fallbacks"] = it.fallbacks;
    if (has_baseline) e["baseline"] = ScoresJson(it.baseline);
    if (has_ablation) e["ablation"] = ScoresJson(it.ablation);
    if (!it.plot.empty()) e["plot"] = it.plot;
    j["items"].push_back(e);
  }
  return j.dump(2) + "\n";
}

EvaluationSummary Evaluate(const ReferenceSet& refset, const Inventory& inventory,
                           const std::vector<TrainingItem>& train_items,
                           const std::vector<TrainingItem>& test_items,
                           const EvaluationOptions& options, const std::filesystem::path& out_dir,
                           Progress* progress) {
  if (!options.Check()) throw UsageError("evaluation options are invalid");
  if (test_items.empty()) throw DataError("evaluation: no item to evaluate on");
  const auto started = std::chrono::steady_clock::now();
  EvaluationSummary summary;
  summary.train_items = train_items.size();
  summary.test_items = test_items.size();
  summary.has_ablation = options.run_ablation;
  summary.has_baseline = options.run_baseline && !train_items.empty();

  // The speaker's closure value: mean LA at the centre of the closure phonemes.
  double closure_sum = 0.0, closure_count = 0.0;
  for (const PhonemeStats& s : refset.phoneme_stats) {
    const Phoneme* ph = inventory.Find(s.phoneme);
    if (s.param != LabialParam::kLA || ph == nullptr || s.all.count == 0) continue;
    if (ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
    closure_sum += s.all.centre_mean_mm * static_cast<double>(s.all.count);
    closure_count += static_cast<double>(s.all.count);
  }
  const double closure = closure_count > 0 ? closure_sum / closure_count : refset.ranges[0].min_mm;
  summary.closure_labial.closure_value_mm = summary.closure_ablation.closure_value_mm =
      summary.closure_baseline.closure_value_mm = closure;

  CohenMassaroModel baseline;
  if (summary.has_baseline) {
    ReportStart(progress, "fit baseline", 1);
    baseline = CohenMassaroModel::Fit(train_items, refset, inventory, options.baseline,
                                      &summary.baseline_fit);
    ReportFinish(progress);
  }
  const Synthesizer synth(refset, inventory, options.synthesis);
  SynthesisOptions ablation_options = options.synthesis;
  ablation_options.amplitude_adaptation = false;
  const Synthesizer ablation(refset, inventory, ablation_options);

  bool plots = options.plots && !out_dir.empty();
#ifndef LABIAL_HAVE_PLOT
  plots = false;
#endif
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir / "items");
  Accumulators total_labial, total_ablation, total_baseline;
  ReportStart(progress, "evaluate", test_items.size());
  for (const TrainingItem& item : test_items) {
    const ParamTracks& measured = item.params;
    ItemEvaluation e;
    e.id = item.id;
    e.duration_s = measured.duration_s();
    if (measured.num_frames() == 0 || item.phones.phones.empty()) {
      throw DataError("", "item " + item.id, "no frames or no phones to evaluate");
    }
    Accumulators a_labial, a_ablation, a_baseline;
    SynthesisResult r =
        synth.SynthesizeOnGrid(item.phones, measured.start_s, measured.num_frames());
    // Predictions on the measured grid at the measured rate.
    r.tracks.rate_hz = measured.rate_hz;
    {
      SynthesisOptions o = options.synthesis;
      o.rate_hz = measured.rate_hz;
      const Synthesizer on_rate(refset, inventory, o);
      r = on_rate.SynthesizeOnGrid(item.phones, measured.start_s, measured.num_frames());
    }
    e.fallbacks = r.fallbacks.size();
    Accumulate(r.tracks, measured, &total_labial, &a_labial);
    CountClosures(r.tracks, item.phones, inventory, closure, options.closure_tolerance_mm,
                  &summary.closure_labial);
    e.labial = Scores(a_labial, refset);
    ParamTracks ablated, base;
    if (summary.has_ablation) {
      SynthesisOptions o = ablation_options;
      o.rate_hz = measured.rate_hz;
      ablated = Synthesizer(refset, inventory, o)
                    .SynthesizeOnGrid(item.phones, measured.start_s, measured.num_frames())
                    .tracks;
      Accumulate(ablated, measured, &total_ablation, &a_ablation);
      CountClosures(ablated, item.phones, inventory, closure, options.closure_tolerance_mm,
                    &summary.closure_ablation);
      e.ablation = Scores(a_ablation, refset);
    }
    if (summary.has_baseline) {
      base =
          baseline.Predict(item.phones, measured.start_s, measured.num_frames(), measured.rate_hz);
      Accumulate(base, measured, &total_baseline, &a_baseline);
      CountClosures(base, item.phones, inventory, closure, options.closure_tolerance_mm,
                    &summary.closure_baseline);
      e.baseline = Scores(a_baseline, refset);
    }
#ifdef LABIAL_HAVE_PLOT
    if (plots) {
      std::vector<plot::NamedTrack> tracks;
      tracks.push_back({"measured", measured.rate_hz, measured.start_s, measured.values, false});
      tracks.push_back({"labial", measured.rate_hz, measured.start_s, r.tracks.values, true});
      if (summary.has_baseline) {
        tracks.push_back(
            {"Cohen & Massaro", measured.rate_hz, measured.start_s, base.values, true});
      }
      std::vector<plot::PhoneMark> marks;
      for (const Phone& p : item.phones.phones) {
        marks.push_back({p.start_s, p.end_s, p.pause ? std::string() : p.symbol});
      }
      e.plot = "items/" + item.id + ".png";
      plot::WritePng(out_dir / e.plot,
                     plot::ParamFigure(fmt::format("{}: RMSE {:.1f} %, r {:.2f}", item.id,
                                                   e.labial.rmse_percent, e.labial.r),
                                       tracks, marks),
                     1400, 1000);
    }
#endif
    summary.items.push_back(std::move(e));
    ReportAdvance(progress);
  }
  ReportFinish(progress);
  summary.labial = Scores(total_labial, refset);
  if (summary.has_ablation) summary.ablation = Scores(total_ablation, refset);
  if (summary.has_baseline) summary.baseline = Scores(total_baseline, refset);
  summary.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  if (!out_dir.empty()) {
    WriteFileAtomically(out_dir / "summary.json", summary.Json());
    WriteFileAtomically(out_dir / "table.md", summary.Table());
    std::string html =
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>labial evaluation</title>"
        "<style>body{font-family:sans-serif} table{border-collapse:collapse} td,th{border:1px "
        "solid #999;padding:2px 6px}</style></head><body>\n<h1>labial evaluation</h1>\n<p>" +
        summary.BriefReport() + "</p>\n<pre>" + summary.Table() + "</pre>\n<h2>Items</h2>\n";
    for (const ItemEvaluation& it : summary.items) {
      html += fmt::format("<h3>{}</h3><p>labial RMSE {} % r {}", it.id,
                          Cell(it.labial.rmse_percent, "{:.2f}"), Cell(it.labial.r, "{:.3f}"));
      if (summary.has_baseline) {
        html += fmt::format("; baseline RMSE {} % r {}", Cell(it.baseline.rmse_percent, "{:.2f}"),
                            Cell(it.baseline.r, "{:.3f}"));
      }
      html += "</p>\n";
      if (!it.plot.empty()) html += fmt::format("<img src=\"{}\" width=\"1000\">\n", it.plot);
    }
    html += "</body></html>\n";
    WriteFileAtomically(out_dir / "index.html", html);
  }
  return summary;
}

}  // namespace labial
