#include "synthesis/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/html.h"
#include "core/log.h"
#include "plot/plot.h"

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
    if (!IsBilabial(p, inventory)) continue;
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

// Per parameter: auto's models (the main one, the mix, the weights) and the held-out RMSE of
// each model and of auto.
nlohmann::json AutoJson(const ModelChoice& choice, const ModelMix& mix) {
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  nlohmann::json out = nlohmann::json::object();
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    nlohmann::json cv, weights;
    for (SynthesisModel m : kAllSynthesisModels) {
      cv[SynthesisModelName(m)] = num(choice.cv_rmse_percent[pi][static_cast<int>(m)]);
      weights[SynthesisModelName(m)] = mix.weight[pi][static_cast<int>(m)];
    }
    cv["auto"] = num(choice.auto_cv_rmse_percent[pi]);
    out[LabialParamName(p)] = {{"model", SynthesisModelName(mix.Main(pi))},
                               {"uses", mix.Describe(pi)},
                               {"weights", weights},
                               {"cv_rmse_percent", cv}};
  }
  return out;
}

// One object per test item: its scores under every model that ran, and its files.
nlohmann::json ItemsJson(const EvaluationSummary& s) {
  nlohmann::json out = nlohmann::json::array();
  for (const ItemEvaluation& it : s.items) {
    nlohmann::json e = ScoresJson(it.labial);
    e["id"] = it.id;
    e["duration_s"] = it.duration_s;
    e["fallbacks"] = it.fallbacks;
    if (s.has_baseline) e["baseline"] = ScoresJson(it.baseline);
    if (s.has_window) e["window"] = ScoresJson(it.window);
    if (s.has_auto) e["auto"] = ScoresJson(it.automatic);
    if (s.has_ablation) e["ablation"] = ScoresJson(it.ablation);
    if (!it.plot.empty()) e["plot"] = it.plot;
    if (!it.tracks_csv.empty()) e["tracks_csv"] = it.tracks_csv;
    out.push_back(e);
  }
  return out;
}

std::string Cell(double x, const char* format) {
  return std::isfinite(x) ? fmt::format(fmt::runtime(format), x) : std::string("-");
}

// One model's row of the comparison: name, overall and per-parameter figures, closures.
struct ModelRow {
  std::string name;
  std::string key;  // summary.json's name and the CSV's
  const ModelScores* scores = nullptr;
  const ClosureStats* closure = nullptr;
  const ClosedFrames* held = nullptr;
};

std::vector<ModelRow> Rows(const EvaluationSummary& s) {
  std::vector<ModelRow> rows;
  if (s.has_auto) {
    rows.push_back({"auto (" + s.auto_models.Describe() + ")", "auto", &s.automatic,
                    &s.closure_auto, &s.held_auto});
  }
  rows.push_back({"labial (paper)", "labial", &s.labial, &s.closure_labial, &s.held_labial});
  if (s.has_baseline) {
    rows.push_back({"Cohen & Massaro + resistance (dominance)", "baseline", &s.baseline,
                    &s.closure_baseline, &s.held_baseline});
  }
  if (s.has_window) {
    rows.push_back({"sliding-window ridge regression (window)", "window", &s.window,
                    &s.closure_window, &s.held_window});
  }
  if (s.has_ablation) {
    rows.push_back({"labial without amplitude adaptation", "ablation", &s.ablation,
                    &s.closure_ablation, &s.held_ablation});
  }
  return rows;
}

std::string HeldCell(const ClosedFrames& h) {
  return fmt::format("{:.1f} % ({}/{})", 100.0 * h.fraction(), h.held, h.closed);
}

// Which models auto uses for each parameter, with their weights, and the training split's
// cross-validated figures.
std::vector<std::vector<std::string>> ChoiceRows(const EvaluationSummary& s) {
  std::vector<std::vector<std::string>> rows;
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    std::vector<std::string> row = {LabialParamName(p), s.auto_models.Describe(pi)};
    for (int m = 0; m < kNumSynthesisModels; ++m) {
      row.push_back(Cell(s.choice.cv_rmse_percent[pi][m], "{:.2f}"));
    }
    row.push_back(Cell(s.choice.auto_cv_rmse_percent[pi], "{:.2f}"));
    rows.push_back(std::move(row));
  }
  return rows;
}

// The self-contained page: tables, then every item's plot embedded as a data URI.
std::string Html(const EvaluationSummary& s, const std::filesystem::path& out_dir) {
  std::string h =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>labial evaluation</title>"
      "<style>body{font-family:sans-serif;margin:1em 2em} table{border-collapse:collapse;"
      "margin:0.5em 0} td,th{border:1px solid #999;padding:2px 6px;text-align:right} "
      "td:first-child,th:first-child{text-align:left} img{max-width:100%}</style></head><body>\n"
      "<h1>labial evaluation</h1>\n<p>" +
      EscapeHtml(s.BriefReport()) +
      "</p>\n<h2>Models side by side</h2>\n<table><tr><th>model</th>"
      "<th>overall RMSE %</th><th>overall r</th>";
  for (LabialParam p : kAllLabialParams) {
    h += fmt::format("<th>{0} RMSE %</th><th>{0} r</th>", LabialParamName(p));
  }
  h += "<th>bilabials within tolerance</th><th>closed frames held</th></tr>\n";
  for (const ModelRow& row : Rows(s)) {
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td>", EscapeHtml(row.name),
                     Cell(row.scores->rmse_percent, "{:.2f}"), Cell(row.scores->r, "{:.3f}"));
    for (int p = 0; p < kNumLabialParams; ++p) {
      h += fmt::format("<td>{}</td><td>{}</td>", Cell(row.scores->params[p].rmse_percent, "{:.2f}"),
                       Cell(row.scores->params[p].r, "{:.3f}"));
    }
    h += fmt::format("<td>{:.1f} % ({}/{})</td><td>{}</td></tr>\n", 100.0 * row.closure->fraction(),
                     row.closure->within, row.closure->bilabials, HeldCell(*row.held));
  }
  h += "<tr><td>paper (Robert et al. 2007, 30 sentences)</td><td>11.66</td><td>0.67</td>";
  for (int p = 0; p < kNumLabialParams; ++p) h += "<td>-</td><td>-</td>";
  h += "<td>-</td><td>-</td></tr>\n</table>\n";
  h += "<h2>Which model each parameter uses (auto)</h2>\n<p>" + EscapeHtml(s.choice.method) +
       "</p>\n<table><tr><th>parameter</th><th>auto uses</th><th>paper CV RMSE %</th>"
       "<th>dominance CV RMSE %</th><th>window CV RMSE %</th><th>auto CV RMSE %</th></tr>\n";
  for (const auto& row : ChoiceRows(s)) {
    h += "<tr>";
    for (const std::string& c : row) h += "<td>" + EscapeHtml(c) + "</td>";
    h += "</tr>\n";
  }
  h += "</table>\n";
  h += fmt::format(
      "<p>Closure value of the speaker: {:.2f} mm; the measured tracks are within tolerance at "
      "{:.1f} % ({}/{}) of the bilabials. Closed frames held: of the measured frames within "
      "{:g} mm of the closure, the share predicted within {:g} mm.</p>\n",
      s.closure_labial.closure_value_mm, 100.0 * s.closure_measured.fraction(),
      s.closure_measured.within, s.closure_measured.bilabials, s.closed_frame_mm,
      s.closure_tolerance_mm);
  if (s.has_baseline) h += "<p>" + EscapeHtml(s.baseline_fit.BriefReport()) + "</p>\n";
  h += "<h2>Items</h2>\n<table><tr><th>item</th><th>duration s</th><th>labial RMSE %</th>"
       "<th>labial r</th>";
  if (s.has_baseline) h += "<th>baseline RMSE %</th><th>baseline r</th>";
  if (s.has_window) h += "<th>window RMSE %</th><th>window r</th>";
  if (s.has_auto) h += "<th>auto RMSE %</th><th>auto r</th>";
  if (s.has_ablation) h += "<th>ablation RMSE %</th><th>ablation r</th>";
  h += "<th>fallback transitions</th></tr>\n";
  for (const ItemEvaluation& it : s.items) {
    h +=
        fmt::format("<tr><td><a href=\"#{0}\">{0}</a></td><td>{1:.2f}</td><td>{2}</td><td>{3}</td>",
                    EscapeHtml(it.id), it.duration_s, Cell(it.labial.rmse_percent, "{:.2f}"),
                    Cell(it.labial.r, "{:.3f}"));
    if (s.has_baseline) {
      h += fmt::format("<td>{}</td><td>{}</td>", Cell(it.baseline.rmse_percent, "{:.2f}"),
                       Cell(it.baseline.r, "{:.3f}"));
    }
    for (const auto& [has, scores] :
         {std::pair{s.has_window, &it.window}, std::pair{s.has_auto, &it.automatic},
          std::pair{s.has_ablation, &it.ablation}}) {
      if (!has) continue;
      h += fmt::format("<td>{}</td><td>{}</td>", Cell(scores->rmse_percent, "{:.2f}"),
                       Cell(scores->r, "{:.3f}"));
    }
    h += fmt::format("<td>{}</td></tr>\n", it.fallbacks);
  }
  h += "</table>\n";
  for (const ItemEvaluation& it : s.items) {
    if (it.plot.empty()) continue;
    h += fmt::format(
        "<h3 id=\"{0}\">{0}</h3>\n<img alt=\"{0}: predicted against measured\" "
        "src=\"data:image/png;base64,{1}\">\n",
        EscapeHtml(it.id), Base64(ReadFile(out_dir / it.plot)));
  }
  return h + "</body></html>\n";
}

}  // namespace

std::map<std::string, std::string> EvaluationOptions::ToMap() const {
  const auto d = [](double x) { return fmt::format("{}", x); };
  const auto b = [](bool x) { return std::string(x ? "true" : "false"); };
  std::map<std::string, std::string> out = {
      {"run_baseline", b(run_baseline)},
      {"run_ablation", b(run_ablation)},
      {"plots", b(plots)},
      {"closure_tolerance_mm", d(closure_tolerance_mm)},
      {"closed_frame_mm", d(closed_frame_mm)},
      {"run_window", b(run_window)},
      {"run_auto", b(run_auto)},
  };
  for (const LabialParam param : kAllLabialParams)
    out[std::string("rest_mm.") + LabialParamName(param)] = d(rest_mm[static_cast<int>(param)]);
  for (const auto& [name, value] : synthesis.ToMap()) out["synthesis." + name] = value;
  for (const auto& [name, value] : baseline.ToMap()) out["baseline." + name] = value;
  return out;
}

bool EvaluationOptions::Check() const {
  return synthesis.Check() && baseline.Check() && closure_tolerance_mm > 0.0 &&
         closed_frame_mm > 0.0;
}

std::string EvaluationSummary::Table() const {
  std::string t = "| model | overall RMSE % | overall r |";
  for (LabialParam p : kAllLabialParams)
    t += fmt::format(" {} RMSE % | {} r |", LabialParamName(p), LabialParamName(p));
  t += fmt::format(" bilabials within {:g} mm | closed frames held |\n|---|---|---|",
                   closure_tolerance_mm);
  for (int p = 0; p < kNumLabialParams; ++p) t += "---|---|";
  t += "---|---|\n";
  for (const ModelRow& r : Rows(*this)) {
    const ModelScores& s = *r.scores;
    t += fmt::format("| {} | {} | {} |", r.name, Cell(s.rmse_percent, "{:.2f}"),
                     Cell(s.r, "{:.3f}"));
    for (int p = 0; p < kNumLabialParams; ++p) {
      t += fmt::format(" {} | {} |", Cell(s.params[p].rmse_percent, "{:.2f}"),
                       Cell(s.params[p].r, "{:.3f}"));
    }
    t += fmt::format(" {:.1f} % ({}/{}) | {} |\n", 100.0 * r.closure->fraction(), r.closure->within,
                     r.closure->bilabials, HeldCell(*r.held));
  }
  t += "| paper (Robert et al. 2007, 30 sentences) | 11.66 | 0.67 |";
  for (int p = 0; p < kNumLabialParams; ++p) t += " - | - |";
  t += " - | - |\n";
  if (has_auto) {
    t += "\n| parameter | auto uses | paper CV RMSE % | dominance CV RMSE % | window CV RMSE % | "
         "auto CV RMSE % |\n|---|---|---|---|---|---|\n";
    for (const auto& row : ChoiceRows(*this)) {
      t += "|";
      for (const std::string& c : row) t += " " + c + " |";
      t += "\n";
    }
    t += "\n" +
         (choice.method.empty() ? std::string("no choice stored: auto is the paper's model")
                                : choice.method) +
         "\n";
  }
  return t;
}

std::string EvaluationSummary::Csv() const {
  std::string t = "model,rmse_percent,r";
  for (LabialParam p : kAllLabialParams) {
    t += fmt::format(",{0}_rmse_percent,{0}_r", LabialParamName(p));
  }
  t += ",bilabials,bilabials_within,closed_frames,closed_frames_held,closed_frames_held_percent";
  for (LabialParam p : kAllLabialParams) t += fmt::format(",{}_model", LabialParamName(p));
  t += "\n";
  const auto num = [](double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : ""; };
  for (const ModelRow& r : Rows(*this)) {
    t += r.key + "," + num(r.scores->rmse_percent) + "," + num(r.scores->r);
    for (int p = 0; p < kNumLabialParams; ++p) {
      t += "," + num(r.scores->params[p].rmse_percent) + "," + num(r.scores->params[p].r);
    }
    t += fmt::format(",{},{},{},{},{}", r.closure->bilabials, r.closure->within, r.held->closed,
                     r.held->held, num(100.0 * r.held->fraction()));
    for (int p = 0; p < kNumLabialParams; ++p) {
      const std::string m = r.key == "auto"       ? auto_models.Describe(p)
                            : r.key == "baseline" ? "dominance"
                            : r.key == "window"   ? "window"
                                                  : "paper";
      t += "," + m;
    }
    t += "\n";
  }
  return t;
}

std::string EvaluationSummary::BriefReport() const {
  std::string s = fmt::format(
      "{} test items ({} train): labial RMSE {:.2f} % r {:.3f}; bilabial closures within tolerance "
      "{:.1f} % ({}/{}); closed frames held {:.1f} %",
      test_items, train_items, labial.rmse_percent, labial.r, 100.0 * closure_labial.fraction(),
      closure_labial.within, closure_labial.bilabials, 100.0 * held_labial.fraction());
  if (has_auto) {
    s += fmt::format("; auto ({}) RMSE {:.2f} % r {:.3f}", auto_models.Describe(),
                     automatic.rmse_percent, automatic.r);
  }
  if (has_baseline) {
    s += fmt::format("; dominance RMSE {:.2f} % r {:.3f}", baseline.rmse_percent, baseline.r);
  }
  if (has_window) {
    s += fmt::format("; window RMSE {:.2f} % r {:.3f}", window.rmse_percent, window.r);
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
  if (has_window) j["models"]["window"] = ScoresJson(window);
  if (has_auto) j["models"]["auto"] = ScoresJson(automatic);
  if (has_ablation) j["models"]["ablation_no_amplitude_adaptation"] = ScoresJson(ablation);
  j["models"]["paper"] = {{"overall", {{"rmse_percent", 11.66}, {"r", 0.67}}}};
  // The side-by-side table for scripts (and the main job's report): one object per model.
  j["comparison"] = nlohmann::json::array();
  for (const ModelRow& r : Rows(*this)) {
    nlohmann::json m = ScoresJson(*r.scores);
    m["model"] = r.name;
    m["key"] = r.key;
    m["rmse_percent"] = m["overall"]["rmse_percent"];
    m["r"] = m["overall"]["r"];
    m["bilabials_within_tolerance"] = r.closure->fraction();
    m["closed_frames_held"] = r.held->fraction();
    m["closed_frames"] = r.held->closed;
    j["comparison"].push_back(m);
  }
  j["comparison"].push_back(
      {{"model", "paper (Robert et al. 2007)"}, {"rmse_percent", 11.66}, {"r", 0.67}});
  auto closure = [](const ClosureStats& c) {
    return nlohmann::json{{"bilabials", c.bilabials},
                          {"within", c.within},
                          {"fraction", c.fraction()},
                          {"closure_value_mm", c.closure_value_mm}};
  };
  j["bilabial_closure"] = {{"labial", closure(closure_labial)},
                           {"measured", closure(closure_measured)},
                           {"tolerance_mm", closure_tolerance_mm}};
  if (has_baseline) j["bilabial_closure"]["baseline"] = closure(closure_baseline);
  if (has_window) j["bilabial_closure"]["window"] = closure(closure_window);
  if (has_auto) j["bilabial_closure"]["auto"] = closure(closure_auto);
  if (has_ablation) j["bilabial_closure"]["ablation"] = closure(closure_ablation);
  auto held = [](const ClosedFrames& h) {
    return nlohmann::json{{"closed", h.closed}, {"held", h.held}, {"fraction", h.fraction()}};
  };
  j["closed_frames_held"] = {{"labial", held(held_labial)},
                             {"closed_frame_mm", closed_frame_mm},
                             {"tolerance_mm", closure_tolerance_mm}};
  if (has_baseline) j["closed_frames_held"]["baseline"] = held(held_baseline);
  if (has_window) j["closed_frames_held"]["window"] = held(held_window);
  if (has_auto) j["closed_frames_held"]["auto"] = held(held_auto);
  if (has_ablation) j["closed_frames_held"]["ablation"] = held(held_ablation);
  j["auto"] = AutoJson(choice, auto_models);
  j["auto_decided"] = choice.decided;
  j["baseline_from_reference_set"] = baseline_from_set;
  for (LabialParam p : kAllLabialParams) {
    const double r = rest_mm[static_cast<int>(p)];
    if (std::isfinite(r)) j["rest_posture_mm"][LabialParamName(p)] = r;
  }
  j["train_items"] = train_items;
  j["test_items"] = test_items;
  j["time_s"] = time_s;
  if (has_baseline && !baseline_from_set) j["baseline_fit_time_s"] = baseline_fit.time_s;
  j["items"] = ItemsJson(*this);
  return j.dump(2) + "\n";
}

namespace {

// The speaker's closure value: the set's own (measured in training), else the mean LA at the
// centre of the closure phonemes (older sets).
double ClosureValue(const ReferenceSet& refset, const Inventory& inventory) {
  if (std::isfinite(refset.closure.la_mm)) return refset.closure.la_mm;
  double closure_sum = 0.0, closure_count = 0.0;
  for (const PhonemeStats& s : refset.phoneme_stats) {
    const Phoneme* ph = inventory.Find(s.phoneme);
    if (s.param != LabialParam::kLA || ph == nullptr || s.all.count == 0) continue;
    if (ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
    closure_sum += s.all.centre_mean_mm * static_cast<double>(s.all.count);
    closure_count += static_cast<double>(s.all.count);
  }
  return closure_count > 0 ? closure_sum / closure_count : refset.ranges[0].min_mm;
}

void CountHeld(const ParamTracks& predicted, const ParamTracks& measured, double closure,
               double closed_mm, double tolerance_mm, ClosedFrames* held) {
  if (!predicted.available[0] || !measured.available[0]) return;
  for (Eigen::Index f = 0; f < measured.values.rows(); ++f) {
    const double m = measured.values(f, 0);
    if (!std::isfinite(m) || std::abs(m - closure) > closed_mm) continue;
    ++held->closed;
    const double y = predicted.values(f, 0);
    if (std::isfinite(y) && std::abs(y - closure) <= tolerance_mm) ++held->held;
  }
}

// One model of the comparison while the items are evaluated.
struct Slot {
  std::string name;  // the column prefix of items/<id>.csv
  bool on = false;
  ModelScores* summary_scores = nullptr;
  ModelScores ItemEvaluation::*item_scores = nullptr;
  ClosureStats* closure = nullptr;
  ClosedFrames* held = nullptr;
  Accumulators total;
  ParamTracks tracks;  // the current item's prediction
};

// items/<id>.csv: every frame of every model beside the measured one, for scripts.
std::string ItemCsv(const ParamTracks& measured, const std::vector<Slot>& slots) {
  std::vector<std::pair<std::string, const ParamTracks*>> columns = {{"measured", &measured}};
  for (const Slot& slot : slots) {
    if (slot.on) columns.push_back({slot.name, &slot.tracks});
  }
  std::string csv = "time_s";
  for (const auto& [name, tracks] : columns) {
    for (LabialParam p : kAllLabialParams) csv += fmt::format(",{}_{}", name, LabialParamName(p));
  }
  csv += '\n';
  for (std::size_t f = 0; f < measured.num_frames(); ++f) {
    csv += fmt::format("{:.6f}", measured.time(f));
    for (const auto& [name, tracks] : columns) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        const double v =
            tracks->available[p] ? tracks->values(static_cast<Eigen::Index>(f), p) : kNaN;
        csv += std::isfinite(v) ? fmt::format(",{:.4f}", v) : std::string(",nan");
      }
    }
    csv += '\n';
  }
  return csv;
}

}  // namespace

namespace {

// The summary before any item: which models run, the closure value and the tolerances.
EvaluationSummary NewSummary(const ReferenceSet& refset, const std::vector<TrainingItem>& train,
                             const std::vector<TrainingItem>& test,
                             const EvaluationOptions& options, double closure) {
  EvaluationSummary summary;
  summary.train_items = train.size();
  summary.test_items = test.size();
  summary.has_ablation = options.run_ablation;
  summary.baseline_from_set = refset.dominance.fitted;
  summary.has_baseline = options.run_baseline && (refset.dominance.fitted || !train.empty());
  summary.has_window = options.run_window && refset.window.fitted;
  summary.has_auto = options.run_auto;
  summary.choice = refset.choice;
  summary.closed_frame_mm = options.closed_frame_mm;
  summary.closure_tolerance_mm = options.closure_tolerance_mm;
  for (ClosureStats* c :
       {&summary.closure_labial, &summary.closure_ablation, &summary.closure_baseline,
        &summary.closure_window, &summary.closure_auto, &summary.closure_measured}) {
    c->closure_value_mm = closure;
  }
  return summary;
}

// The paper's synthesis options with the rest posture at phrase boundaries: the reference set's
// pause statistics, else measured on the training items (the same split the reference set was
// trained on), then kept in summary->rest_mm.
SynthesisOptions WithRestPosture(const ReferenceSet& refset, const std::vector<TrainingItem>& train,
                                 const SynthesisOptions& synthesis, EvaluationSummary* summary) {
  SynthesisOptions out = synthesis;
  if (refset.FindStats(std::string(kPauseSymbol), LabialParam::kLA) == nullptr && !train.empty()) {
    const auto rest = MeasureRestPosture(train, out.phrase_pause_s);
    for (int p = 0; p < kNumLabialParams; ++p) {
      if (!std::isfinite(out.rest_mm[p])) out.rest_mm[p] = rest[p];
    }
    summary->rest_mm = out.rest_mm;
  }
  return out;
}

// The models of the comparison, in the order of their slots.
enum SlotIndex { kLabial, kAblation, kBaseline, kWindow, kAuto, kNumSlots };

// The slots of the comparison, pointing into `summary` (which must outlive them).
std::vector<Slot> MakeSlots(EvaluationSummary* s) {
  std::vector<Slot> slots(kNumSlots);
  const auto slot = [](const char* name, bool on, ModelScores* scores,
                       ModelScores ItemEvaluation::*item_scores, ClosureStats* closure,
                       ClosedFrames* held) {
    Slot out;
    out.name = name;
    out.on = on;
    out.summary_scores = scores;
    out.item_scores = item_scores;
    out.closure = closure;
    out.held = held;
    return out;
  };
  slots[kLabial] = slot("labial", true, &s->labial, &ItemEvaluation::labial, &s->closure_labial,
                        &s->held_labial);
  slots[kAblation] = slot("ablation", s->has_ablation, &s->ablation, &ItemEvaluation::ablation,
                          &s->closure_ablation, &s->held_ablation);
  slots[kBaseline] = slot("baseline", s->has_baseline, &s->baseline, &ItemEvaluation::baseline,
                          &s->closure_baseline, &s->held_baseline);
  slots[kWindow] = slot("window", s->has_window, &s->window, &ItemEvaluation::window,
                        &s->closure_window, &s->held_window);
  slots[kAuto] = slot("auto", s->has_auto, &s->automatic, &ItemEvaluation::automatic,
                      &s->closure_auto, &s->held_auto);
  return slots;
}

// What predicts every item, shared by the items. The referenced objects are NOT owned and must
// outlive this.
struct ItemPredictors {
  const ReferenceSet& refset;
  const Inventory& inventory;
  SynthesisOptions synthesis;  // labial's (with the rest posture)
  SynthesisOptions ablation;   // the same without amplitude adaptation
  const ModelPredictor& predictor;
  // Older sets' dominance model, fitted here on the training items (unused with the set's own).
  const CohenMassaroModel& fitted_baseline;
};

// Every model's predictions of `item` on its measured grid at its measured rate, into the slots'
// tracks; returns the paper's model's synthesis (its fallbacks).
SynthesisResult PredictItem(const ItemPredictors& m, const EvaluationSummary& summary,
                            const TrainingItem& item, std::vector<Slot>* slots) {
  const ParamTracks& measured = item.params;
  const double t0 = measured.start_s, rate = measured.rate_hz;
  const std::size_t n = measured.num_frames();
  std::vector<Slot>& s = *slots;
  SynthesisOptions on_rate = m.synthesis;
  on_rate.rate_hz = rate;
  SynthesisResult r =
      Synthesizer(m.refset, m.inventory, on_rate).SynthesizeOnGrid(item.phones, t0, n);
  s[kLabial].tracks = r.tracks;
  if (summary.has_ablation) {
    SynthesisOptions o = m.ablation;
    o.rate_hz = rate;
    s[kAblation].tracks =
        Synthesizer(m.refset, m.inventory, o).SynthesizeOnGrid(item.phones, t0, n).tracks;
  }
  if (summary.has_baseline) {
    if (summary.baseline_from_set) {
      s[kBaseline].tracks =
          m.predictor.Predict(SynthesisModel::kDominance, item.phones, t0, n, rate);
    } else {
      // Fitted here: at lip contact as the reference set's models are (ModelPredictor).
      s[kBaseline].tracks = m.fitted_baseline.Predict(item.phones, t0, n, rate);
      ApplyLipContact(m.refset.closure, item.phones, m.inventory, &s[kBaseline].tracks);
    }
  }
  if (summary.has_window) {
    s[kWindow].tracks = m.predictor.Predict(SynthesisModel::kWindow, item.phones, t0, n, rate);
  }
  if (summary.has_auto) {
    // What `labial synth --model auto` writes, from the paper's synthesis above.
    s[kAuto].tracks =
        SynthesizeWithModel(m.predictor, ModelRequest::kAuto, on_rate, item.phones, r, nullptr);
  }
  return r;
}

// The item's scores of every model that runs, and their closures and closed frames into the
// summary's counts (the measured tracks' closures too); the pooled figures into the slots.
void ScoreItem(const TrainingItem& item, const ReferenceSet& refset, const Inventory& inventory,
               const EvaluationOptions& options, double closure, std::vector<Slot>* slots,
               ItemEvaluation* e, EvaluationSummary* summary) {
  const ParamTracks& measured = item.params;
  CountClosures(measured, item.phones, inventory, closure, options.closure_tolerance_mm,
                &summary->closure_measured);
  for (Slot& slot : *slots) {
    if (!slot.on) continue;
    Accumulators a;
    Accumulate(slot.tracks, measured, &slot.total, &a);
    e->*slot.item_scores = Scores(a, refset);
    CountClosures(slot.tracks, item.phones, inventory, closure, options.closure_tolerance_mm,
                  slot.closure);
    CountHeld(slot.tracks, measured, closure, options.closed_frame_mm, options.closure_tolerance_mm,
              slot.held);
  }
}

// items/<id>.png: measured, labial and (when run) the dominance model's tracks with the phone
// labels, as the paper's Figure 5; its name into e->plot.
void WriteItemPlot(const TrainingItem& item, const std::vector<Slot>& slots, bool with_baseline,
                   const std::filesystem::path& out_dir, ItemEvaluation* e) {
  const ParamTracks& measured = item.params;
  const double t0 = measured.start_s, rate = measured.rate_hz;
  std::vector<plot::NamedTrack> tracks;
  tracks.push_back({"measured", rate, t0, measured.values, false});
  tracks.push_back({"labial", rate, t0, slots[kLabial].tracks.values, true});
  if (with_baseline) {
    tracks.push_back({"Cohen & Massaro", rate, t0, slots[kBaseline].tracks.values, true});
  }
  std::vector<plot::PhoneMark> marks;
  for (const Phone& p : item.phones.phones) {
    marks.push_back({p.start_s, p.end_s, p.pause ? std::string() : p.symbol});
  }
  e->plot = "items/" + item.id + ".png";
  plot::WritePng(out_dir / e->plot,
                 plot::ParamFigure(fmt::format("{}: RMSE {:.1f} %, r {:.2f}", item.id,
                                               e->labial.rmse_percent, e->labial.r),
                                   tracks, marks),
                 1400, 1000);
}

// One test item: predicted by every model, scored, its files written (with an output folder).
// Throws DataError for an item without frames or phones.
ItemEvaluation EvaluateItem(const ItemPredictors& models, const TrainingItem& item,
                            const EvaluationOptions& options, double closure,
                            const std::filesystem::path& out_dir, std::vector<Slot>* slots,
                            EvaluationSummary* summary) {
  const ParamTracks& measured = item.params;
  ItemEvaluation e;
  e.id = item.id;
  e.duration_s = measured.duration_s();
  if (measured.num_frames() == 0 || item.phones.phones.empty()) {
    throw DataError("", "item " + item.id, "no frames or no phones to evaluate");
  }
  e.fallbacks = PredictItem(models, *summary, item, slots).fallbacks.size();
  ScoreItem(item, models.refset, models.inventory, options, closure, slots, &e, summary);
  if (!out_dir.empty()) {
    e.tracks_csv = "items/" + item.id + ".csv";
    WriteFileAtomically(out_dir / e.tracks_csv, ItemCsv(measured, *slots));
  }
  if (options.plots && !out_dir.empty()) {
    WriteItemPlot(item, *slots, summary->has_baseline, out_dir, &e);
  }
  return e;
}

// summary.json, table.md, table.csv and index.html into the output folder.
void WriteSummaryFiles(const EvaluationSummary& summary, const std::filesystem::path& out_dir) {
  WriteFileAtomically(out_dir / "summary.json", summary.Json());
  WriteFileAtomically(out_dir / "table.md", summary.Table());
  WriteFileAtomically(out_dir / "table.csv", summary.Csv());
  const std::string html = Html(summary, out_dir);
  WriteFileAtomically(out_dir / "index.html", html);
}

}  // namespace

EvaluationSummary Evaluate(const ReferenceSet& refset, const Inventory& inventory,
                           const std::vector<TrainingItem>& train_items,
                           const std::vector<TrainingItem>& test_items,
                           const EvaluationOptions& options, const std::filesystem::path& out_dir,
                           Progress* progress) {
  if (!options.Check()) throw UsageError("evaluation options are invalid");
  if (test_items.empty()) throw DataError("evaluation: no item to evaluate on");
  const auto started = std::chrono::steady_clock::now();
  const double closure = ClosureValue(refset, inventory);
  EvaluationSummary summary = NewSummary(refset, train_items, test_items, options, closure);
  const SynthesisOptions synthesis =
      WithRestPosture(refset, train_items, options.synthesis, &summary);
  SynthesisOptions ablation = synthesis;
  ablation.amplitude_adaptation = false;

  const ModelPredictor predictor(refset, inventory, synthesis);
  summary.auto_models = predictor.Resolve(ModelRequest::kAuto);
  // An older set's dominance model is fitted here, on the training items.
  CohenMassaroModel fitted_baseline;
  if (summary.has_baseline && !summary.baseline_from_set) {
    ReportStart(progress, "fit baseline", 1);
    fitted_baseline = CohenMassaroModel::Fit(train_items, refset, inventory, options.baseline,
                                             &summary.baseline_fit);
    ReportFinish(progress);
  }
  const ItemPredictors models{.refset = refset,
                              .inventory = inventory,
                              .synthesis = synthesis,
                              .ablation = ablation,
                              .predictor = predictor,
                              .fitted_baseline = fitted_baseline};

  if (!out_dir.empty()) std::filesystem::create_directories(out_dir / "items");
  std::vector<Slot> slots = MakeSlots(&summary);
  ReportStart(progress, "evaluate", test_items.size());
  for (const TrainingItem& item : test_items) {
    summary.items.push_back(
        EvaluateItem(models, item, options, closure, out_dir, &slots, &summary));
    ReportAdvance(progress);
  }
  ReportFinish(progress);
  for (Slot& slot : slots) {
    if (slot.on) *slot.summary_scores = Scores(slot.total, refset);
  }
  summary.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!out_dir.empty()) WriteSummaryFiles(summary, out_dir);
  return summary;
}

}  // namespace labial
