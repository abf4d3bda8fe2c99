#ifndef LABIAL_PIPELINE_RUN_H_
#define LABIAL_PIPELINE_RUN_H_

// The main job, `labial run MANIFEST --out DIR`: every item ingested (stereo recordings captured
// and tracked, measured tracks imported), its parameters computed and smoothed, the speaker's
// reference set trained on the train split, evaluated on the test split, and a report written.
//
// The output folder (each result written atomically, its stamp last; pipeline/stamp.h):
//   DIR/capture/<id>.h5, calibration.yml   stereo items: 3D markers (labial capture)
//   DIR/items/<id>.h5, <id>.stamp.json     every item: its markers (head frame) and parameters
//   DIR/params.h5                          all items' parameters in one track file
//   DIR/speaker.h5, speaker.stamp.json     the reference set
//   DIR/evaluation/                        summary.json, plots, index.html
//   DIR/report/index.html                  the self-contained report
//   DIR/run.json                           the summary of the last run
// A run that is interrupted resumes where it stopped; a re-run redoes only what changed (inputs,
// options or tool version). With a shard (--shard I/N) only the ingest of that share of the items
// runs; `labial merge` joins the shards' folders and a final run trains and evaluates.

#include <filesystem>
#include <string>
#include <vector>

#include "core/io/manifest.h"
#include "core/progress.h"
#include "params/item_params.h"
#include "synthesis/evaluation.h"
#include "synthesis/model_selection.h"
#include "tracking/capture_pipeline.h"
#include "training/training.h"

namespace labial::pipeline {

struct RunOptions {
  std::filesystem::path out_dir;
  // This run's share of the items: shard_index in [0, shard_count).
  int shard_index = 0;
  int shard_count = 1;
  // Items processed in parallel (0: hardware concurrency).
  int threads = 0;
  // Redo every result even when its stamp is current.
  bool force = false;
  // Stages after the ingest (ignored, as off, for a shard of several).
  bool train = true;
  bool evaluate = true;
  bool report = true;
  // An item's annotation must span its recording: phones may not run past either end, and the
  // annotation may not stop short of either end, by more than this (s). Otherwise the item fails.
  double annotation_tolerance_s = 0.1;

  CaptureOptions capture;
  ItemParamsOptions params;
  TrainingOptions training;
  // Choose the adopt thresholds and Eq. 2 settings by cross-validation over the training
  // sentences, as `labial train` does; a corpus with fewer training sentences than folds is
  // trained with the options as given (and the log says so).
  bool select_model = true;
  ModelSelectionOptions selection;
  EvaluationOptions evaluation;

  bool Check() const;
  // The option groups failing Check(), for the error message; empty when Check() passes.
  std::string Problems() const;
};

enum class ItemStatus { kDone, kReused, kFailed, kOtherShard };

struct ItemOutcome {
  std::string id;
  ItemStatus status = ItemStatus::kDone;
  std::string error;  // for kFailed: the DataError's text (file, place, problem)
  // Problems the job went on with, e.g. a parameter left unavailable over a gap longer than the
  // smoothing fills ("LA: 1.00 s gap (frames 60-179, 0.500-1.492 s) left unfilled").
  std::vector<std::string> warnings;
  std::size_t frames = 0;
  double seconds = 0.0;
};

struct RunSummary {
  std::vector<ItemOutcome> items;  // manifest order
  CaptureRunSummary capture;
  bool trained = false;  // false: skipped (shard) or reused
  bool training_reused = false;
  TrainingSummary training;
  bool evaluated = false;
  bool evaluation_reused = false;
  EvaluationSummary evaluation;  // when evaluated (not reused)
  double overall_rmse_percent = 0.0;
  double overall_r = 0.0;
  std::filesystem::path reference_set;
  std::filesystem::path report;
  // Wall time of the stages (reused stages cost their check), and of the job up to the report.
  double ingest_s = 0.0;  // parameters of every item (the capture has its own, capture.seconds)
  double training_s = 0.0;
  double evaluation_s = 0.0;
  double seconds = 0.0;

  std::size_t Count(ItemStatus status) const;
  // Counts per status, training and evaluation figures, where the report is.
  std::string BriefReport() const;
};

// Runs the job. Throws DataError when the job cannot go on (no item ingested, training impossible,
// the output folder unwritable or full); a failing item (its recording unreadable, its calibration
// missing, its annotation naming an unknown symbol or not spanning its recording) is reported in
// the summary and left out while the others go on. Temporary files that a killed run left behind
// (AtomicFile's NAME.tmp.PID.N of a process that no longer runs) are removed first. `progress`
// may be null (not owned).
RunSummary RunJob(const Manifest& manifest, const RunOptions& options, Progress* progress);

// Joins the item results of shard folders into `out_dir` (which may be one of them). Throws
// DataError when two shards hold different results for one item.
std::size_t MergeShards(const std::vector<std::filesystem::path>& shard_dirs,
                        const std::filesystem::path& out_dir);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_RUN_H_
