#include "synthesis/model_selection.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"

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

void AddItem(const Synthesizer& synthesizer, const TrainingItem& item, Pool* pool) {
  const ParamTracks& measured = item.params;
  if (measured.num_frames() == 0 || item.phones.num_phonemes() == 0) return;
  AddTracks(
      synthesizer.SynthesizeOnGrid(item.phones, measured.start_s, measured.num_frames()).tracks,
      measured, pool);
}

}  // namespace

bool ModelSelectionOptions::Check() const {
  if (folds < 2 || threads < 0) return false;
  if (other_models && (!dominance.Check() || !window.Check())) return false;
  for (const std::vector<double>* v : {&adopt_spread_percent, &paradigmatic_scale, &stiffness}) {
    for (double a : *v) {
      if (!(a >= 0.0) || !std::isfinite(a)) return false;
    }
  }
  return true;
}

std::map<std::string, std::string> ModelSelectionOptions::ToMap() const {
  const auto list = [](const auto& values) {
    std::string out;
    for (const auto v : values) out += fmt::format("{:.17g},", static_cast<double>(v));
    return out;
  };
  std::map<std::string, std::string> out = {{"folds", std::to_string(folds)},
                                            {"adopt_spread_percent", list(adopt_spread_percent)},
                                            {"paradigmatic_scale", list(paradigmatic_scale)},
                                            {"stiffness", list(stiffness)},
                                            {"context_vowel_targets", list(context_vowel_targets)},
                                            {"other_models", other_models ? "1" : "0"}};
  if (!other_models) return out;
  const auto d = [](double x) { return fmt::format("{:.17g}", x); };
  out["dominance.exponent"] = d(dominance.exponent);
  out["dominance.window_s"] = d(dominance.window_s);
  out["dominance.frame_stride"] = std::to_string(dominance.frame_stride);
  out["dominance.max_frames"] = std::to_string(dominance.max_frames);
  out["dominance.max_iterations"] = std::to_string(dominance.max_iterations);
  out["dominance.prior_weight"] = d(dominance.prior_weight);
  out["dominance.resistance"] = dominance.resistance ? "1" : "0";
  for (const auto& [k, v] : window.ToMap()) out["window." + k] = v;
  return out;
}

std::string SelectionCandidate::Name() const {
  return fmt::format("adopt {:g} %, paradigmatic scale {:g}, stiffness {:g}, {} vowel targets",
                     adopt_spread_percent, paradigmatic_scale, stiffness,
                     context_vowel_targets ? "in-context" : "isolated");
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
          o.context_vowel_targets == c.context_vowel_targets) {
        by_adopt += fmt::format(" {:g}:{:.2f}", o.adopt_spread_percent, o.rmse_percent[pi]);
      }
    }
    out += fmt::format(
        "  {}: {}: held-out RMSE {:.2f} % (without amplitude adaptation {:.2f} %; by adopt:{})\n",
        LabialParamName(p), c.Name(), c.rmse_percent[pi], no_adaptation_rmse_percent[pi], by_adopt);
  }
  if (choice.decided) {
    out += "  auto, held-out RMSE % (paper / dominance / window):";
    for (LabialParam p : kAllLabialParams) {
      const auto& cv = choice.cv_rmse_percent[static_cast<int>(p)];
      out +=
          fmt::format(" {} {} ({:.2f} / {:.2f} / {:.2f});", LabialParamName(p),
                      SynthesisModelName(choice.model[static_cast<int>(p)]), cv[0], cv[1], cv[2]);
    }
    out += "\n";
  }
  return out;
}

ClosureMeasure MeasureClosure(const std::vector<const TrainingItem*>& items,
                              const Inventory& inventory) {
  std::vector<double> lowest;
  for (const TrainingItem* item : items) {
    const ParamTracks& tr = item->params;
    if (!tr.available[0] || tr.num_frames() == 0) continue;
    for (const Phone& p : item->phones.phones) {
      const Phoneme* ph = p.pause ? nullptr : inventory.Find(p.symbol);
      if (ph == nullptr || ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
      double low = std::numeric_limits<double>::infinity();
      for (std::size_t f = 0; f < tr.num_frames(); ++f) {
        const double t = tr.time(f), v = tr.values(static_cast<Eigen::Index>(f), 0);
        if (t >= p.start_s - 1e-9 && t <= p.end_s + 1e-9 && std::isfinite(v))
          low = std::min(low, v);
      }
      if (std::isfinite(low)) lowest.push_back(low);
    }
  }
  ClosureMeasure c;
  c.segments = lowest.size();
  if (lowest.empty()) return c;
  std::sort(lowest.begin(), lowest.end());
  const std::size_t n = lowest.size();
  c.la_mm = n % 2 == 1 ? lowest[n / 2] : 0.5 * (lowest[n / 2 - 1] + lowest[n / 2]);
  return c;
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
  set->closure = MeasureClosure(items, inventory);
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

  // The training items, and among them the sentences dealt into folds (sorted by id).
  std::vector<const TrainingItem*> items;
  for (const TrainingItem& item : all_items) {
    if (training.train_split_only && item.split != Split::kTrain) continue;
    items.push_back(&item);
  }
  std::vector<std::size_t> sentences;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (items[k]->category == ItemCategory::kSentence && items[k]->phones.num_phonemes() > 0 &&
        items[k]->params.num_frames() > 0) {
      sentences.push_back(k);
    }
  }
  if (sentences.size() < static_cast<std::size_t>(options.folds)) {
    throw DataError(fmt::format(
        "model selection: {} training sentences for {} folds (need at least one per fold)",
        sentences.size(), options.folds));
  }
  std::sort(sentences.begin(), sentences.end(),
            [&](std::size_t a, std::size_t b) { return items[a]->id < items[b]->id; });
  std::vector<int> fold_of(items.size(), -1);
  for (std::size_t s = 0; s < sentences.size(); ++s) {
    fold_of[sentences[s]] = static_cast<int>(s % static_cast<std::size_t>(options.folds));
  }

  // The denominators: each parameter's range over the training items (as training's ranges).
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

  std::vector<double> adopts = options.adopt_spread_percent;
  if (adopts.empty()) adopts.push_back(training.adopt_spread_percent);
  // The Eq. 2 settings tried on every fold's reference sets; the last is the ablation.
  struct Setting {
    double scale, stiffness;
    bool context;
  };
  std::vector<double> scales = options.paradigmatic_scale;
  if (scales.empty()) scales.push_back(1.0);
  std::vector<double> stiffnesses = options.stiffness;
  if (stiffnesses.empty()) stiffnesses.push_back(synthesis.adaptation.ridge);
  std::vector<bool> contexts = options.context_vowel_targets;
  if (contexts.empty()) contexts.push_back(synthesis.vowel_targets_from_context);
  std::vector<Setting> settings_tried;
  for (double sc : scales) {
    for (double st : stiffnesses) {
      for (bool cx : contexts) settings_tried.push_back({sc, st, cx});
    }
  }
  const std::size_t num_settings = settings_tried.size();
  const double release =
      std::max(training.release_spread_percent, *std::max_element(adopts.begin(), adopts.end()));

  // pools[a][s]: the held-out errors of adopt candidate a and setting s over every fold (s ==
  // num_settings: no amplitude adaptation).
  std::vector<std::vector<Pool>> pools(adopts.size(), std::vector<Pool>(num_settings + 1));
  ReportStart(progress, "cross-validation",
              adopts.size() * static_cast<std::size_t>(options.folds));
  // One job per (fold, adopt candidate): train on the other folds, synthesise the held-out
  // sentences with every setting. Jobs run in parallel, each into its own pools, summed in job
  // order afterwards: the figures do not depend on the number of threads.
  const std::size_t num_jobs = adopts.size() * static_cast<std::size_t>(options.folds);
  std::vector<std::vector<Pool>> job_pools(num_jobs, std::vector<Pool>(num_settings + 1));
  std::vector<std::exception_ptr> job_errors(num_jobs);  // rethrown in job order
  // A fold's trainings under the adopt candidates share most transitions: each is fitted once.
  // Jobs are numbered adopt-major, so that the threads start on different folds.
  std::vector<SigmoidFitCache> fit_caches(static_cast<std::size_t>(options.folds));
  // The dominance model's held-out errors per fold (fitted in the fold's first-adopt job).
  std::vector<Pool> dominance_pools(static_cast<std::size_t>(options.folds));
  std::mutex progress_mutex;
  const auto run_job = [&](std::size_t job) {
    const int fold = static_cast<int>(job % static_cast<std::size_t>(options.folds));
    const std::size_t a = job / static_cast<std::size_t>(options.folds);
    std::vector<TrainingItem> train;
    std::vector<const TrainingItem*> held_out;
    for (std::size_t k = 0; k < items.size(); ++k) {
      if (fold_of[k] == fold) {
        held_out.push_back(items[k]);
      } else {
        train.push_back(*items[k]);
      }
    }
    TrainingOptions o = training;
    o.train_split_only = false;  // the fold's items, whatever their split
    o.release_spread_percent = release;
    o.adopt_spread_percent = adopts[a];
    o.param_adopt_spread_percent.fill(kNaN);
    const ReferenceSet set = TrainReferenceSet(train, inventory, o, metadata, nullptr, nullptr,
                                               &fit_caches[static_cast<std::size_t>(fold)]);
    for (std::size_t s = 0; s <= num_settings; ++s) {
      SynthesisOptions so = synthesis;
      so.use_reference_set_settings = false;
      if (s < num_settings) {
        const Setting& st = settings_tried[s];
        so.vowel_weights.a2 *= st.scale;
        so.vowel_weights.a3 *= st.scale;
        so.consonant_weights.a2 *= st.scale;
        so.consonant_weights.a3 *= st.scale;
        for (auto& [symbol, w] : so.phoneme_weights) w.a2 *= st.scale, w.a3 *= st.scale;
        so.adaptation.ridge = st.stiffness;
        so.vowel_targets_from_context = st.context;
      } else {
        so.amplitude_adaptation = false;
      }
      for (const TrainingItem* item : held_out) {
        so.rate_hz = item->params.rate_hz;
        const Synthesizer on_rate(set, inventory, so);
        AddItem(on_rate, *item, &job_pools[job][s]);
      }
    }
    if (options.other_models && a == 0) {
      CohenMassaroOptions co = options.dominance;
      const CohenMassaroModel dominance = CohenMassaroModel::Fit(train, set, inventory, co);
      for (const TrainingItem* item : held_out) {
        const ParamTracks& m = item->params;
        AddTracks(dominance.Predict(item->phones, m.start_s, m.num_frames(), m.rate_hz), m,
                  &dominance_pools[static_cast<std::size_t>(fold)]);
      }
    }
    const std::lock_guard<std::mutex> lock(progress_mutex);
    ReportAdvance(progress);
  };
  std::atomic<std::size_t> next_job{0};
  const auto worker = [&] {
    for (std::size_t job = next_job++; job < num_jobs; job = next_job++) {
      try {
        run_job(job);
      } catch (...) {
        job_errors[job] = std::current_exception();
      }
    }
  };
  const unsigned threads = std::min<std::size_t>(
      num_jobs, options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                    : std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& error : job_errors) {
    if (error) std::rethrow_exception(error);
  }
  for (std::size_t job = 0; job < num_jobs; ++job) {
    const std::size_t a = job / static_cast<std::size_t>(options.folds);
    for (std::size_t s = 0; s <= num_settings; ++s) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        pools[a][s].sse[p] += job_pools[job][s].sse[p];
        pools[a][s].n[p] += job_pools[job][s].n[p];
      }
    }
  }
  ReportFinish(progress);

  auto rmse = [&](const Pool& pool, int p) {
    return pool.n[p] > 0 && std::isfinite(span[p])
               ? 100.0 * std::sqrt(pool.sse[p] / static_cast<double>(pool.n[p])) / span[p]
               : kNaN;
  };
  ModelSelectionSummary summary;
  summary.folds = options.folds;
  summary.held_out_items = sentences.size();
  summary.no_adaptation_rmse_percent.fill(kNaN);
  for (std::size_t a = 0; a < adopts.size(); ++a) {
    for (std::size_t s = 0; s < num_settings; ++s) {
      SelectionCandidate c;
      c.adopt_spread_percent = adopts[a];
      c.paradigmatic_scale = settings_tried[s].scale;
      c.stiffness = settings_tried[s].stiffness;
      c.context_vowel_targets = settings_tried[s].context;
      for (int p = 0; p < kNumLabialParams; ++p) c.rmse_percent[p] = rmse(pools[a][s], p);
      summary.candidates.push_back(c);
    }
    for (int p = 0; p < kNumLabialParams; ++p) {
      const double r = rmse(pools[a][num_settings], p);
      if (std::isnan(summary.no_adaptation_rmse_percent[p]) ||
          r < summary.no_adaptation_rmse_percent[p]) {
        summary.no_adaptation_rmse_percent[p] = r;
      }
    }
  }
  TrainingOptions final_options = training;
  final_options.release_spread_percent = release;
  SynthesisSettings settings;
  settings.selected = true;
  settings.method = fmt::format(
      "{}-fold cross-validation over the {} training sentences (adopt threshold, Eq. 2 "
      "paradigmatic scale, stiffness and vowel targets per parameter)",
      options.folds, sentences.size());
  for (int p = 0; p < kNumLabialParams; ++p) {
    // The least held-out RMSE; ties go to the earlier candidate (the given order).
    std::size_t best = 0;
    for (std::size_t k = 1; k < summary.candidates.size(); ++k) {
      const double r = summary.candidates[k].rmse_percent[p];
      const double b = summary.candidates[best].rmse_percent[p];
      if (std::isfinite(r) && (!std::isfinite(b) || r < b - 1e-12)) best = k;
    }
    const SelectionCandidate& c = summary.candidates[best];
    summary.chosen[p] = best;
    final_options.param_adopt_spread_percent[p] = c.adopt_spread_percent;
    settings.paradigmatic_scale[p] = c.paradigmatic_scale;
    settings.stiffness[p] = c.stiffness;
    settings.context_vowel_targets[p] = c.context_vowel_targets ? 1 : 0;
  }
  ReferenceSet set =
      TrainReferenceSet(all_items, inventory, final_options, metadata, progress, training_summary);
  set.synthesis = settings;
  set.closure = MeasureClosure(items, inventory);
  if (options.other_models) {
    // The final dominance fit and the window model (its cross-validation included) side by side.
    ReportStart(progress, "other models", 1);
    DominanceModelData dominance_data;
    std::exception_ptr dominance_error;
    std::thread dominance_thread([&] {
      try {
        dominance_data =
            CohenMassaroModel::Fit(Copies(items), set, inventory, options.dominance).ToData();
      } catch (...) {
        dominance_error = std::current_exception();
      }
    });
    WindowModelOptions window = options.window;
    window.threads = options.threads;
    WindowModelData window_data;
    try {
      window_data =
          FitWindowModel(items, fold_of, options.folds, inventory, window, &summary.window);
    } catch (...) {
      dominance_thread.join();
      throw;
    }
    dominance_thread.join();
    if (dominance_error) std::rethrow_exception(dominance_error);
    set.dominance = std::move(dominance_data);
    set.window = std::move(window_data);
    ReportFinish(progress);
    Pool dominance;
    for (const Pool& pool : dominance_pools) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        dominance.sse[p] += pool.sse[p];
        dominance.n[p] += pool.n[p];
      }
    }
    ModelChoice& choice = set.choice;
    choice.decided = true;
    choice.method = fmt::format(
        "least pooled held-out RMSE over the {} training sentences ({}-fold cross-validation; "
        "the paper's model at its chosen settings, the window model at its chosen K, L, lambda)",
        sentences.size(), options.folds);
    for (int p = 0; p < kNumLabialParams; ++p) {
      auto& cv = choice.cv_rmse_percent[p];
      cv[static_cast<int>(SynthesisModel::kPaper)] =
          summary.candidates[summary.chosen[p]].rmse_percent[p];
      cv[static_cast<int>(SynthesisModel::kDominance)] = rmse(dominance, p);
      const double window_mm = summary.window.HeldOutRmseMm(p);
      cv[static_cast<int>(SynthesisModel::kWindow)] =
          set.window.params[p].fitted && std::isfinite(span[p]) ? 100.0 * window_mm / span[p]
                                                                : kNaN;
      // The least; ties (and NaN figures) go to the earlier model, the paper's first.
      choice.model[p] = SynthesisModel::kPaper;
      for (SynthesisModel m : kAllSynthesisModels) {
        const double r = cv[static_cast<int>(m)], b = cv[static_cast<int>(choice.model[p])];
        if (std::isfinite(r) && (!std::isfinite(b) || r < b - 1e-12)) choice.model[p] = m;
      }
    }
    summary.choice = choice;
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
