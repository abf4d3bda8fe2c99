#ifndef LABIAL_SYNTHESIS_EVALUATION_H_
#define LABIAL_SYNTHESIS_EVALUATION_H_

// Evaluation of synthesis against measured tracks of held-out items (the paper's section 4):
// per item and overall, per parameter, RMSE as % of the parameter's full range (the reference
// set's range) and Pearson r, predicted vs measured, for
//   - labial: the paper's model, the synthesizer as configured;
//   - ablation: the same without amplitude adaptation (Eq. 2);
//   - baseline: the dominance model, Cohen & Massaro's dominance functions with Cosi's resistance
//     term (synthesis/cohen_massaro.h): the set's own (fitted in training) when it holds one,
//     else fitted with Ceres on the training items here (older sets);
//   - window: the set's sliding-window regression (synthesis/window_model.h), when it holds one;
//   - auto: per parameter the model the set chose in training (synthesis/model_choice.h).
// Overall figures pool every frame of every item per parameter; "overall" is the mean of the
// available parameters' pooled figures. The speaker's closure value is the set's (measured in
// training, ReferenceSet::closure), for older sets the mean LA at the centre of the phonemes whose
// prior target on LA is a closure (/p b m/). Bilabial closures: the share of bilabial segments
// whose minimum predicted LA lies within closure_tolerance_mm of it. Closed frames held (the
// salience measure): of the frames where the measured LA is within closed_frame_mm of it, the
// share predicted within closure_tolerance_mm.

#include <array>
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/progress.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/metrics.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "training/reference_set.h"
#include "training/training.h"

namespace labial {

struct EvaluationOptions {
  SynthesisOptions synthesis;  // rate_hz is ignored: predictions use each item's measured grid
  CohenMassaroOptions baseline;
  bool run_baseline = true;
  bool run_ablation = true;
  bool plots = true;  // a PNG per item and an HTML page (when built with plots)
  double closure_tolerance_mm = 1.0;
  // A measured frame is closed when its LA is within this of the closure value, mm (> 0).
  double closed_frame_mm = 0.5;
  bool run_window = true;  // when the set holds a window model
  bool run_auto = true;
  // The rest posture used at phrase boundaries when the reference set has no pause statistics,
  // measured on the training items (SynthesisOptions::rest_mm); NaN: not measured.
  std::array<double, kNumLabialParams> rest_mm = {
      SynthesisOptions::kUnknownMm, SynthesisOptions::kUnknownMm, SynthesisOptions::kUnknownMm,
      SynthesisOptions::kUnknownMm};  // (> 0)
  bool Check() const;
  // Every option that changes the evaluation's results, by name (for stamps): the synthesis's
  // and the baseline's as "synthesis.NAME" and "baseline.NAME".
  std::map<std::string, std::string> ToMap() const;
};

struct ModelScores {
  std::array<TrackAgreement, kNumLabialParams> params{};
  double rmse_percent = 0.0;  // mean over available parameters
  double r = 0.0;
};

struct ClosureStats {
  std::size_t bilabials = 0;
  std::size_t within = 0;
  double closure_value_mm = 0.0;
  double fraction() const { return bilabials ? static_cast<double>(within) / bilabials : 0.0; }
};

// The salience measure: measured frames at closure, and those predicted at closure too.
struct ClosedFrames {
  std::size_t closed = 0;  // measured LA within closed_frame_mm of the closure
  std::size_t held = 0;    // of those, predicted within closure_tolerance_mm
  double fraction() const { return closed ? static_cast<double>(held) / closed : 0.0; }
};

struct ItemEvaluation {
  std::string id;
  double duration_s = 0.0;
  ModelScores labial, ablation, baseline, window, automatic;
  std::string plot;  // file name in the output folder, empty without plots
  // items/<id>.csv in the output folder: time_s, then measured_LA .. JA, labial_*, ablation_*,
  // baseline_*, window_*, auto_* (the models run), mm, one row per measured frame; empty without
  // an output folder.
  std::string tracks_csv;
  std::size_t fallbacks = 0;
};

struct EvaluationSummary {
  std::size_t train_items = 0;
  std::size_t test_items = 0;
  ModelScores labial, ablation, baseline, window, automatic;
  bool has_ablation = false, has_baseline = false, has_window = false, has_auto = false;
  // The baseline is the set's dominance model (fitted in training), else fitted here.
  bool baseline_from_set = false;
  // The models of each parameter under auto and their weights, and the set's cross-validated
  // figures behind them.
  ModelMix auto_models = ModelMix::Single(SynthesisModel::kPaper);
  ModelChoice choice;
  ClosureStats closure_labial, closure_ablation, closure_baseline, closure_window, closure_auto;
  ClosedFrames held_labial, held_ablation, held_baseline, held_window, held_auto;
  double closed_frame_mm = 0.5;
  // The same count on the measured tracks (how often the speaker's own data is within tolerance).
  ClosureStats closure_measured;
  double closure_tolerance_mm = 1.0;
  // The rest posture used at phrase boundaries when the reference set has no pause statistics,
  // measured on the training items (SynthesisOptions::rest_mm); NaN: not measured.
  std::array<double, kNumLabialParams> rest_mm = {
      SynthesisOptions::kUnknownMm, SynthesisOptions::kUnknownMm, SynthesisOptions::kUnknownMm,
      SynthesisOptions::kUnknownMm};
  std::vector<ItemEvaluation> items;
  CohenMassaroSummary baseline_fit;
  double time_s = 0.0;
  // The side-by-side table (Markdown): auto, labial, baseline, window, ablation, the paper's
  // 11.66 % / 0.67; then which model auto uses for each parameter and why.
  std::string Table() const;
  // The same rows as CSV (table.csv): model, overall and per-parameter figures, closures.
  std::string Csv() const;
  std::string BriefReport() const;
  // {"overall": {"rmse_percent", "r"}, "parameters": {"LA": {...}}, "items": [...], ...}
  std::string Json() const;
};

// Evaluates on `test_items` (measured tracks + phones); the baseline is fitted on `train_items`.
// With a non-empty `out_dir`, writes summary.json, table.md, table.csv, items/<id>.csv (every
// model's frames beside the measured ones), (with plots) a PNG per item (items/<id>.png: predicted
// against measured with phone labels, as the paper's Figure 5), and index.html, a self-contained
// page (the tables, every plot embedded); every file atomically. Throws DataError when no test item
// is given, UsageError for invalid options.
EvaluationSummary Evaluate(const ReferenceSet& refset, const Inventory& inventory,
                           const std::vector<TrainingItem>& train_items,
                           const std::vector<TrainingItem>& test_items,
                           const EvaluationOptions& options, const std::filesystem::path& out_dir,
                           Progress* progress = nullptr);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_EVALUATION_H_
