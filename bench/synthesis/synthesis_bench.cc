// Synthesis of a 3 s sentence on one core: labial (reference sigmoids retrieved or completed,
// temporal and amplitude adaptation, spline, 4 parameters at 120 Hz) side by side with the
// Cohen & Massaro + resistance baseline's prediction of the same sentence on the same grid, in
// the same run; prints both times and their ratio. Goal: labial under 2 ms.
//
//   synthesis_bench [--manifest M --refset speaker.h5 [--recorded-params]] [benchmark flags]
//
// Without --manifest: a synthetic speaker (synthesis/testing/synthetic_speaker.h) with 40
// training sentences; the sentence is a seeded 3 s sentence of that speaker. With --manifest (a
// corpus, e.g. `labial simulate --preset paper --no-render`) and its reference set: the baseline is
// fitted on the manifest's train split, and the sentence is the test item nearest to 3 s.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "training/reference_set.h"
#include "training/training_items.h"

namespace {

using namespace labial;

struct World {
  std::unique_ptr<Inventory> inventory;
  ReferenceSet refset;
  CohenMassaroModel baseline;
  PhoneSequence sentence;
  std::string description;
};

World& TheWorld() {
  static World world;
  return world;
}

double Duration(const PhoneSequence& p) { return p.phones.back().end_s - p.phones.front().start_s; }

void SetUpSynthetic(World* w) {
  w->inventory = std::make_unique<Inventory>(Inventory::Load("fr"));
  testing::SyntheticSpeaker speaker(*w->inventory);
  std::mt19937 rng(7);
  const std::vector<TrainingItem> items = speaker.Corpus(40, 0, &rng);
  w->refset = speaker.Train(items);
  w->baseline = CohenMassaroModel::Fit(items, w->refset, *w->inventory, CohenMassaroOptions());
  // A sentence of the speaker, syllables added until it lasts at least 3 s.
  std::vector<std::string> vowels, consonants;
  for (const Phoneme& p : w->inventory->phonemes()) {
    (p.is_vowel() ? vowels : consonants).push_back(p.symbol);
  }
  std::uniform_int_distribution<std::size_t> v(0, vowels.size() - 1), c(0, consonants.size() - 1);
  std::vector<std::string> symbols = {"_"};
  do {
    symbols.push_back(consonants[c(rng)]);
    symbols.push_back(vowels[v(rng)]);
    symbols.push_back("_");
    w->sentence = speaker.Phones(symbols);
    symbols.pop_back();
  } while (Duration(w->sentence) < 3.0);
  w->description = "synthetic speaker, 40 training sentences";
}

void SetUpCorpus(World* w, const std::string& manifest_path, const std::string& refset_path,
                 bool recorded_params) {
  const Manifest manifest = LoadManifest(manifest_path);
  w->inventory = std::make_unique<Inventory>(Inventory::Load(manifest.speaker.language));
  w->refset = ReadReferenceSet(refset_path);
  TrainingItemsOptions options;
  options.train_split_only = false;
  options.use_recorded_params = recorded_params;
  std::vector<TrainingItem> train;
  const TrainingItem* best = nullptr;
  const std::vector<TrainingItem> items =
      LoadTrainingItems(manifest, *w->inventory, options, nullptr);
  for (const TrainingItem& item : items) {
    if (item.split == Split::kTrain) train.push_back(item);
    if (item.split == Split::kTest && item.category == ItemCategory::kSentence &&
        (best == nullptr ||
         std::abs(Duration(item.phones) - 3.0) < std::abs(Duration(best->phones) - 3.0))) {
      best = &item;
    }
  }
  if (best == nullptr) throw DataError(manifest_path, "items", "no test sentence");
  w->baseline = CohenMassaroModel::Fit(train, w->refset, *w->inventory, CohenMassaroOptions());
  w->sentence = best->phones;
  w->description = manifest_path + ", test sentence " + best->id;
}

std::size_t Frames(const PhoneSequence& p, double rate_hz) {
  return static_cast<std::size_t>(std::floor(Duration(p) * rate_hz + 1e-9)) + 1;
}

void BM_LabialSynthesis(benchmark::State& state) {
  const World& w = TheWorld();
  const Synthesizer synthesizer(w.refset, *w.inventory);
  for (auto _ : state) {
    SynthesisResult r = synthesizer.Synthesize(w.sentence);
    benchmark::DoNotOptimize(r.tracks.values.data());
  }
  state.counters["frames"] = static_cast<double>(Frames(w.sentence, 120.0));
  state.counters["phones"] = static_cast<double>(w.sentence.phones.size());
}

void BM_LabialSynthesisWithoutAdaptation(benchmark::State& state) {
  const World& w = TheWorld();
  SynthesisOptions options;
  options.amplitude_adaptation = false;
  const Synthesizer synthesizer(w.refset, *w.inventory, options);
  for (auto _ : state) {
    SynthesisResult r = synthesizer.Synthesize(w.sentence);
    benchmark::DoNotOptimize(r.tracks.values.data());
  }
}

void BM_BaselineCohenMassaro(benchmark::State& state) {
  const World& w = TheWorld();
  const std::size_t frames = Frames(w.sentence, 120.0);
  for (auto _ : state) {
    ParamTracks t =
        w.baseline.Predict(w.sentence, w.sentence.phones.front().start_s, frames, 120.0);
    benchmark::DoNotOptimize(t.values.data());
  }
  state.counters["frames"] = static_cast<double>(frames);
}

// Console output plus the CPU time per iteration of each run, for the ratio line.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.iterations == 0) continue;
      cpu_ns_[run.benchmark_name()] =
          run.GetAdjustedCPUTime() * (run.time_unit == benchmark::kMicrosecond ? 1e3 : 1.0);
    }
  }
  double CpuNs(const std::string& name) const {
    auto it = cpu_ns_.find(name);
    return it == cpu_ns_.end() ? NAN : it->second;
  }

 private:
  std::map<std::string, double> cpu_ns_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string manifest, refset;
  bool recorded = false;
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--manifest") == 0 && i + 1 < argc) {
      manifest = argv[++i];
    } else if (std::strcmp(argv[i], "--refset") == 0 && i + 1 < argc) {
      refset = argv[++i];
    } else if (std::strcmp(argv[i], "--recorded-params") == 0) {
      recorded = true;
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (manifest.empty() != refset.empty()) {
    std::fprintf(stderr, "give both --manifest and --refset, or neither\n");
    return 2;
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  const auto started = std::chrono::steady_clock::now();
  World& w = TheWorld();
  if (manifest.empty()) {
    SetUpSynthetic(&w);
  } else {
    SetUpCorpus(&w, manifest, refset, recorded);
  }
  std::printf("%s: %.2f s sentence, %zu phones, %zu reference sigmoids (set-up %.1f s)\n",
              w.description.c_str(), Duration(w.sentence), w.sentence.phones.size(),
              w.refset.sigmoids.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  benchmark::RegisterBenchmark("labial_synthesis", BM_LabialSynthesis)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("labial_synthesis_no_adaptation",
                               BM_LabialSynthesisWithoutAdaptation)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("baseline_cohen_massaro", BM_BaselineCohenMassaro)
      ->Unit(benchmark::kMicrosecond);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double labial = reporter.CpuNs("labial_synthesis");
  const double baseline = reporter.CpuNs("baseline_cohen_massaro");
  std::printf(
      "labial %.3f ms, baseline %.3f ms per 3 s sentence (CPU, one core): labial / baseline = "
      "%.2f; goal < 2 ms: %s\n",
      labial * 1e-6, baseline * 1e-6, labial / baseline, labial * 1e-6 < 2.0 ? "met" : "MISSED");
  // The summary line of scripts/bench.sh.
  std::printf("RESULT|synthesis of a 3 s sentence, CPU ms (one core)|%.3f|%.3f|%.2f|< 2 ms|%s\n",
              labial * 1e-6, baseline * 1e-6, labial / baseline,
              labial * 1e-6 < 2.0 ? "met" : "MISSED");
  benchmark::Shutdown();
  return 0;
}
