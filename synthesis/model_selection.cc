#include "synthesis/model_selection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"
#include "core/numerics/simplex_least_squares.h"
#include "core/parallel.h"
#include "synthesis/model_choice.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Pooled squared error per parameter, mm^2, and frames.
struct Pool {
  std::array<double, kNumLabialParams> sse{};
  std::array<std::size_t, kNumLabialParams> n{};
};

void AddTracks(const ParamTracks& predicted, const ParamTracks& measured, Pool* pool) {
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!measured.available[p] || !predicted.available[p]) continue;
    for (Eigen::Index f = 0; f < measured.values.rows(); ++f) {
      const double m = measured.values(f, p), y = predicted.values(f, p);
      if (!std::isfinite(m) || !std::isfinite(y)) continue;
      pool->sse[p] += (y - m) * (y - m);
      ++pool->n[p];
    }
  }
}

// The held-out items synthesised under one setting's options, their squared errors into
// pools[k] for junctions[k] (Synthesizer::SynthesizeJunctionVariants), or into pools[0] without
// `junctions`. One synthesizer serves every item of the same rate.
void ScoreHeldOut(const ReferenceSet& set, const Inventory& inventory, SynthesisOptions so,
                  const std::vector<const TrainingItem*>& held_out,
                  const std::vector<JunctionShape>* junctions, Pool* pools) {
  std::unique_ptr<Synthesizer> synthesizer;
  for (const TrainingItem* item : held_out) {
    const ParamTracks& measured = item->params;
    if (measured.num_frames() == 0 || item->phones.num_phonemes() == 0) continue;
    if (synthesizer == nullptr || so.rate_hz != measured.rate_hz) {
      so.rate_hz = measured.rate_hz;
      synthesizer = std::make_unique<Synthesizer>(set, inventory, so);
    }
    if (junctions == nullptr) {
      AddTracks(synthesizer->SynthesizeOnGrid(item->phones, measured.start_s, measured.num_frames())
                    .tracks,
                measured, &pools[0]);
      continue;
    }
    const std::vector<ParamTracks> variants = synthesizer->SynthesizeJunctionVariants(
        item->phones, measured.start_s, measured.num_frames(), *junctions);
    for (std::size_t k = 0; k < junctions->size(); ++k) AddTracks(variants[k], measured, &pools[k]);
  }
}

}  // namespace

bool ModelSelectionOptions::Check() const {
  if (folds < 2 || threads < 0 || !(closure_tolerance_mm > 0.0)) return false;
  if (!(closed_frames_target >= 0.0 && closed_frames_target <= 1.0)) return false;
  if (!(closed_frames_z >= 0.0) || !std::isfinite(closed_frames_z)) return false;
  if (!(max_contact_margin_s >= 0.0 && max_contact_margin_s <= 0.1) ||
      !(contact_margin_step_s > 0.0 && contact_margin_step_s <= 0.1)) {
    return false;
  }
  if (other_models && (!dominance.Check() || !window.Check())) return false;
  for (const std::vector<double>* v : {&adopt_spread_percent, &paradigmatic_scale, &stiffness}) {
    for (double a : *v) {
      if (!(a >= 0.0) || !std::isfinite(a)) return false;
    }
  }
  for (double w : junction_incoming_weight) {
    if (!(w >= 0.0 && w <= 1.0)) return false;
  }
  for (double b : junction_blend) {
    if (!(b >= 0.0 && b <= 2.0)) return false;
  }
  for (double r : junction_relevel) {
    if (!(r >= 0.0 && r <= 1.0)) return false;
  }
  return true;
}

std::map<std::string, std::string> ModelSelectionOptions::ToMap() const {
  const auto list = [](const auto& values) {
    std::string out;
    for (const auto v : values) out += fmt::format("{:.17g},", static_cast<double>(v));
    return out;
  };
  std::map<std::string, std::string> out = {
      {"folds", std::to_string(folds)},
      {"adopt_spread_percent", list(adopt_spread_percent)},
      {"paradigmatic_scale", list(paradigmatic_scale)},
      {"stiffness", list(stiffness)},
      {"context_vowel_targets", list(context_vowel_targets)},
      {"junction_incoming_weight", list(junction_incoming_weight)},
      {"junction_blend", list(junction_blend)},
      {"junction_relevel", list(junction_relevel)},
      {"other_models", other_models ? "1" : "0"},
      {"closure_tolerance_mm", fmt::format("{:.17g}", closure_tolerance_mm)},
      {"closed_frames_target", fmt::format("{:.17g}", closed_frames_target)},
      {"closed_frames_z", fmt::format("{:.17g}", closed_frames_z)},
      {"max_contact_margin_s", fmt::format("{:.17g}", max_contact_margin_s)},
      {"contact_margin_step_s", fmt::format("{:.17g}", contact_margin_step_s)}};
  if (!other_models) return out;
  for (const auto& [k, v] : dominance.ToMap()) out["dominance." + k] = v;
  for (const auto& [k, v] : window.ToMap()) out["window." + k] = v;
  return out;
}

std::string SelectionCandidate::Name() const {
  return fmt::format(
      "adopt {:g} %, paradigmatic scale {:g}, stiffness {:g}, {} vowel targets, junction {:g} "
      "blend {:g} relevel {:g}",
      adopt_spread_percent, paradigmatic_scale, stiffness,
      context_vowel_targets ? "in-context" : "isolated", junction_incoming_weight, junction_blend,
      junction_relevel);
}

std::string ModelSelectionSummary::BriefReport() const {
  std::string out = fmt::format(
      "Model selection: {}-fold cross-validation over {} training sentences, {} candidates, "
      "{:.1f} s\n",
      folds, held_out_items, candidates.size(), time_s);
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    if (chosen[pi] >= candidates.size()) continue;
    const SelectionCandidate& c = candidates[chosen[pi]];
    // The held-out RMSE of each adopt threshold under the chosen Eq. 2 settings.
    std::string by_adopt;
    for (const SelectionCandidate& o : candidates) {
      if (o.paradigmatic_scale == c.paradigmatic_scale && o.stiffness == c.stiffness &&
          o.context_vowel_targets == c.context_vowel_targets &&
          o.junction_incoming_weight == c.junction_incoming_weight &&
          o.junction_blend == c.junction_blend && o.junction_relevel == c.junction_relevel) {
        by_adopt += fmt::format(" {:g}:{:.2f}", o.adopt_spread_percent, o.rmse_percent[pi]);
      }
    }
    out += fmt::format(
        "  {}: {}: held-out RMSE {:.2f} % (without amplitude adaptation {:.2f} %; by adopt:{})\n",
        LabialParamName(p), c.Name(), c.rmse_percent[pi], no_adaptation_rmse_percent[pi], by_adopt);
  }
  if (!closed_frames_held.empty()) {
    std::string by_margin;
    for (std::size_t c = 0; c < closed_frames_held.size(); ++c) {
      by_margin += fmt::format(" {:g}:{:.1f}/{:.1f}", 1000.0 * contact_margin_candidates_s[c],
                               100.0 * closed_frames_held[c], 100.0 * closed_frames_lower_bound[c]);
    }
    out += fmt::format(
        "  contact margin {:g} ms (the paper's model's held-out closed frames held, % / its "
        "lower confidence bound, by margin in ms:{})\n",
        1000.0 * contact_margin_s, by_margin);
  }
  if (choice.decided) {
    out += "  auto, held-out RMSE % (paper / dominance / window -> auto):";
    for (LabialParam p : kAllLabialParams) {
      const int pi = static_cast<int>(p);
      const auto& cv = choice.cv_rmse_percent[pi];
      out += fmt::format(" {} {} ({:.2f} / {:.2f} / {:.2f} -> {:.2f});", LabialParamName(p),
                         choice.mix.Describe(pi), cv[0], cv[1], cv[2],
                         choice.auto_cv_rmse_percent[pi]);
    }
    out += "\n";
  }
  return out;
}

namespace {

// The training items of `all` (the train split when training.train_split_only).
std::vector<const TrainingItem*> TrainingItemsOf(const std::vector<TrainingItem>& all,
                                                 const TrainingOptions& training) {
  std::vector<const TrainingItem*> items;
  for (const TrainingItem& item : all) {
    if (training.train_split_only && item.split != Split::kTrain) continue;
    items.push_back(&item);
  }
  return items;
}

std::vector<TrainingItem> Copies(const std::vector<const TrainingItem*>& items) {
  std::vector<TrainingItem> out;
  out.reserve(items.size());
  for (const TrainingItem* item : items) out.push_back(*item);
  return out;
}

}  // namespace

void FitOtherModels(const std::vector<TrainingItem>& all_items, const Inventory& inventory,
                    const TrainingOptions& training, const ModelSelectionOptions& options,
                    ReferenceSet* set) {
  const std::vector<const TrainingItem*> items = TrainingItemsOf(all_items, training);
  set->choice = ModelChoice();
  set->choice.method = "no cross-validation: auto is the paper's model";
  if (!options.other_models) return;
  set->dominance =
      CohenMassaroModel::Fit(Copies(items), *set, inventory, options.dominance).ToData();
  WindowModelOptions window = options.window;
  window.threads = options.threads;
  set->window = FitWindowModel(items, std::vector<int>(items.size(), -1), 0, inventory, window);
}

std::size_t NumSelectionSentences(const std::vector<TrainingItem>& items,
                                  const TrainingOptions& training) {
  std::size_t n = 0;
  for (const TrainingItem& item : items) {
    if (training.train_split_only && item.split != Split::kTrain) continue;
    if (item.category == ItemCategory::kSentence && item.phones.num_phonemes() > 0 &&
        item.params.num_frames() > 0) {
      ++n;
    }
  }
  return n;
}

namespace {

// The training items, and among them the sentences dealt into folds.
struct Folds {
  std::vector<const TrainingItem*> items;
  // Per item: the fold in which it is held out, -1 for items never held out (logatoms, isolated
  // vowels, sentences without phonemes or frames).
  std::vector<int> fold_of;
  std::size_t sentences = 0;
};

// The training sentences sorted by id and dealt round-robin into `folds` folds. Throws DataError
// when there are fewer sentences than folds (nothing to hold out in some fold).
Folds DealFolds(const std::vector<TrainingItem>& all_items, const TrainingOptions& training,
                int folds) {
  Folds out;
  out.items = TrainingItemsOf(all_items, training);
  const std::vector<const TrainingItem*>& items = out.items;
  std::vector<std::size_t> sentences;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (items[k]->category == ItemCategory::kSentence && items[k]->phones.num_phonemes() > 0 &&
        items[k]->params.num_frames() > 0) {
      sentences.push_back(k);
    }
  }
  if (sentences.size() < static_cast<std::size_t>(folds)) {
    throw DataError(fmt::format(
        "model selection: {} training sentences for {} folds (need at least one per fold)",
        sentences.size(), folds));
  }
  std::sort(sentences.begin(), sentences.end(),
            [&](std::size_t a, std::size_t b) { return items[a]->id < items[b]->id; });
  out.fold_of.assign(items.size(), -1);
  for (std::size_t s = 0; s < sentences.size(); ++s) {
    out.fold_of[sentences[s]] = static_cast<int>(s % static_cast<std::size_t>(folds));
  }
  out.sentences = sentences.size();
  return out;
}

// The denominators of the held-out RMSE: each parameter's range over the training items (as
// training's ranges), NaN for a parameter without range.
std::array<double, kNumLabialParams> ParamSpans(const std::vector<const TrainingItem*>& items) {
  std::array<double, kNumLabialParams> span{};
  for (int p = 0; p < kNumLabialParams; ++p) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const TrainingItem* item : items) {
      if (!item->params.available[p]) continue;
      for (Eigen::Index f = 0; f < item->params.values.rows(); ++f) {
        const double v = item->params.values(f, p);
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      }
    }
    span[p] = hi > lo ? hi - lo : kNaN;
  }
  return span;
}

// One Eq. 2 setting tried on every fold's reference sets.
struct Setting {
  double scale, stiffness;
  bool context;
  JunctionShape junction;
};

// The candidates: every adopt threshold (training) under every Eq. 2 setting (synthesis).
struct CandidateGrid {
  std::vector<double> adopts;
  // Every combination of scale, stiffness, vowel targets and junction; index settings.size()
  // stands for the ablation (no amplitude adaptation).
  std::vector<Setting> settings;
  // Every combination of junction weight, width and re-levelling, innermost in `settings` (each run
  // of junctions.size() settings differs in its junction only).
  std::vector<JunctionShape> junctions;
  // The release threshold of every training: at least the largest adopt candidate.
  double release = 0.0;
  std::size_t num_settings() const { return settings.size(); }
};

// The grid of the options; an empty candidate list stands for the training's or synthesis's own
// setting.
CandidateGrid MakeCandidateGrid(const ModelSelectionOptions& options,
                                const TrainingOptions& training,
                                const SynthesisOptions& synthesis) {
  CandidateGrid grid;
  grid.adopts = options.adopt_spread_percent;
  if (grid.adopts.empty()) grid.adopts.push_back(training.adopt_spread_percent);
  std::vector<double> scales = options.paradigmatic_scale;
  if (scales.empty()) scales.push_back(1.0);
  std::vector<double> stiffnesses = options.stiffness;
  if (stiffnesses.empty()) stiffnesses.push_back(synthesis.adaptation.ridge);
  std::vector<bool> contexts = options.context_vowel_targets;
  if (contexts.empty()) contexts.push_back(synthesis.vowel_targets_from_context);
  std::vector<double> weights = options.junction_incoming_weight;
  if (weights.empty()) weights.push_back(synthesis.junction_incoming_weight);
  std::vector<double> blends = options.junction_blend;
  if (blends.empty()) blends.push_back(synthesis.junction_blend);
  std::vector<double> relevels = options.junction_relevel;
  if (relevels.empty()) relevels.push_back(synthesis.junction_relevel);
  for (double r : relevels) {
    for (double b : blends) {
      for (double w : weights) grid.junctions.push_back({w, b, r});
    }
  }
  for (double sc : scales) {
    for (double st : stiffnesses) {
      for (bool cx : contexts) {
        for (const JunctionShape& j : grid.junctions) grid.settings.push_back({sc, st, cx, j});
      }
    }
  }
  grid.release = std::max(training.release_spread_percent,
                          *std::max_element(grid.adopts.begin(), grid.adopts.end()));
  return grid;
}

// The synthesis options of setting s of the grid (s == num_settings(): the ablation), with the
// reference set's own settings ignored: the candidate is what is tried.
SynthesisOptions SettingOptions(const SynthesisOptions& synthesis, const CandidateGrid& grid,
                                std::size_t s) {
  SynthesisOptions so = synthesis;
  so.use_reference_set_settings = false;
  if (s == grid.num_settings()) {
    so.amplitude_adaptation = false;
    return so;
  }
  const Setting& st = grid.settings[s];
  so.vowel_weights.a2 *= st.scale;
  so.vowel_weights.a3 *= st.scale;
  so.consonant_weights.a2 *= st.scale;
  so.consonant_weights.a3 *= st.scale;
  for (auto& [symbol, w] : so.phoneme_weights) w.a2 *= st.scale, w.a3 *= st.scale;
  so.adaptation.ridge = st.stiffness;
  so.vowel_targets_from_context = st.context;
  so.junction_incoming_weight = st.junction.incoming_weight;
  so.junction_blend = st.junction.blend;
  so.junction_relevel = st.junction.relevel;
  return so;
}

void AddPool(const Pool& from, Pool* to) {
  for (int p = 0; p < kNumLabialParams; ++p) {
    to->sse[p] += from.sse[p];
    to->n[p] += from.n[p];
  }
}

// Held-out RMSE as % of the parameter's span; NaN without frames or span.
double RmsePercent(const Pool& pool, int p, const std::array<double, kNumLabialParams>& span) {
  return pool.n[p] > 0 && std::isfinite(span[p])
             ? 100.0 * std::sqrt(pool.sse[p] / static_cast<double>(pool.n[p])) / span[p]
             : kNaN;
}

// What every step of the selection reads.
struct SelectionContext {
  const Inventory& inventory;
  const TrainingOptions& training;
  const SynthesisOptions& synthesis;
  const ModelSelectionOptions& options;
  const ReferenceSetMetadata& metadata;
  Folds folds;
  std::array<double, kNumLabialParams> span;
  CandidateGrid grid;
  std::size_t num_folds() const { return static_cast<std::size_t>(options.folds); }
};

// Per item of the folds (Folds::items), a model's held-out predictions on the item's own grid
// (empty for an item never held out): what auto's weights are fitted to.
using HeldOutTracks = std::vector<ParamTracks>;

// The pooled held-out errors over every fold.
struct CrossValidation {
  // pools[a][s]: adopt candidate a under setting s (s == num_settings(): the ablation).
  std::vector<std::vector<Pool>> pools;
  // The dominance model's, fitted on each fold's training items (with other_models), and its
  // held-out predictions (LA not stopped at lip contact).
  Pool dominance;
  HeldOutTracks dominance_held_out;
  // sets[a][fold]: the reference set trained without the fold under adopt candidate a.
  std::vector<std::vector<ReferenceSet>> sets;
};

// One job's output: its errors under every setting and its reference set, and the fold's
// dominance errors and predictions (only in the fold's first-adopt job).
struct FoldJobResult {
  std::vector<Pool> pools;
  ReferenceSet set;
  Pool dominance;
  std::vector<std::pair<std::size_t, ParamTracks>> dominance_held_out;  // (item, prediction)
};

// Job `job` of the cross-validation, fold job % folds under adopt candidate job / folds: trains on
// the other folds' items (every item of the fold's complement, whatever its split), synthesises
// the fold's sentences on their measured grids under every setting; in the fold's first-adopt job
// also fits and predicts the dominance model. `cache` is the fold's sigmoid fits.
FoldJobResult RunFoldJob(const SelectionContext& cx, std::size_t job, SigmoidFitCache* cache) {
  const int fold = static_cast<int>(job % cx.num_folds());
  const std::size_t a = job / cx.num_folds();
  const std::vector<const TrainingItem*>& items = cx.folds.items;
  std::vector<TrainingItem> train;
  std::vector<const TrainingItem*> held_out;
  std::vector<std::size_t> held_out_index;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (cx.folds.fold_of[k] == fold) {
      held_out.push_back(items[k]);
      held_out_index.push_back(k);
    } else {
      train.push_back(*items[k]);
    }
  }
  TrainingOptions o = cx.training;
  o.train_split_only = false;  // the fold's items, whatever their split
  o.release_spread_percent = cx.grid.release;
  o.adopt_spread_percent = cx.grid.adopts[a];
  o.param_adopt_spread_percent.fill(kNaN);
  // The fold's set measures its closure from its own training items (TrainReferenceSet), so that
  // the held-out synthesis stops at lip contact as the final set's will.
  ReferenceSet set =
      TrainReferenceSet(train, cx.inventory, o, cx.metadata, nullptr, nullptr, cache);
  FoldJobResult result;
  result.pools.resize(cx.grid.num_settings() + 1);
  // The settings that differ in their junction only (consecutive in the grid) from one synthesis
  // each (Synthesizer::SynthesizeJunctionVariants); then the ablation.
  const std::size_t num_junctions = cx.grid.junctions.size();
  for (std::size_t s = 0; s < cx.grid.num_settings(); s += num_junctions) {
    ScoreHeldOut(set, cx.inventory, SettingOptions(cx.synthesis, cx.grid, s), held_out,
                 &cx.grid.junctions, &result.pools[s]);
  }
  ScoreHeldOut(set, cx.inventory, SettingOptions(cx.synthesis, cx.grid, cx.grid.num_settings()),
               held_out, nullptr, &result.pools[cx.grid.num_settings()]);
  if (cx.options.other_models && a == 0) {
    CohenMassaroOptions co = cx.options.dominance;
    const CohenMassaroModel dominance = CohenMassaroModel::Fit(train, set, cx.inventory, co);
    for (std::size_t i = 0; i < held_out.size(); ++i) {
      const ParamTracks& m = held_out[i]->params;
      ParamTracks predicted =
          dominance.Predict(held_out[i]->phones, m.start_s, m.num_frames(), m.rate_hz);
      // Its virtual LA for auto's weights, its LA at contact for its own error.
      result.dominance_held_out.emplace_back(held_out_index[i], predicted);
      ApplyLipContact(set.closure, held_out[i]->phones, cx.inventory, &predicted);
      AddTracks(predicted, m, &result.dominance);
    }
  }
  result.set = std::move(set);
  return result;
}

// One job per (fold, adopt candidate), in parallel, each into its own result; summed in job order
// afterwards, so that the figures do not depend on the number of threads. Jobs are numbered
// adopt-major, so that the threads start on different folds; a fold's trainings under the adopt
// candidates share most transitions, fitted once in the fold's cache. A failure is rethrown as
// ParallelFor does (core/parallel.h): the lowest failed job's.
CrossValidation CrossValidate(const SelectionContext& cx, Progress* progress) {
  const std::size_t num_jobs = cx.grid.adopts.size() * cx.num_folds();
  ReportStart(progress, "cross-validation", num_jobs);
  std::vector<FoldJobResult> results(num_jobs);
  std::vector<SigmoidFitCache> fit_caches(cx.num_folds());
  std::mutex progress_mutex;
  ParallelFor(num_jobs, cx.options.threads, [&](std::size_t job) {
    results[job] = RunFoldJob(cx, job, &fit_caches[job % cx.num_folds()]);
    const std::lock_guard<std::mutex> lock(progress_mutex);
    ReportAdvance(progress);
  });
  CrossValidation cv;
  cv.pools.assign(cx.grid.adopts.size(), std::vector<Pool>(cx.grid.num_settings() + 1));
  for (std::size_t job = 0; job < num_jobs; ++job) {
    const std::size_t a = job / cx.num_folds();
    for (std::size_t s = 0; s <= cx.grid.num_settings(); ++s) {
      AddPool(results[job].pools[s], &cv.pools[a][s]);
    }
  }
  // The dominance errors in fold order (the fold's first-adopt job holds them).
  cv.dominance_held_out.assign(cx.folds.items.size(), ParamTracks{});
  for (std::size_t fold = 0; fold < cx.num_folds(); ++fold) {
    AddPool(results[fold].dominance, &cv.dominance);
    for (auto& [k, tracks] : results[fold].dominance_held_out) {
      cv.dominance_held_out[k] = std::move(tracks);
    }
  }
  cv.sets.assign(cx.grid.adopts.size(), std::vector<ReferenceSet>(cx.num_folds()));
  for (std::size_t job = 0; job < num_jobs; ++job) {
    cv.sets[job / cx.num_folds()][job % cx.num_folds()] = std::move(results[job].set);
  }
  ReportFinish(progress);
  return cv;
}

// The paper's held-out predictions at each parameter's chosen candidate (summary.chosen), LA not
// stopped at lip contact: every fold's sentences synthesised again with the fold's set of the
// chosen adopt threshold under the chosen setting (the synthesis the candidate's held-out error
// was measured on, stopped there), once per distinct (adopt, setting) pair, the folds in
// parallel.
HeldOutTracks PaperHeldOut(const SelectionContext& cx, const CrossValidation& cv,
                           const ModelSelectionSummary& summary) {
  const std::size_t num_settings = cx.grid.num_settings();
  const std::vector<const TrainingItem*>& items = cx.folds.items;
  const std::set<std::size_t> candidates(summary.chosen.begin(), summary.chosen.end());
  HeldOutTracks out(items.size());
  ParallelFor(cx.num_folds(), cx.options.threads, [&](std::size_t fold) {
    for (const std::size_t candidate : candidates) {
      const std::size_t a = candidate / num_settings, s = candidate % num_settings;
      SynthesisOptions so = SettingOptions(cx.synthesis, cx.grid, s);
      so.stop_at_lip_contact = false;
      for (std::size_t k = 0; k < items.size(); ++k) {
        if (cx.folds.fold_of[k] != static_cast<int>(fold)) continue;
        const TrainingItem& item = *items[k];
        const ParamTracks& m = item.params;
        if (m.num_frames() == 0 || item.phones.num_phonemes() == 0) continue;
        so.rate_hz = m.rate_hz;
        const ParamTracks predicted = Synthesizer(cv.sets[a][fold], cx.inventory, so)
                                          .SynthesizeOnGrid(item.phones, m.start_s, m.num_frames())
                                          .tracks;
        ParamTracks& tr = out[k];
        if (tr.values.size() == 0) {
          tr.rate_hz = predicted.rate_hz;
          tr.start_s = predicted.start_s;
          tr.values = Eigen::MatrixXd::Constant(predicted.values.rows(), kNumLabialParams, kNaN);
        }
        // Every parameter chosen at this candidate takes this synthesis's column.
        for (int q = 0; q < kNumLabialParams; ++q) {
          if (summary.chosen[q] != candidate) continue;
          tr.values.col(q) = predicted.values.col(q);
          tr.available[q] = predicted.available[q];
        }
      }
    }
  });
  return out;
}

// The summary's candidates (adopt-major, then the settings in grid order) with their held-out
// RMSE, and the best ablation figure of each parameter over the adopt candidates.
ModelSelectionSummary SummariseCandidates(const SelectionContext& cx, const CrossValidation& cv) {
  ModelSelectionSummary summary;
  summary.folds = cx.options.folds;
  summary.held_out_items = cx.folds.sentences;
  summary.no_adaptation_rmse_percent.fill(kNaN);
  const std::size_t num_settings = cx.grid.num_settings();
  for (std::size_t a = 0; a < cx.grid.adopts.size(); ++a) {
    for (std::size_t s = 0; s < num_settings; ++s) {
      SelectionCandidate c;
      c.adopt_spread_percent = cx.grid.adopts[a];
      c.paradigmatic_scale = cx.grid.settings[s].scale;
      c.stiffness = cx.grid.settings[s].stiffness;
      c.context_vowel_targets = cx.grid.settings[s].context;
      c.junction_incoming_weight = cx.grid.settings[s].junction.incoming_weight;
      c.junction_blend = cx.grid.settings[s].junction.blend;
      c.junction_relevel = cx.grid.settings[s].junction.relevel;
      for (int p = 0; p < kNumLabialParams; ++p) {
        c.rmse_percent[p] = RmsePercent(cv.pools[a][s], p, cx.span);
      }
      summary.candidates.push_back(c);
    }
    for (int p = 0; p < kNumLabialParams; ++p) {
      const double r = RmsePercent(cv.pools[a][num_settings], p, cx.span);
      if (std::isnan(summary.no_adaptation_rmse_percent[p]) ||
          r < summary.no_adaptation_rmse_percent[p]) {
        summary.no_adaptation_rmse_percent[p] = r;
      }
    }
  }
  return summary;
}

// The final training's options and the synthesis settings it carries.
struct FinalChoice {
  TrainingOptions training;
  SynthesisSettings synthesis;
};

// Per parameter, the candidate of least held-out RMSE (ties go to the earlier candidate, the given
// order), into summary->chosen and the final choice.
FinalChoice ChooseCandidates(const SelectionContext& cx, ModelSelectionSummary* summary) {
  FinalChoice out;
  out.training = cx.training;
  out.training.release_spread_percent = cx.grid.release;
  out.synthesis.selected = true;
  out.synthesis.method = fmt::format(
      "{}-fold cross-validation over the {} training sentences (adopt threshold, Eq. 2 "
      "paradigmatic scale, stiffness, vowel targets, junction weight, width and re-levelling "
      "per parameter)",
      cx.options.folds, cx.folds.sentences);
  for (int p = 0; p < kNumLabialParams; ++p) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < summary->candidates.size(); ++k) {
      const double r = summary->candidates[k].rmse_percent[p];
      const double b = summary->candidates[best].rmse_percent[p];
      if (std::isfinite(r) && (!std::isfinite(b) || r < b - 1e-12)) best = k;
    }
    const SelectionCandidate& c = summary->candidates[best];
    summary->chosen[p] = best;
    out.training.param_adopt_spread_percent[p] = c.adopt_spread_percent;
    out.synthesis.paradigmatic_scale[p] = c.paradigmatic_scale;
    out.synthesis.stiffness[p] = c.stiffness;
    out.synthesis.context_vowel_targets[p] = c.context_vowel_targets ? 1 : 0;
    out.synthesis.junction_incoming_weight[p] = c.junction_incoming_weight;
    out.synthesis.junction_blend[p] = c.junction_blend;
    out.synthesis.junction_relevel[p] = c.junction_relevel;
  }
  return out;
}

// The final dominance fit (on every training item, with the final set's statistics) and the
// window model (its own cross-validation on the same folds, its held-out LA stopped at each
// fold's closure, into summary->window; its held-out predictions into *window_held_out):
// independent, so side by side when the options allow two threads, one after the other with
// --threads 1.
void FitFinalOtherModels(const SelectionContext& cx, const CrossValidation& cv, Progress* progress,
                         ReferenceSet* set, ModelSelectionSummary* summary,
                         HeldOutTracks* window_held_out) {
  ReportStart(progress, "other models", 1);
  DominanceModelData dominance_data;
  WindowModelData window_data;
  WindowModelOptions window = cx.options.window;
  window.threads = cx.options.threads;
  ParallelFor(2, cx.options.threads, [&](std::size_t job) {
    if (job == 0) {
      dominance_data =
          CohenMassaroModel::Fit(Copies(cx.folds.items), *set, cx.inventory, cx.options.dominance)
              .ToData();
    } else {
      // Each fold's closure, from its own training items (the fold's sets'), for its held-out LA.
      std::vector<double> contact;
      for (const ReferenceSet& fold_set : cv.sets[0]) contact.push_back(fold_set.closure.la_mm);
      window_data = FitWindowModel(cx.folds.items, cx.folds.fold_of, cx.options.folds, cx.inventory,
                                   window, &summary->window, window_held_out, contact);
    }
  });
  set->dominance = std::move(dominance_data);
  set->window = std::move(window_data);
  ReportFinish(progress);
}

// One candidate's figures: the bilabials whose lowest stopped LA is within `tolerance` of contact
// (the evaluation's "bilabials within 1 mm"), and the sum over the frames of (Stop(x . w) - y)^2.
struct StackScore {
  std::size_t held = 0;
  double sse = std::numeric_limits<double>::infinity();
  // More bilabials held first (closure is salient: a blend must not open lips that one of its
  // models closes), then less error.
  bool BetterThan(const StackScore& o) const {
    return held != o.held ? held > o.held : sse < o.sse;
  }
};

// x . w, the blend before it stops at contact.
double BlendedValue(const StackFrame& f, const Eigen::VectorXd& w) {
  double v = 0.0;
  for (Eigen::Index i = 0; i < w.size(); ++i) v += w[i] * f.x[static_cast<std::size_t>(i)];
  return v;
}

// Stop(x . w), Stop(v) = ContactValue(v, contact, opening).
double StackedValue(const StackFrame& f, const Eigen::VectorXd& w) {
  const double v = BlendedValue(f, w);
  return std::isfinite(f.contact) ? ContactValue(v, f.contact, f.opening) : v;
}

StackScore ScoreStack(const std::vector<StackFrame>& frames,
                      const std::vector<StackClosure>& closures, double tolerance,
                      const Eigen::VectorXd& w) {
  StackScore score;
  score.sse = 0.0;
  for (const StackFrame& f : frames) {
    const double e = StackedValue(f, w) - f.y;
    score.sse += e * e;
  }
  for (const StackClosure& c : closures) {
    double lowest = std::numeric_limits<double>::infinity();
    for (std::size_t j = c.begin; j < c.end; ++j) {
      lowest = std::min(lowest, StackedValue(frames[j], w));
    }
    if (lowest - frames[c.begin].contact <= tolerance) ++score.held;
  }
  return score;
}

}  // namespace

Eigen::VectorXd FitStackWeights(const std::vector<StackFrame>& frames,
                                const std::vector<StackClosure>& closures, double tolerance,
                                Eigen::Index k) {
  Eigen::VectorXd best;
  StackScore best_score;
  const auto consider = [&](const Eigen::VectorXd& w) {
    const StackScore score = ScoreStack(frames, closures, tolerance, w);
    if (best.size() == 0 || score.BetterThan(best_score)) best_score = score, best = w;
  };
  for (Eigen::Index i = 0; i < k; ++i) consider(Eigen::VectorXd::Unit(k, i));
  std::vector<bool> stopped(frames.size(), false);
  bool any_contact = false;
  for (const StackFrame& f : frames) any_contact = any_contact || std::isfinite(f.contact);
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(k, k);
    Eigen::VectorXd cross = Eigen::VectorXd::Zero(k);
    Eigen::VectorXd x(k);
    std::size_t used = 0;
    for (std::size_t j = 0; j < frames.size(); ++j) {
      if (stopped[j]) continue;
      for (Eigen::Index i = 0; i < k; ++i) x[i] = frames[j].x[static_cast<std::size_t>(i)];
      gram.noalias() += x * x.transpose();
      cross += frames[j].y * x;
      ++used;
    }
    if (used == 0) break;
    const Eigen::VectorXd w = SimplexLeastSquares(gram, cross);
    consider(w);
    bool changed = false;
    for (std::size_t j = 0; j < frames.size(); ++j) {
      const StackFrame& f = frames[j];
      const double v = BlendedValue(f, w);
      const bool now = std::isfinite(f.contact) && (v <= f.contact || v >= f.contact + f.opening);
      changed = changed || now != stopped[j];
      stopped[j] = now;
    }
    if (!changed) break;
  }
  if (any_contact && k > 1) {
    // The grid: every w with entries in multiples of 1/20 summing to 1.
    constexpr int kSteps = 20;
    Eigen::VectorXd w(k);
    const std::function<void(Eigen::Index, int)> walk = [&](Eigen::Index i, int left) {
      if (i == k - 1) {
        w[i] = static_cast<double>(left) / kSteps;
        consider(w);
        return;
      }
      for (int n = 0; n <= left; ++n) {
        w[i] = static_cast<double>(n) / kSteps;
        walk(i + 1, left - n);
      }
    };
    walk(0, kSteps);
  }
  return best;
}

namespace {

// Closed frames and those held (first, second) in one item at lip contact with a margin of
// `margin_s`, per model of item.predicted.
std::vector<std::pair<double, double>> HeldCounts(const MarginItem& item,
                                                  const Inventory& inventory, double margin_s,
                                                  const ClosedFrameRule& rule) {
  constexpr int la = static_cast<int>(LabialParam::kLA);
  std::vector<std::pair<double, double>> n(item.predicted.size(), {0.0, 0.0});
  const ParamTracks& m = *item.measured;
  if (!m.available[la] || !std::isfinite(item.closure->la_mm)) return n;
  ClosureMeasure closure = *item.closure;
  closure.timing.margin_s = margin_s;
  const ContactBounds bounds(ContactHolds(closure, *item.phones, inventory));
  for (Eigen::Index f = 0; f < m.values.rows(); ++f) {
    if (!(std::abs(m.values(f, la) - closure.la_mm) <= rule.closed_mm)) continue;
    const double opening = bounds.Opening(m.time(static_cast<std::size_t>(f)));
    for (std::size_t i = 0; i < item.predicted.size(); ++i) {
      const ParamTracks& t = *item.predicted[i];
      if (!t.available[la] || f >= t.values.rows() || !std::isfinite(t.values(f, la))) continue;
      const double v = ContactValue(t.values(f, la), closure.la_mm, opening);
      n[i].first += 1.0;
      n[i].second += std::abs(v - closure.la_mm) <= rule.tolerance_mm ? 1.0 : 0.0;
    }
  }
  return n;
}

// The pooled share of held frames over items' (closed, held) counts, and that share less z
// standard errors as a ratio estimate over the items (sentences differ more between them than
// frames within one do); NaNs without a closed frame.
std::pair<double, double> ShareAndLowerBound(const std::vector<std::pair<double, double>>& counts,
                                             double z) {
  double closed = 0.0, held = 0.0, items = 0.0;
  for (const auto& [c, h] : counts) {
    closed += c;
    held += h;
    items += c > 0.0 ? 1.0 : 0.0;
  }
  if (closed == 0.0) return {kNaN, kNaN};
  const double share = held / closed;
  double spread = 0.0;
  for (const auto& [c, h] : counts) spread += (h - share * c) * (h - share * c);
  const double se = items > 1.0 ? std::sqrt(items / (items - 1.0) * spread) / closed : 0.0;
  return {share, share - z * se};
}

}  // namespace

MarginChoice ChooseContactMargin(const std::vector<MarginItem>& items, const Inventory& inventory,
                                 const std::vector<double>& candidates,
                                 const ClosedFrameRule& rule) {
  std::size_t models = 0;
  for (const MarginItem& item : items) models = std::max(models, item.predicted.size());
  MarginChoice out;
  out.held.assign(candidates.size(), kNaN);
  out.lower_bound.assign(candidates.size(), kNaN);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    std::vector<std::vector<std::pair<double, double>>> counts(models);  // per model, per item
    for (const MarginItem& item : items) {
      const std::vector<std::pair<double, double>> n =
          HeldCounts(item, inventory, candidates[c], rule);
      for (std::size_t i = 0; i < n.size(); ++i) counts[i].push_back(n[i]);
    }
    for (const std::vector<std::pair<double, double>>& per_item : counts) {
      const auto [share, lower] = ShareAndLowerBound(per_item, rule.z);
      if (!std::isnan(lower) && !(lower >= out.lower_bound[c])) {
        out.lower_bound[c] = lower;
        out.held[c] = share;
      }
    }
  }
  // A margin is bought only to reach the target: where none does, the frames lost are not a
  // contact's edges (folds too small to time the contacts, lips closed away from bilabials), and
  // a longer contact would cost error for little.
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (out.lower_bound[c] >= rule.target) {
      out.margin_s = candidates[c];
      break;
    }
  }
  return out;
}

namespace {

// Parameter p's held-out frames for auto's weights (FitStackWeights): every frame of the folds'
// sentences that the measured track and each of `models`' virtual predictions have, with the
// fold's lip contact on LA; and, on LA, the sentences' bilabials by those frames (as the
// evaluation counts them).
void StackInputs(const SelectionContext& cx, const CrossValidation& cv,
                 const std::array<const HeldOutTracks*, kNumSynthesisModels>& held_out,
                 const std::vector<int>& models, int p, double contact_margin_s,
                 std::vector<StackFrame>* frames, std::vector<StackClosure>* closures) {
  const std::vector<const TrainingItem*>& items = cx.folds.items;
  for (std::size_t item = 0; item < items.size() && !models.empty(); ++item) {
    const int fold = cx.folds.fold_of[item];
    if (fold < 0) continue;
    const ParamTracks& measured = items[item]->params;
    ClosureMeasure closure = cv.sets[0][static_cast<std::size_t>(fold)].closure;
    closure.timing.margin_s = contact_margin_s;
    const double contact = p == static_cast<int>(LabialParam::kLA) ? closure.la_mm : kNaN;
    const ContactBounds bounds(std::isfinite(contact)
                                   ? ContactHolds(closure, items[item]->phones, cx.inventory)
                                   : std::vector<ContactHold>());
    std::vector<double> times;  // of the item's frames in *frames
    const std::size_t first = frames->size();
    for (Eigen::Index f = 0; f < measured.values.rows(); ++f) {
      StackFrame frame;
      frame.y = measured.values(f, p);
      frame.contact = contact;
      frame.opening = bounds.Opening(measured.time(static_cast<std::size_t>(f)));
      bool ok = measured.available[p] && std::isfinite(frame.y);
      for (std::size_t i = 0; ok && i < models.size(); ++i) {
        const ParamTracks& t = (*held_out[models[i]])[item];
        ok = t.available[p] && f < t.values.rows() && std::isfinite(t.values(f, p));
        if (ok) frame.x[i] = t.values(f, p);
      }
      if (!ok) continue;
      frames->push_back(frame);
      times.push_back(measured.time(static_cast<std::size_t>(f)));
    }
    if (!std::isfinite(contact)) continue;
    for (const Phone& ph : items[item]->phones.phones) {
      if (!IsBilabial(ph, cx.inventory)) continue;
      const auto from = std::lower_bound(times.begin(), times.end(), ph.start_s);
      const auto to = std::upper_bound(times.begin(), times.end(), ph.end_s);
      if (from >= to) continue;
      closures->push_back({first + static_cast<std::size_t>(from - times.begin()),
                           first + static_cast<std::size_t>(to - times.begin())});
    }
  }
}

// Auto's weights, into *out (ReferenceSet::choice): per parameter, the convex combination of the
// models' held-out predictions of least pooled squared error over every held-out frame that all
// the parameter's models predict (stacked regression, Wolpert 1992, Breiman 1996, with weights on
// the simplex), the blend's LA stopped at the fold's lip contact as synthesis stops it, and its
// bilabials held first (FitStackWeights). The models: the paper's at its chosen candidate, the
// dominance model as fitted on each fold, the window model at its chosen K, L, lambda; their
// predictions virtual (`held_out`, LA not stopped). Each model's own held-out RMSE (its pool) is
// reported beside.
void ChooseModels(const SelectionContext& cx, const CrossValidation& cv,
                  const ModelSelectionSummary& summary, const WindowModelData& window,
                  const std::array<const HeldOutTracks*, kNumSynthesisModels>& held_out,
                  double contact_margin_s, ModelChoice* out) {
  ModelChoice& choice = *out;
  choice.decided = true;
  choice.method = fmt::format(
      "weights of least pooled held-out squared error over the {} training sentences ({}-fold "
      "cross-validation; the paper's model at its chosen settings, the window model at its chosen "
      "K, L, lambda)",
      cx.folds.sentences, cx.options.folds);
  for (int p = 0; p < kNumLabialParams; ++p) {
    auto& rmse = choice.cv_rmse_percent[p];
    rmse[static_cast<int>(SynthesisModel::kPaper)] =
        summary.candidates[summary.chosen[p]].rmse_percent[p];
    rmse[static_cast<int>(SynthesisModel::kDominance)] = RmsePercent(cv.dominance, p, cx.span);
    const double window_mm = summary.window.HeldOutRmseMm(p);
    rmse[static_cast<int>(SynthesisModel::kWindow)] =
        window.params[p].fitted && std::isfinite(cx.span[p]) ? 100.0 * window_mm / cx.span[p]
                                                             : kNaN;
    // The models that take part: those with a held-out figure and predictions.
    std::vector<int> models;
    for (SynthesisModel m : kAllSynthesisModels) {
      const int mi = static_cast<int>(m);
      if (std::isfinite(rmse[mi]) && held_out[mi] != nullptr) models.push_back(mi);
    }
    std::vector<StackFrame> frames;
    std::vector<StackClosure> closures;
    StackInputs(cx, cv, held_out, models, p, contact_margin_s, &frames, &closures);
    choice.mix.weight[p] = {};
    if (frames.empty()) {
      // Nothing to weigh: the paper's model.
      choice.mix.weight[p][static_cast<int>(SynthesisModel::kPaper)] = 1.0;
      choice.auto_cv_rmse_percent[p] = rmse[static_cast<int>(SynthesisModel::kPaper)];
      continue;
    }
    const Eigen::VectorXd w = FitStackWeights(frames, closures, cx.options.closure_tolerance_mm,
                                              static_cast<Eigen::Index>(models.size()));
    for (std::size_t i = 0; i < models.size(); ++i) {
      choice.mix.weight[p][models[i]] = w[static_cast<Eigen::Index>(i)];
    }
    const double mse = ScoreStack(frames, {}, 0.0, w).sse / static_cast<double>(frames.size());
    choice.auto_cv_rmse_percent[p] =
        std::isfinite(cx.span[p]) ? 100.0 * std::sqrt(mse) / cx.span[p] : kNaN;
  }
}

// The contact's margin (ChooseContactMargin) on every held-out sentence, with the paper's
// model's virtual held-out predictions and the sentence's fold's closure; the candidates and
// figures into *summary (asked for only with a target above 0). The paper's model alone: the
// dominance and window models lose closed frames far from any bilabial too (lips closed at rest in
// pauses, rounded vowels), which no contact's margin holds, and auto's weights are fitted after the
// margin, to the blend at it.
double ChooseMargin(const SelectionContext& cx, const CrossValidation& cv,
                    const HeldOutTracks& paper_held_out, ModelSelectionSummary* summary) {
  const std::vector<const TrainingItem*>& items = cx.folds.items;
  std::vector<MarginItem> margin_items;
  for (std::size_t k = 0; k < items.size(); ++k) {
    const int fold = cx.folds.fold_of[k];
    if (fold < 0 || paper_held_out[k].values.size() == 0) continue;
    margin_items.push_back({&items[k]->params,
                            &items[k]->phones,
                            &cv.sets[0][static_cast<std::size_t>(fold)].closure,
                            {&paper_held_out[k]}});
  }
  std::vector<double>& candidates = summary->contact_margin_candidates_s;
  candidates.clear();
  const double step = cx.options.contact_margin_step_s;
  for (int i = 0; i * step <= cx.options.max_contact_margin_s + 1e-12; ++i) {
    candidates.push_back(i * step);
  }
  ClosedFrameRule rule;
  rule.target = cx.options.closed_frames_target;
  rule.z = cx.options.closed_frames_z;
  rule.tolerance_mm = cx.options.closure_tolerance_mm;
  MarginChoice choice = ChooseContactMargin(margin_items, cx.inventory, candidates, rule);
  summary->contact_margin_s = choice.margin_s;
  summary->closed_frames_held = std::move(choice.held);
  summary->closed_frames_lower_bound = std::move(choice.lower_bound);
  return summary->contact_margin_s;
}

}  // namespace

ReferenceSet TrainWithModelSelection(const std::vector<TrainingItem>& all_items,
                                     const Inventory& inventory, const TrainingOptions& training,
                                     const SynthesisOptions& synthesis,
                                     const ModelSelectionOptions& options,
                                     const ReferenceSetMetadata& metadata, Progress* progress,
                                     TrainingSummary* training_summary,
                                     ModelSelectionSummary* summary_out) {
  if (!options.Check()) throw UsageError("model selection options are invalid");
  if (!training.Check()) throw UsageError("training options are invalid");
  if (!synthesis.Check()) throw UsageError("synthesis options are invalid");
  const auto started = std::chrono::steady_clock::now();
  Folds folds = DealFolds(all_items, training, options.folds);
  const std::array<double, kNumLabialParams> span = ParamSpans(folds.items);
  const SelectionContext cx{.inventory = inventory,
                            .training = training,
                            .synthesis = synthesis,
                            .options = options,
                            .metadata = metadata,
                            .folds = std::move(folds),
                            .span = span,
                            .grid = MakeCandidateGrid(options, training, synthesis)};

  // Every candidate on the held-out folds, then the choice per parameter.
  const CrossValidation cv = CrossValidate(cx, progress);
  ModelSelectionSummary summary = SummariseCandidates(cx, cv);
  const FinalChoice final_choice = ChooseCandidates(cx, &summary);

  // The final set on every training item with the chosen adopt thresholds.
  ReferenceSet set = TrainReferenceSet(all_items, inventory, final_choice.training, metadata,
                                       progress, training_summary);
  set.synthesis = final_choice.synthesis;
  HeldOutTracks window_held_out, paper_held_out;
  if (options.other_models) FitFinalOtherModels(cx, cv, progress, &set, &summary, &window_held_out);
  // The paper's held-out predictions serve auto's weights and the contact's margin.
  const bool margin = !set.closure.timing.empty() && options.closed_frames_target > 0.0;
  if (options.other_models || margin) paper_held_out = PaperHeldOut(cx, cv, summary);
  const std::array<const HeldOutTracks*, kNumSynthesisModels> held_out = {
      &paper_held_out, options.other_models ? &cv.dominance_held_out : nullptr,
      options.other_models && set.window.fitted ? &window_held_out : nullptr};
  // The contact's margin before auto's weights: they are fitted to the blend as synthesis stops
  // it at contact.
  if (margin) set.closure.timing.margin_s = ChooseMargin(cx, cv, paper_held_out, &summary);
  if (options.other_models) {
    ChooseModels(cx, cv, summary, set.window, held_out, set.closure.timing.margin_s, &set.choice);
    summary.choice = set.choice;
  }
  summary.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Log().info("{}", summary.BriefReport());
  if (summary_out != nullptr) *summary_out = std::move(summary);
  return set;
}

bool TrainSelectingModelWhenPossible(const std::vector<TrainingItem>& items,
                                     const Inventory& inventory, const TrainingOptions& training,
                                     const SynthesisOptions& synthesis,
                                     const ModelSelectionOptions& options,
                                     const ReferenceSetMetadata& metadata, Progress* progress,
                                     ReferenceSet* set, TrainingSummary* training_summary,
                                     ModelSelectionSummary* summary) {
  const std::size_t sentences = NumSelectionSentences(items, training);
  if (sentences < static_cast<std::size_t>(options.folds)) {
    Log().info(
        "training: no model selection, {} training sentences for {} folds; the adopt threshold "
        "and Eq. 2 weights stay as given",
        sentences, options.folds);
    *set = TrainReferenceSet(items, inventory, training, metadata, progress, training_summary);
    FitOtherModels(items, inventory, training, options, set);
    return false;
  }
  *set = TrainWithModelSelection(items, inventory, training, synthesis, options, metadata, progress,
                                 training_summary, summary);
  return true;
}

}  // namespace labial
