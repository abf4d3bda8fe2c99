// labial evaluate --refset speaker.h5 --manifest M [--split test] --out DIR: the reference set's
//   predictions against the measured tracks of one split of the manifest, per item and overall:
//   auto, the paper's model, the dominance model (Cohen & Massaro: the set's own, or fitted on the
//   train split for older sets), the window model and the ablation without amplitude adaptation
//   (synthesis/evaluation.h). Writes DIR/summary.json, DIR/table.md, DIR/table.csv, a plot per
//   item (DIR/items/<id>.png) and a self-contained DIR/index.html; prints the table.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/command.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "pipeline/corpus_jobs.h"
#include "synthesis/evaluation.h"
#include "training/reference_set.h"
#include "training/training_items.h"

namespace labial::cli {
namespace {

struct EvaluateFlags {
  std::string refset, manifest, split = "test", out, params, map, sensor_set;
  std::string method = "exact";
  bool recorded_params = false;
  bool no_smooth = false;
  bool no_baseline = false;
  bool no_ablation = false;
  bool no_window = false;
  double closed_frame_mm = EvaluationOptions().closed_frame_mm;
  bool no_plots = false;
  bool paper_weights = false;
  bool context_vowel_targets = false;
  bool no_refset_settings = false;
  double resistance_spread = SynthesisOptions().resistance_spread_percent;
  std::size_t baseline_frames = CohenMassaroOptions().max_frames;
  int baseline_iterations = CohenMassaroOptions().max_iterations;
  double tolerance_mm = EvaluationOptions().closure_tolerance_mm;
};

void RunEvaluate(const EvaluateFlags& f) {
  Split split;
  if (!ParseSplit(f.split, &split)) throw UsageError("--split " + f.split + ": train or test");
  EvaluationOptions options;
  options.run_baseline = !f.no_baseline;
  options.run_ablation = !f.no_ablation;
  options.run_window = !f.no_window;
  options.closed_frame_mm = f.closed_frame_mm;
  options.plots = !f.no_plots;
  options.closure_tolerance_mm = f.tolerance_mm;
  options.baseline.max_frames = f.baseline_frames;
  options.baseline.max_iterations = f.baseline_iterations;
  // The paper's Eq. 2 weights: a2 (sigmoid starts) for vowels only.
  if (f.paper_weights) options.synthesis.consonant_weights.a2 = 0.0;
  options.synthesis.resistance_spread_percent = f.resistance_spread;
  options.synthesis.vowel_targets_from_context = f.context_vowel_targets;
  options.synthesis.use_reference_set_settings = !f.no_refset_settings;
  if (f.method == "bobyqa") options.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kBobyqa;
  if (f.method == "newuoa") options.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kNewuoa;
  if (f.method == "praxis") options.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kPraxis;
  if (!options.Check()) {
    throw UsageError(
        "evaluation options out of range (--tolerance > 0, --closed-frame > 0, "
        "--baseline-frames >= 1, "
        "--baseline-iterations >= 1, --resistance-spread >= 0)");
  }
  const ReferenceSet refset = ReadReferenceSet(f.refset);
  const Manifest manifest = LoadManifest(f.manifest);
  pipeline::EvaluateJobOptions job;
  job.split = split;
  job.evaluation = options;
  job.items.params_file = f.params;
  job.items.symbol_map_file = f.map;
  job.items.item_params.smooth = !f.no_smooth;
  job.items.item_params.ema_sensor_set = f.sensor_set;
  job.items.use_recorded_params = f.recorded_params;
  std::unique_ptr<Progress> bar = MakeProgressBar();
  const EvaluationSummary summary =
      pipeline::EvaluateOnManifest(refset, manifest, job, f.out, bar.get());
  std::printf("%s\n\n%s\n", summary.BriefReport().c_str(), summary.Table().c_str());
  if (summary.has_baseline && !summary.baseline_from_set) {
    std::printf("%s\n", summary.baseline_fit.BriefReport().c_str());
  }
  std::printf("wrote %s (summary.json, table.md, table.csv, index.html%s)\n", f.out.c_str(),
              summary.items.empty() || summary.items.front().plot.empty() ? "" : ", items/*.png");
}

void SetupEvaluate(CLI::App& app) {
  auto f = std::make_shared<EvaluateFlags>();
  CLI::App* sub = app.add_subcommand(
      "evaluate",
      "Predicted against measured trajectories of a manifest's held-out items: RMSE % of range "
      "and Pearson r per parameter, per item and overall, closures and closed frames held, for "
      "auto and each of the reference set's models (paper, dominance, window) and the ablation "
      "without amplitude adaptation");
  sub->add_option("--refset", f->refset, "The speaker's reference set (HDF5, `labial train`)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--manifest", f->manifest, "Corpus manifest (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--split", f->split, "Split to evaluate on: test or train")
      ->check(CLI::IsMember({"test", "train"}))
      ->capture_default_str();
  sub->add_option("--out", f->out, "Folder to write summary.json, table.md, plots, index.html")
      ->required();
  sub->add_option("--params", f->params,
                  "Parameter tracks (track file from `labial params` or the main job); default: "
                  "computed from each item's track recording");
  sub->add_flag("--recorded-params", f->recorded_params,
                "Use the parameter tracks an item's .h5 track file already holds (e.g. a "
                "simulator's ground truth) instead of recomputing them from its markers");
  sub->add_flag("--no-smooth", f->no_smooth,
                "Parameters computed from recordings are not smoothed (no effect with --params)");
  sub->add_option("--sensor-set", f->sensor_set, "EMA sensor set by name (default: automatic)");
  sub->add_option("--map", f->map, "User symbol map overriding the built-in ones")
      ->check(CLI::ExistingFile);
  sub->add_flag("--no-baseline", f->no_baseline, "Skip the Cohen & Massaro baseline");
  sub->add_flag("--no-window", f->no_window, "Skip the window model (auto still uses it)");
  sub->add_option("--closed-frame", f->closed_frame_mm,
                  "Closed frames held: a measured frame is closed when its LA is within this of "
                  "the speaker's closure, mm (held: predicted within --tolerance)")
      ->capture_default_str();
  sub->add_flag("--no-ablation", f->no_ablation, "Skip the ablation without amplitude adaptation");
  sub->add_flag("--no-plots", f->no_plots, "No plot per item (the HTML page has the tables only)");
  sub->add_option("--baseline-frames", f->baseline_frames,
                  "Baseline fit: at most this many training frames per parameter")
      ->capture_default_str();
  sub->add_option("--baseline-iterations", f->baseline_iterations,
                  "Baseline fit: Ceres iterations per parameter")
      ->capture_default_str();
  sub->add_option("--tolerance", f->tolerance_mm,
                  "A bilabial is closed when its lowest predicted LA is within this of the "
                  "speaker's closure value, mm")
      ->capture_default_str();
  sub->add_flag("--paper-weights", f->paper_weights,
                "Eq. 2 with the paper's weights: a2 for vowels only (default: resistant consonants "
                "weigh their sigmoid starts too)");
  sub->add_flag("--context-vowel-targets", f->context_vowel_targets,
                "Eq. 2 vowel targets: the vowel's mean over its training contexts instead of its "
                "isolated-vowel mean (the paper)");
  sub->add_flag(
      "--no-refset-settings", f->no_refset_settings,
      "Eq. 2 as configured here, ignoring the Eq. 2 settings (paradigmatic scale, "
      "stiffness, vowel targets) and the junction weights and widths that `labial train` chose by "
      "cross-validation and stored in the reference set (which otherwise take "
      "precedence over --context-vowel-targets)");
  sub->add_option("--resistance-spread", f->resistance_spread,
                  "Eq. 2 paradigmatic weights scaled by 1 / (1 + (sd / (this % of range))^2), sd "
                  "the phoneme's spread at its centre; 0: unscaled")
      ->capture_default_str();
  sub->add_option("--adaptation-method", f->method,
                  "Eq. 2 minimiser: exact (chain DP), bobyqa, newuoa, praxis (NLopt Powell-type)")
      ->check(CLI::IsMember({"exact", "bobyqa", "newuoa", "praxis"}))
      ->capture_default_str();
  DeferOn(sub, [f] { RunEvaluate(*f); });
}

}  // namespace

LABIAL_REGISTER_COMMAND(81, SetupEvaluate);

}  // namespace labial::cli
