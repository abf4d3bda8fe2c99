#include "pipeline/corpus_jobs.h"

#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/phonetics/inventory.h"

namespace labial::pipeline {
namespace {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string TransitionsCsv(const TrainingSummary& summary) {
  std::string out =
      "item,param,key,window_begin_s,window_end_s,end_of_first_s,onset_of_last_s,accepted,flat,"
      "at_edge,rms_percent,lag_s,reason\n";
  for (const TransitionRecord& r : summary.transitions) {
    out += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{},{},{},{:.4f},{:.3f},{}\n",
                       CsvField(r.item_id), LabialParamName(r.key.param),
                       CsvField(r.key.PhonemeString()), r.window_begin_s, r.window_end_s,
                       r.end_of_first_s, r.onset_of_last_s, r.accepted ? 1 : 0, r.flat ? 1 : 0,
                       r.at_edge ? 1 : 0, r.rms_percent,
                       summary.lag_s[static_cast<int>(r.key.param)], CsvField(r.reason));
  }
  return out;
}

TrainJobResult TrainOnManifest(const Manifest& manifest, const TrainJobOptions& options,
                               const std::filesystem::path& out, Progress* progress) {
  if (!options.training.Check()) {
    throw UsageError(
        "training options out of range (max_rms > 0, threads >= 0, 0 <= adopt <= release)");
  }
  if (!options.selection.Check()) throw UsageError("model selection: at least 2 folds");
  TrainingItemsOptions item_options = options.items;
  item_options.train_split_only = options.training.train_split_only;
  const Inventory inventory = Inventory::Load(manifest.speaker.language);
  const std::vector<TrainingItem> items =
      LoadTrainingItems(manifest, inventory, item_options, progress);
  TrainJobResult result;
  if (options.select_model) {
    result.selected = TrainSelectingModelWhenPossible(
        items, inventory, options.training, SynthesisOptions(), options.selection,
        MetadataFor(manifest), progress, &result.set, &result.training, &result.selection);
  } else {
    result.set = TrainReferenceSet(items, inventory, options.training, MetadataFor(manifest),
                                   progress, &result.training);
    FitOtherModels(items, inventory, options.training, options.selection, &result.set);
  }
  WriteReferenceSet(out, result.set);
  if (!options.transitions_csv.empty()) {
    WriteFileAtomically(options.transitions_csv, TransitionsCsv(result.training));
  }
  return result;
}

EvaluationSummary EvaluateOnManifest(const ReferenceSet& refset, const Manifest& manifest,
                                     const EvaluateJobOptions& options,
                                     const std::filesystem::path& out_dir, Progress* progress) {
  if (!options.evaluation.Check()) {
    throw UsageError(
        "evaluation options out of range (tolerance > 0, baseline frames >= 1, baseline "
        "iterations >= 1, resistance spread >= 0)");
  }
  const Inventory inventory = Inventory::Load(manifest.speaker.language);
  TrainingItemsOptions item_options = options.items;
  item_options.train_split_only = false;
  // The items evaluated and the training split (the baseline's training data, and the speaker's
  // rest posture at pauses when the reference set has no pause statistics).
  Manifest used = manifest;
  used.items.clear();
  for (const ManifestItem& item : manifest.items) {
    if (item.split == options.split || item.split == Split::kTrain) used.items.push_back(item);
  }
  std::vector<TrainingItem> train, test;
  for (TrainingItem& item : LoadTrainingItems(used, inventory, item_options, progress)) {
    if (item.split == Split::kTrain) train.push_back(item);
    if (item.split == options.split) test.push_back(std::move(item));
  }
  if (test.empty()) {
    throw DataError(manifest.path, "items",
                    fmt::format("no item of split {} to evaluate on", SplitName(options.split)));
  }
  return Evaluate(refset, inventory, train, test, options.evaluation, out_dir, progress);
}

}  // namespace labial::pipeline
