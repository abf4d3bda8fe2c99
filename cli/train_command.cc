// labial train MANIFEST --out speaker.h5 [--params params.h5]: the speaker's reference set from
//   the training split (training/training.h), with a progress bar and a summary.
// labial refset show speaker.h5 [--param P]: a readable summary of a reference set.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "pipeline/corpus_jobs.h"
#include "synthesis/model_selection.h"
#include "synthesis/synthesizer.h"
#include "training/reference_set.h"
#include "training/training.h"
#include "training/training_items.h"

namespace labial::cli {
namespace {

struct TrainFlags {
  std::string manifest, out, params, map, transitions;
  bool all_splits = false;
  int threads = 1;
  double max_rms_percent = SigmoidFitOptions().max_rms_percent;
  double flat_percent = SigmoidFitOptions().flat_amplitude_percent;
  std::string loss = RobustLossName(SigmoidFitOptions().loss);
  double loss_scale_percent = SigmoidFitOptions().loss_scale_percent;
  bool no_refine = false;
  bool reject_edge = false;
  bool no_lag = false;
  bool lip_contact = false;
  bool no_st_on_pr = false;
  double adopt_percent = TrainingOptions().adopt_spread_percent;
  double release_percent = TrainingOptions().release_spread_percent;
  bool no_smooth = false;
  bool recorded_params = false;
  std::string sensor_set;
  bool no_select = false;
  bool paper_only = false;
  bool adopt_given = false;
  int folds = ModelSelectionOptions().folds;
  double closed_frames_target = ModelSelectionOptions().closed_frames_target;
};

// "LA paper, PR 0.62 paper + 0.38 dominance, ..." (or the paper's model everywhere when no choice
// was made).
std::string AutoDescription(const ReferenceSet& set) {
  if (!set.choice.decided) return "the paper's model for every parameter (no choice made)";
  return set.choice.mix.Describe();
}

// The set's three models, the choice of auto and the closure (`refset show`).
void ShowModels(const ReferenceSet& set) {
  std::printf("\nmodels:   paper (%zu sigmoids)", set.sigmoids.size());
  if (set.dominance.fitted) {
    std::printf(", dominance (%zu phonemes on LA)", set.dominance.phonemes[0].size());
  }
  if (set.window.fitted) {
    std::printf(", window (%zu features per frame, step %.0f ms)", set.window.features.size(),
                1000.0 * set.window.step_s);
  }
  std::printf("\n");
  std::printf(
      "lag:      LA %.0f, PR %.0f, ST %.0f, JA %.0f ms (each movement behind the phones, measured "
      "in training: the paper's model reads and places each parameter so)\n",
      1e3 * set.lag_s[0], 1e3 * set.lag_s[1], 1e3 * set.lag_s[2], 1e3 * set.lag_s[3]);
  if (set.synthesis.selected) {
    // The paper's settings training chose per parameter; where the set leaves one to synthesis
    // (NaN: a set of an older format), synthesis's default, said so.
    const SynthesisOptions defaults;
    const auto value = [](double chosen, double otherwise) {
      return std::isnan(chosen) ? fmt::format("{:g} (default)", otherwise)
                                : fmt::format("{:g}", chosen);
    };
    std::printf("paper:   ");
    for (LabialParam p : kAllLabialParams) {
      const int pi = static_cast<int>(p);
      const SynthesisSettings& st = set.synthesis;
      std::printf(" %s scale %g stiffness %s %s vowel targets junction %s blend %s relevel %s;",
                  LabialParamName(p), st.paradigmatic_scale[pi],
                  value(st.stiffness[pi], defaults.adaptation.ridge).c_str(),
                  st.context_vowel_targets[pi] == 1 ? "in-context" : "isolated",
                  value(st.junction_incoming_weight[pi], defaults.junction_incoming_weight).c_str(),
                  value(st.junction_blend[pi], defaults.junction_blend).c_str(),
                  value(st.junction_relevel[pi], defaults.junction_relevel).c_str());
    }
    std::printf("\n         %s\n", set.synthesis.method.c_str());
  }
  if (set.window.fitted) {
    std::printf("window:  ");
    for (LabialParam p : kAllLabialParams) {
      const WindowParamModel& m = set.window.params[static_cast<int>(p)];
      if (!m.fitted) continue;
      std::printf(" %s K %d L %d lambda %g;", LabialParamName(p), m.context_steps, m.output_steps,
                  m.ridge);
    }
    std::printf("\n         %s\n", set.window.method.c_str());
  }
  if (std::isfinite(set.closure.la_mm)) {
    std::printf("closure:  LA %.2f mm (median lowest LA over %zu training bilabial segments)\n",
                set.closure.la_mm, set.closure.segments);
  }
  const ContactTiming& contact = set.closure.timing;
  if (!contact.empty() && contact.onset.count("*") && contact.release.count("*")) {
    const ContactTiming::Median& on = contact.onset.at("*");
    const ContactTiming::Median& off = contact.release.at("*");
    std::printf(
        "contact:  the lips meet %+.0f ms from a bilabial's start and part %+.0f ms from its end "
        "(medians over %zu bilabials; by neighbour: %zu onset, %zu release keys); they close at "
        "up to %.0f mm/s and open at up to %.0f mm/s; synthesis holds a contact %.0f ms longer "
        "on each side (the margin)\n",
        1000.0 * on.s, 1000.0 * off.s, on.count, contact.onset.size(), contact.release.size(),
        contact.closing_mm_per_s, contact.opening_mm_per_s, 1000.0 * contact.margin_s);
  }
  std::printf("auto:     %s\n", AutoDescription(set).c_str());
  if (!set.choice.decided) return;
  std::printf("          %s\n  %-4s %9s %10s %8s %6s   %s\n", set.choice.method.c_str(), "",
              "paper", "dominance", "window", "auto",
              "(cross-validated RMSE % of range; then auto's weights of paper, dominance, window)");
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    const auto& cv = set.choice.cv_rmse_percent[pi];
    const auto& w = set.choice.mix.weight[pi];
    std::printf("  %-4s %9.2f %10.2f %8.2f %6.2f   %.2f %.2f %.2f\n", LabialParamName(p), cv[0],
                cv[1], cv[2], set.choice.auto_cv_rmse_percent[pi], w[0], w[1], w[2]);
  }
}

void AddTrainFlags(CLI::App* sub, TrainFlags* f) {
  sub->add_option("MANIFEST", f->manifest, "Corpus manifest (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", f->out, "Reference set to write (HDF5)")->required();
  sub->add_option("--params", f->params,
                  "Parameter tracks (track file from `labial params` or the main job); default: "
                  "computed from each item's track recording");
  sub->add_option("--map", f->map, "User symbol map overriding the built-in ones");
  sub->add_option("--transitions", f->transitions,
                  "Write every relevant transition (fitted or not, with the reason) to this CSV");
  sub->add_flag("--all-splits", f->all_splits, "Train on the test split too");
  sub->add_option("--threads", f->threads, "Threads for the fits (0: all cores)")
      ->capture_default_str();
  sub->add_option("--max-rms", f->max_rms_percent,
                  "Reject fits with an RMS error above this % of the parameter's range")
      ->capture_default_str();
  sub->add_option("--flat", f->flat_percent,
                  "Transitions with an amplitude under this % of range are fitted as flat")
      ->capture_default_str();
  sub->add_flag("--reject-edge", f->reject_edge,
                "Reject a fit whose movement's centre falls at its window's edge (default: fit it "
                "flat, keeping its levels and leaving its timing to the key's other fits)");
  sub->add_flag("--no-lag", f->no_lag,
                "Train the paper's model on the phones' own clock (default: each parameter read "
                "its measured lag after the phones, the lag at which the phonemes explain most of "
                "its variance)");
  sub->add_option("--loss", f->loss, "Robust loss: none, huber, cauchy, soft_l1")
      ->capture_default_str();
  sub->add_option("--loss-scale", f->loss_scale_percent,
                  "Scale of the robust loss, % of the parameter's range")
      ->capture_default_str();
  sub->add_flag("--no-refine", f->no_refine,
                "Use the phonetic prior as it is (no refinement by the speaker's data)");
  sub->add_flag("--lip-contact", f->lip_contact,
                "Fit LA as the movement that lip contact stops at the speaker's closure (virtual "
                "closures beyond contact), not as measured");
  sub->add_flag("--no-st-on-pr", f->no_st_on_pr, "Do not make ST follow PR-constraining phonemes");
  sub->add_option("--adopt", f->adopt_percent,
                  "A neutral phoneme with a centre spread at most this % of range constrains")
      ->capture_default_str();
  sub->add_option("--release", f->release_percent,
                  "A constraining phoneme with a centre spread above this % of range is released")
      ->capture_default_str();
  sub->add_flag("--no-smooth", f->no_smooth,
                "Parameters computed from recordings are not smoothed (no effect with --params)");
  sub->add_option("--sensor-set", f->sensor_set, "EMA sensor set by name (default: automatic)");
  sub->add_flag("--recorded-params", f->recorded_params,
                "Use the parameter tracks an item's .h5 track file already holds (e.g. a "
                "simulator's ground truth) instead of recomputing them from its markers");
  sub->add_flag("--no-select", f->no_select,
                "No cross-validation: train with the given adopt threshold and leave Eq. 2's "
                "weights as synthesis configures them (default: the adopt threshold and the Eq. 2 "
                "settings of each parameter, paradigmatic scale, stiffness and vowel targets, and "
                "its junction weight are chosen on held-out folds of the training sentences)");
  sub->add_option("--folds", f->folds, "Folds of the training sentences for the selection")
      ->capture_default_str();
  sub->add_option("--closed-frames-target", f->closed_frames_target,
                  "Hold each lip contact a few ms longer (a margin chosen on the held-out folds, "
                  "0 to 15 ms) until the paper's model keeps at least this share of the training "
                  "sentences' closed frames closed, with 95 % confidence over the sentences; 0: "
                  "no margin")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_flag("--paper-only", f->paper_only,
                "Fit the paper's model only (default: also Cohen & Massaro's dominance model and "
                "the sliding-window regression, and fit per parameter the weights of the three "
                "models' predictions of least cross-validated error for `--model auto`)");
}

// The fits' options (training/training.h), checked.
TrainingOptions TrainingOptionsFromFlags(const TrainFlags& f) {
  TrainingOptions options;
  options.train_split_only = !f.all_splits;
  options.num_threads = f.threads;
  options.fit.max_rms_percent = f.max_rms_percent;
  options.fit.flat_amplitude_percent = f.flat_percent;
  options.fit.edge_fits_as_flat = !f.reject_edge;
  options.measure_lag = !f.no_lag;
  if (!ParseRobustLoss(f.loss, &options.fit.loss)) {
    throw UsageError("--loss " + f.loss + ": expected none, huber, cauchy or soft_l1");
  }
  options.fit.loss_scale_percent = f.loss_scale_percent;
  options.refine_constraints = !f.no_refine;
  options.lip_contact = f.lip_contact;
  options.use_st_on_pr = !f.no_st_on_pr;
  options.adopt_spread_percent = f.adopt_percent;
  options.release_spread_percent = f.release_percent;
  if (!options.Check()) {
    throw UsageError(
        "training options out of range (--max-rms > 0, --threads >= 0, "
        "0 <= --adopt <= --release)");
  }
  return options;
}

// Where the training items' parameters come from (training/training_items.h).
TrainingItemsOptions ItemOptionsFromFlags(const TrainFlags& f) {
  TrainingItemsOptions item_options;
  item_options.params_file = f.params;
  item_options.symbol_map_file = f.map;
  item_options.train_split_only = !f.all_splits;
  item_options.item_params.smooth = !f.no_smooth;
  item_options.item_params.ema_sensor_set = f.sensor_set;
  item_options.use_recorded_params = f.recorded_params;
  return item_options;
}

// The one place where train's flags become the job's options.
pipeline::TrainJobOptions JobOptionsFromFlags(const TrainFlags& f) {
  pipeline::TrainJobOptions job;
  job.training = TrainingOptionsFromFlags(f);
  job.items = ItemOptionsFromFlags(f);
  job.select_model = !f.no_select;
  job.selection.folds = f.folds;
  job.selection.closed_frames_target = f.closed_frames_target;
  // An adopt threshold given on the command line is kept; the selection still weighs Eq. 2.
  if (f.adopt_given) job.selection.adopt_spread_percent.clear();
  job.selection.other_models = !f.paper_only;
  if (!job.selection.Check()) throw UsageError("--folds: at least 2");
  job.transitions_csv = f.transitions;
  return job;
}

void PrintTrainResult(const TrainFlags& f, const pipeline::TrainJobOptions& job,
                      const pipeline::TrainJobResult& result) {
  const ReferenceSet& set = result.set;
  const TrainingSummary& summary = result.training;
  if (job.select_model && !result.selected) {
    std::printf(
        "No model selection: fewer training sentences than the %d folds; the adopt threshold "
        "and Eq. 2 weights stay as given\n",
        f.folds);
  }
  if (result.selected) std::printf("%s", result.selection.BriefReport().c_str());
  std::printf("%s", summary.BriefReport().c_str());
  std::printf("Wrote %s: %zu reference sigmoids, %zu phoneme statistics, %zu vowels\n",
              f.out.c_str(), set.sigmoids.size(), set.phoneme_stats.size(), set.vowels.size());
  std::printf("Models: paper%s%s; auto: %s\n", set.dominance.fitted ? ", dominance" : "",
              set.window.fitted ? ", window" : "", AutoDescription(set).c_str());
  if (!f.transitions.empty()) {
    std::printf("Wrote %s (%zu transitions)\n", f.transitions.c_str(), summary.transitions.size());
  }
}

void RunTrain(const TrainFlags& f) {
  const pipeline::TrainJobOptions job = JobOptionsFromFlags(f);
  const Manifest manifest = LoadManifest(f.manifest);
  std::unique_ptr<Progress> bar = MakeProgressBar();
  // Cross-validation needs a training sentence per fold at least: a smaller corpus is trained
  // as it is (and says so).
  const pipeline::TrainJobResult result =
      pipeline::TrainOnManifest(manifest, job, f.out, bar.get());
  PrintTrainResult(f, job, result);
}

void SetupTrain(CLI::App& app) {
  auto f = std::make_shared<TrainFlags>();
  CLI::App* sub = app.add_subcommand(
      "train",
      "Train the speaker's reference set (reference sigmoids, phoneme statistics, isolated-vowel "
      "references, constraint table) from the manifest's training split");
  AddTrainFlags(sub, f.get());
  DeferOn(sub, [f, sub] {
    f->adopt_given = sub->count("--adopt") > 0;
    RunTrain(*f);
  });
}

struct RefsetShowFlags {
  std::string file;
  std::string param;
};

void ShowRefset(const RefsetShowFlags& f) {
  const ReferenceSet set = ReadReferenceSet(f.file);
  const ReferenceSetMetadata& m = set.metadata;
  std::printf("reference set: %s (format %d)\n", f.file.c_str(), m.format_version);
  std::printf("speaker:  %s, language %s\n", m.speaker.c_str(), m.language.c_str());
  std::printf("trained:  %s by labial %s\n", m.created_utc.c_str(), m.tool_version.c_str());
  std::printf("manifest: sha256 %s\n", m.manifest_sha256.empty() ? "-" : m.manifest_sha256.c_str());
  std::printf("options: ");
  for (const auto& [k, v] : m.training_options) std::printf(" %s=%s", k.c_str(), v.c_str());
  std::printf("\n\n%-4s %-10s %9s %9s %5s  %s\n", "", "range mm", "sigmoids", "median %", "max %",
              "constrained by");
  for (LabialParam p : kAllLabialParams) {
    const ParamRange& r = set.ranges[static_cast<int>(p)];
    const auto sig = set.SigmoidsOf(p);
    std::vector<double> err;
    for (const ReferenceSigmoid* s : sig) err.push_back(s->rms_percent);
    std::sort(err.begin(), err.end());
    std::string constrained;
    std::vector<std::string> list;
    for (const ConstraintEntry& e : set.constraints.entries) {
      if (e.param == p && set.constraints.Constrains(e.phoneme, p)) list.push_back(e.phoneme);
    }
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    for (const std::string& s : list) constrained += " " + s;
    if (!r.available) {
      std::printf("%-4s %-10s\n", LabialParamName(p), "n/a");
      continue;
    }
    std::printf("%-4s %4.1f..%-4.1f %9zu %9.2f %5.2f %s\n", LabialParamName(p), r.min_mm, r.max_mm,
                sig.size(), err.empty() ? NAN : err[err.size() / 2], err.empty() ? NAN : err.back(),
                constrained.c_str());
  }
  const StOnPrDependency& d = set.constraints.st_on_pr;
  std::printf("ST on PR: %s (slope %.3f mm/mm, r %.3f, %zu samples)\n",
              d.used ? "used" : "not used", d.slope, d.correlation, d.num_samples);
  std::printf("\nisolated vowels (mm at the centre):\n  %-4s %7s %7s %7s %7s %3s\n", "", "LA", "PR",
              "ST", "JA", "n");
  for (const auto& [name, v] : set.vowels) {
    std::printf("  %-4s %7.2f %7.2f %7.2f %7.2f %3zu\n", name.c_str(), v.mean_mm[0], v.mean_mm[1],
                v.mean_mm[2], v.mean_mm[3], v.count);
  }
  std::printf("\nphoneme statistics: %zu (phoneme, parameter) rows\n", set.phoneme_stats.size());
  ShowModels(set);
  if (!f.param.empty()) {
    LabialParam p;
    if (!ParseLabialParam(f.param, &p))
      throw UsageError("--param " + f.param + ": LA, PR, ST or JA");
    std::printf("\n%s sigmoids: %-16s %7s %7s %7s %6s %8s %6s %3s\n", LabialParamName(p), "key",
                "Vi", "Vf", "c 1/s", "t0 frac", "t0 off s", "rms %", "n");
    for (const ReferenceSigmoid* s : set.SigmoidsOf(p)) {
      std::printf("  %-26s %7.2f %7.2f %7.1f %6.2f %8.4f %6.2f %3zu\n",
                  s->key.PhonemeString().c_str(), s->vi, s->vf, s->c, s->t0.t0_fraction,
                  s->t0.t0_offset_s, s->rms_percent, s->num_recordings());
    }
  }
}

void SetupRefset(CLI::App& app) {
  CLI::App* refset = app.add_subcommand("refset", "Inspect a speaker's reference set");
  refset->require_subcommand(1);
  auto f = std::make_shared<RefsetShowFlags>();
  CLI::App* show = refset->add_subcommand("show", "Print a readable summary of a reference set");
  show->add_option("FILE", f->file, "Reference set (HDF5, from `labial train`)")
      ->required()
      ->check(CLI::ExistingFile);
  show->add_option("--param", f->param, "Also list every sigmoid of this parameter (LA PR ST JA)");
  DeferOn(show, [f] { ShowRefset(*f); });
}

}  // namespace

LABIAL_REGISTER_COMMAND(50, SetupTrain);
LABIAL_REGISTER_COMMAND(51, SetupRefset);

}  // namespace labial::cli
