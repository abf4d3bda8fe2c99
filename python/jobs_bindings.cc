// labial.train, labial.evaluate, labial.run: the commands of the same names, through the same
// library functions (pipeline/corpus_jobs.h, pipeline/run.h), their progress in `logging`.
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/error.h"
#include "core/io/manifest.h"
#include "pipeline/corpus_jobs.h"
#include "pipeline/run.h"
#include "pipeline/stamp.h"
#include "python/bindings.h"
#include "python/logging_bridge.h"
#include "python/refset_handle.h"

namespace labial::python {
namespace {

// `labial train`'s flags by their Python names (--no-X flags as X=False).
pipeline::TrainJobOptions TrainOptions(const py::kwargs& kwargs) {
  pipeline::TrainJobOptions o;
  o.training.num_threads = 1;
  std::string loss = RobustLossName(o.training.fit.loss);
  bool adopt_given = false;
  const KwargSetters setters = {
      {"params", [&](py::handle v) { o.items.params_file = v.cast<std::filesystem::path>(); }},
      {"map", [&](py::handle v) { o.items.symbol_map_file = v.cast<std::filesystem::path>(); }},
      {"transitions", [&](py::handle v) { o.transitions_csv = v.cast<std::filesystem::path>(); }},
      {"all_splits", [&](py::handle v) { o.training.train_split_only = !v.cast<bool>(); }},
      {"threads", [&](py::handle v) { o.training.num_threads = v.cast<int>(); }},
      {"max_rms", [&](py::handle v) { o.training.fit.max_rms_percent = v.cast<double>(); }},
      {"flat", [&](py::handle v) { o.training.fit.flat_amplitude_percent = v.cast<double>(); }},
      {"edge_as_flat", [&](py::handle v) { o.training.fit.edge_fits_as_flat = v.cast<bool>(); }},
      {"measure_lag", [&](py::handle v) { o.training.measure_lag = v.cast<bool>(); }},
      {"loss", [&](py::handle v) { loss = v.cast<std::string>(); }},
      {"loss_scale", [&](py::handle v) { o.training.fit.loss_scale_percent = v.cast<double>(); }},
      {"refine", [&](py::handle v) { o.training.refine_constraints = v.cast<bool>(); }},
      {"st_on_pr", [&](py::handle v) { o.training.use_st_on_pr = v.cast<bool>(); }},
      {"adopt",
       [&](py::handle v) {
         o.training.adopt_spread_percent = v.cast<double>();
         adopt_given = true;
       }},
      {"release", [&](py::handle v) { o.training.release_spread_percent = v.cast<double>(); }},
      {"smooth", [&](py::handle v) { o.items.item_params.smooth = v.cast<bool>(); }},
      {"sensor_set",
       [&](py::handle v) { o.items.item_params.ema_sensor_set = v.cast<std::string>(); }},
      {"recorded_params", [&](py::handle v) { o.items.use_recorded_params = v.cast<bool>(); }},
      {"select", [&](py::handle v) { o.select_model = v.cast<bool>(); }},
      {"folds", [&](py::handle v) { o.selection.folds = v.cast<int>(); }},
  };
  ApplyKwargs("train", kwargs, setters);
  if (!ParseRobustLoss(loss, &o.training.fit.loss)) {
    throw UsageError("train: loss='" + loss + "': expected none, huber, cauchy or soft_l1");
  }
  // An adopt threshold given is kept; the selection still weighs Eq. 2.
  if (adopt_given) o.selection.adopt_spread_percent.clear();
  return o;
}

py::dict Train(const std::filesystem::path& manifest_path, const std::filesystem::path& out,
               const py::kwargs& kwargs) {
  SyncLogLevel();
  const pipeline::TrainJobOptions options = TrainOptions(kwargs);
  pipeline::TrainJobResult result;
  {
    py::gil_scoped_release release;
    LoggingProgress progress;
    const Manifest manifest = LoadManifest(manifest_path);
    result = pipeline::TrainOnManifest(manifest, options, out, &progress);
  }
  py::dict d;
  d["refset"] = out;
  d["sigmoids"] = result.set.sigmoids.size();
  d["phoneme_statistics"] = result.set.phoneme_stats.size();
  d["vowels"] = result.set.vowels.size();
  d["transitions"] = result.training.transitions.size();
  d["items_used"] = result.training.items_used;
  d["selected"] = result.selected;
  d["report"] = result.training.BriefReport();
  d["selection_report"] = result.selected ? result.selection.BriefReport() : std::string();
  d["seconds"] = result.training.time_s;
  return d;
}

pipeline::EvaluateJobOptions EvaluateOptions(const py::kwargs& kwargs) {
  pipeline::EvaluateJobOptions o;
  std::string split = "test", method = "exact";
  bool paper_weights = false;
  EvaluationOptions& e = o.evaluation;
  const KwargSetters setters = {
      {"split", [&](py::handle v) { split = v.cast<std::string>(); }},
      {"params", [&](py::handle v) { o.items.params_file = v.cast<std::filesystem::path>(); }},
      {"recorded_params", [&](py::handle v) { o.items.use_recorded_params = v.cast<bool>(); }},
      {"smooth", [&](py::handle v) { o.items.item_params.smooth = v.cast<bool>(); }},
      {"sensor_set",
       [&](py::handle v) { o.items.item_params.ema_sensor_set = v.cast<std::string>(); }},
      {"map", [&](py::handle v) { o.items.symbol_map_file = v.cast<std::filesystem::path>(); }},
      {"baseline", [&](py::handle v) { e.run_baseline = v.cast<bool>(); }},
      {"ablation", [&](py::handle v) { e.run_ablation = v.cast<bool>(); }},
      {"plots", [&](py::handle v) { e.plots = v.cast<bool>(); }},
      {"baseline_frames", [&](py::handle v) { e.baseline.max_frames = v.cast<std::size_t>(); }},
      {"baseline_iterations", [&](py::handle v) { e.baseline.max_iterations = v.cast<int>(); }},
      {"tolerance", [&](py::handle v) { e.closure_tolerance_mm = v.cast<double>(); }},
      {"paper_weights", [&](py::handle v) { paper_weights = v.cast<bool>(); }},
      {"context_vowel_targets",
       [&](py::handle v) { e.synthesis.vowel_targets_from_context = v.cast<bool>(); }},
      {"refset_settings",
       [&](py::handle v) { e.synthesis.use_reference_set_settings = v.cast<bool>(); }},
      {"resistance_spread",
       [&](py::handle v) { e.synthesis.resistance_spread_percent = v.cast<double>(); }},
      {"method", [&](py::handle v) { method = v.cast<std::string>(); }},
  };
  ApplyKwargs("evaluate", kwargs, setters);
  if (!ParseSplit(split, &o.split))
    throw UsageError("evaluate: split='" + split + "': train or test");
  // The paper's Eq. 2 weights: a2 (sigmoid starts) for vowels only.
  if (paper_weights) e.synthesis.consonant_weights.a2 = 0.0;
  if (method == "bobyqa") {
    e.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kBobyqa;
  } else if (method == "newuoa") {
    e.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kNewuoa;
  } else if (method == "praxis") {
    e.synthesis.adaptation.algorithm = AmplitudeAlgorithm::kPraxis;
  } else if (method != "exact") {
    throw UsageError("evaluate: method='" + method + "': expected exact, bobyqa, newuoa or praxis");
  }
  return o;
}

py::dict Evaluate(py::handle refset, const std::filesystem::path& manifest_path,
                  const std::filesystem::path& out, const py::kwargs& kwargs) {
  SyncLogLevel();
  const pipeline::EvaluateJobOptions options = EvaluateOptions(kwargs);
  std::shared_ptr<const ReferenceSet> set;
  std::filesystem::path set_path;
  if (py::isinstance<ReferenceSetHandle>(refset)) {
    set = refset.cast<const ReferenceSetHandle&>().set;
  } else {
    set_path = refset.cast<std::filesystem::path>();
  }
  EvaluationSummary summary;
  {
    py::gil_scoped_release release;
    if (!set) set = std::make_shared<const ReferenceSet>(ReadReferenceSet(set_path));
    LoggingProgress progress;
    const Manifest manifest = LoadManifest(manifest_path);
    summary = pipeline::EvaluateOnManifest(*set, manifest, options, out, &progress);
  }
  py::dict d = py::module_::import("json").attr("loads")(summary.Json()).cast<py::dict>();
  d["report"] = summary.BriefReport();
  d["table"] = summary.Table();
  return d;
}

// `labial run`'s flags.
pipeline::RunOptions ReadRunOptions(const std::filesystem::path& out, const py::kwargs& kwargs) {
  pipeline::RunOptions o;
  o.out_dir = out;
  // The baseline is off unless asked for, as on the command line (--baseline).
  bool baseline = false;
  const KwargSetters setters = {
      {"shard",
       [&](py::handle v) {
         pipeline::ParseShard(v.cast<std::string>(), &o.shard_index, &o.shard_count);
       }},
      {"threads", [&](py::handle v) { o.threads = v.cast<int>(); }},
      {"force", [&](py::handle v) { o.force = v.cast<bool>(); }},
      {"train", [&](py::handle v) { o.train = v.cast<bool>(); }},
      {"evaluate", [&](py::handle v) { o.evaluate = v.cast<bool>(); }},
      {"report", [&](py::handle v) { o.report = v.cast<bool>(); }},
      {"baseline", [&](py::handle v) { baseline = v.cast<bool>(); }},
      {"annotation_tolerance", [&](py::handle v) { o.annotation_tolerance_s = v.cast<double>(); }},
  };
  ApplyKwargs("run", kwargs, setters);
  o.evaluation.run_baseline = baseline;
  if (!o.Check()) throw UsageError("run: invalid options: " + o.Problems());
  return o;
}

const char* StatusName(pipeline::ItemStatus status) {
  switch (status) {
    case pipeline::ItemStatus::kDone:
      return "done";
    case pipeline::ItemStatus::kReused:
      return "reused";
    case pipeline::ItemStatus::kFailed:
      return "failed";
    case pipeline::ItemStatus::kOtherShard:
      return "other shard";
  }
  return "?";
}

py::dict RunSummaryDict(const pipeline::RunSummary& s) {
  py::list items;
  for (const pipeline::ItemOutcome& item : s.items) {
    py::dict row;
    row["id"] = item.id;
    row["status"] = StatusName(item.status);
    row["error"] = item.error;
    row["warnings"] = item.warnings;
    row["frames"] = item.frames;
    row["seconds"] = item.seconds;
    items.append(row);
  }
  py::dict d;
  d["items"] = items;
  d["trained"] = s.trained;
  d["training_reused"] = s.training_reused;
  d["evaluated"] = s.evaluated;
  d["evaluation_reused"] = s.evaluation_reused;
  d["overall_rmse_percent"] = s.overall_rmse_percent;
  d["overall_r"] = s.overall_r;
  d["reference_set"] = s.reference_set;
  d["report_html"] = s.report;
  d["seconds"] = s.seconds;
  d["report"] = s.BriefReport();
  return d;
}

py::dict Run(const std::filesystem::path& manifest_path, const std::filesystem::path& out,
             const py::kwargs& kwargs) {
  SyncLogLevel();
  const pipeline::RunOptions options = ReadRunOptions(out, kwargs);
  pipeline::RunSummary summary;
  std::filesystem::path manifest_file;
  {
    py::gil_scoped_release release;
    LoggingProgress progress;
    const Manifest manifest = LoadManifest(manifest_path);
    manifest_file = manifest.path;
    summary = pipeline::RunJob(manifest, options, &progress);
  }
  // As the command line: failed items are an error once the others are kept.
  const std::size_t failed = summary.Count(pipeline::ItemStatus::kFailed);
  if (failed > 0) {
    throw DataError(manifest_file, "",
                    fmt::format("{} item(s) failed; the others are kept, rerun to resume", failed));
  }
  return RunSummaryDict(summary);
}

}  // namespace

void BindJobs(py::module_& m) {
  m.def("train", &Train, py::arg("manifest"), py::arg("out"),
        R"doc(train(manifest, out, **options) -> summary dict: `labial train MANIFEST --out OUT`.
Options, as the command's flags: params, map, transitions (CSV path), all_splits, threads
(default 1; 0 all cores), max_rms, flat, loss, loss_scale, refine, st_on_pr, adopt, release,
smooth, sensor_set, recorded_params, select (False: --no-select), folds. Progress and messages
go to logging.getLogger("labial").)doc");
  m.def("evaluate", &Evaluate, py::arg("refset"), py::arg("manifest"), py::arg("out"),
        R"doc(evaluate(refset, manifest, out, **options) -> summary dict (summary.json's content,
plus "report" and "table"): `labial evaluate --refset R --manifest M --out OUT`. refset: a path
or a ReferenceSet. Options: split ("test"), params, recorded_params, smooth, sensor_set, map,
baseline, ablation, plots, baseline_frames, baseline_iterations, tolerance, paper_weights,
context_vowel_targets, refset_settings, resistance_spread, method.)doc");
  m.def("run", &Run, py::arg("manifest"), py::arg("out"),
        R"doc(run(manifest, out, **options) -> summary dict: the main job, `labial run MANIFEST
--out OUT`. Options: shard ("I/N"), threads, force, train, evaluate, report, baseline,
annotation_tolerance. Raises labial.DataError when items failed (the others are kept).)doc");
}

}  // namespace labial::python
