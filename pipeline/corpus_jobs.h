#ifndef LABIAL_PIPELINE_CORPUS_JOBS_H_
#define LABIAL_PIPELINE_CORPUS_JOBS_H_

// `labial train` and `labial evaluate` after their flags are read: the library calls those
// commands make, in one place, so that the command line and the Python module (python/) run the
// same code. Flags (or keyword arguments) become the options below in the caller.

#include <filesystem>
#include <string>

#include "core/io/manifest.h"
#include "core/progress.h"
#include "synthesis/evaluation.h"
#include "synthesis/model_selection.h"
#include "training/reference_set.h"
#include "training/training.h"
#include "training/training_items.h"

namespace labial::pipeline {

struct TrainJobOptions {
  TrainingOptions training;
  // How the items' parameters are found (the track file, the symbol map, smoothing...).
  // train_split_only is set from training.train_split_only.
  TrainingItemsOptions items;
  // Choose the adopt thresholds and Eq. 2 settings by cross-validation (`--no-select`: false).
  bool select_model = true;
  ModelSelectionOptions selection;
  // Every relevant transition (fitted or not, with the reason) to this CSV; empty: none.
  std::filesystem::path transitions_csv;
};

struct TrainJobResult {
  ReferenceSet set;
  TrainingSummary training;
  // Whether the selection ran (a corpus with fewer training sentences than folds is trained with
  // the options as given); `selection` is filled when it did.
  bool selected = false;
  ModelSelectionSummary selection;
};

// Loads the manifest's items, trains the reference set as `labial train` does and writes it to
// `out` (and the transitions CSV when asked), atomically. Throws DataError for bad data (naming
// the file and the place), UsageError for options out of range. `progress` may be null.
TrainJobResult TrainOnManifest(const Manifest& manifest, const TrainJobOptions& options,
                               const std::filesystem::path& out, Progress* progress);

// The transitions of a training as CSV: item,param,key,window_begin_s,window_end_s,
// end_of_first_s,onset_of_last_s,accepted,flat,at_edge,rms_percent,lag_s,reason. The times are
// the phones'; the samples fitted are the parameter's lag_s later (TrainingOptions::measure_lag).
std::string TransitionsCsv(const TrainingSummary& summary);

struct EvaluateJobOptions {
  Split split = Split::kTest;
  EvaluationOptions evaluation;
  // train_split_only is ignored: the split's items and the training split are both loaded.
  TrainingItemsOptions items;
};

// Evaluates `refset` on the manifest's items of `options.split` as `labial evaluate` does (the
// baseline fitted on the training split), writing summary.json, table.md, plots and index.html to
// `out_dir`. Throws DataError when the split has no item.
EvaluationSummary EvaluateOnManifest(const ReferenceSet& refset, const Manifest& manifest,
                                     const EvaluateJobOptions& options,
                                     const std::filesystem::path& out_dir, Progress* progress);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_CORPUS_JOBS_H_
