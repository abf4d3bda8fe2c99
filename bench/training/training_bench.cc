// Training benchmark on the simulator's `paper` corpus (simulator/README.md: 546 items, 516 in
// training).
//
// Times, on this machine: loading the training items (the four parameters from the 3D markers,
// head motion removed, GCV-smoothed), training the reference set (constraint table, relevant
// transitions, one Ceres fit each, merging) on one thread and on all cores, and the whole of it
// against the goal (under 10 s). Side by side, the baseline a speech scientist would write:
// scipy.optimize.curve_fit (trust-region reflective, the same bounds on c and t0, the same
// initial values) of the same sigmoid to the same samples of every relevant transition, run
// through Debian's /usr/bin/python3 in the same run; its time against our FitSigmoid calls on
// exactly those samples gives the ratio, and the fit errors of both are compared.
//
//   training_bench [--corpus DIR] [--speaker FILE] [--seed N] [--python /usr/bin/python3]
//
// Without --corpus the corpus is simulated (tracks only, no images) into a temporary folder first
// (about 20 s), and removed afterwards.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "bench/bench_clock.h"
#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "core/log.h"
#include "core/phonetics/inventory.h"
#include "simulator/simulate.h"
#include "synthesis/model_selection.h"
#include "training/sigmoid_fit.h"
#include "training/training.h"
#include "training/training_items.h"

namespace {

using labial::bench::CpuSeconds;
using labial::bench::Timer;

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The baseline: scipy.optimize.curve_fit per transition. Input: a binary file of records
// (n, window_begin, window_end, range, t[n], v[n]); output: one line per record with the RMS
// residual in % of range (nan when curve_fit failed), then a last line with the CPU time of the
// fitting loop alone (not Python's start-up or the file read).
const char* kScipyBaseline = R"PY(
import sys, time, warnings
import numpy as np
from scipy.optimize import curve_fit
warnings.simplefilter("ignore")
raw = np.fromfile(sys.argv[1], dtype=np.float64)
recs, k = [], 0
while k < raw.size:
    n = int(raw[k]); a, b, span = raw[k + 1:k + 4]; k += 4
    t = raw[k:k + n]; v = raw[k + n:k + 2 * n]; k += 2 * n
    ok = np.isfinite(v)
    recs.append((t[ok], v[ok], a, b, span))
def sig(t, vi, vf, c, t0):
    return vi + (vf - vi) / (1.0 + np.exp(-c * (t - t0)))
out = []
start = time.process_time()
for t, v, a, b, span in recs:
    p0 = [v[0], v[-1], 50.0, 0.5 * (a + b)]
    lo = [-np.inf, -np.inf, 2.0, a]; hi = [np.inf, np.inf, 1000.0, b]
    try:
        p, _ = curve_fit(sig, t, v, p0=p0, bounds=(lo, hi), method="trf", maxfev=2000)
        out.append(100.0 * np.sqrt(np.mean((sig(t, *p) - v) ** 2)) / span)
    except Exception:
        out.append(float("nan"))
cpu = time.process_time() - start
with open(sys.argv[2], "w") as f:
    for e in out: f.write("%.9g\n" % e)
    f.write("%.9g\n" % cpu)
)PY";

struct Flags {
  std::filesystem::path corpus;
  std::filesystem::path speaker = labial::DataFile("speakers/spk_lookahead.yaml");
  std::string python = "/usr/bin/python3";
  unsigned seed = 1;
};

// False (after a message) on an unknown flag or a missing value.
bool ParseFlags(int argc, char** argv, Flags* flags) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--corpus") {
      flags->corpus = argv[i + 1];
    } else if (a == "--speaker") {
      flags->speaker = argv[i + 1];
    } else if (a == "--seed") {
      flags->seed = static_cast<unsigned>(std::atoi(argv[i + 1]));
    } else if (a == "--python") {
      flags->python = argv[i + 1];
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return false;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr,
                 "usage: training_bench [--corpus DIR] [--speaker FILE] [--seed N] [--python P]\n");
    return false;
  }
  return true;
}

// The paper corpus, tracks only, simulated into dir; its folder.
std::filesystem::path SimulatePaperCorpus(const Flags& flags, const std::filesystem::path& dir) {
  labial::sim::SimulateOptions so;
  so.preset = "paper";
  so.speaker_file = flags.speaker;
  so.seed = flags.seed;
  so.out_dir = dir;
  so.render = false;
  const Timer t;
  labial::sim::Simulate(so, nullptr);
  std::printf("simulated the paper corpus (tracks only) in %.1f s wall: %s\n", t.Wall(),
              dir.c_str());
  return dir;
}

// Training timed on one thread, on all cores, and as `labial train` trains (the adopt thresholds
// and Eq. 2 settings chosen by 4-fold cross-validation over the training sentences, then the
// final training).
struct TrainingRuns {
  labial::TrainingSummary summary;  // the one-thread run's
  labial::ReferenceSet set;         // the all-cores run's
  labial::ModelSelectionSummary selection;
  double train1_wall = 0, train1_cpu = 0, trainn_wall = 0, select_wall = 0, select_cpu = 0;
  // The paper's model alone with its selection (`labial train --paper-only`).
  double paper_wall = 0, paper_cpu = 0;
};

TrainingRuns TimeTraining(const std::vector<labial::TrainingItem>& items,
                          const labial::Inventory& inventory, const labial::Manifest& manifest,
                          labial::TrainingOptions options) {
  TrainingRuns runs;
  options.num_threads = 1;
  const Timer train1_timer;
  labial::TrainReferenceSet(items, inventory, options, labial::MetadataFor(manifest), nullptr,
                            &runs.summary);
  runs.train1_wall = train1_timer.Wall();
  runs.train1_cpu = train1_timer.Cpu();
  options.num_threads = 0;
  labial::TrainingSummary summary_mt;
  const Timer trainn_timer;
  runs.set = labial::TrainReferenceSet(items, inventory, options, labial::MetadataFor(manifest),
                                       nullptr, &summary_mt);
  runs.trainn_wall = trainn_timer.Wall();
  // The paper's model as `labial train --paper-only` trains it: the adopt thresholds and Eq. 2
  // settings chosen by 4-fold cross-validation over the training sentences, then the final
  // training.
  labial::ModelSelectionOptions paper_only;
  paper_only.other_models = false;
  labial::TrainingSummary summary_paper;
  const Timer paper_timer;
  labial::TrainWithModelSelection(items, inventory, options, labial::SynthesisOptions(), paper_only,
                                  labial::MetadataFor(manifest), nullptr, &summary_paper, nullptr);
  runs.paper_wall = paper_timer.Wall();
  runs.paper_cpu = paper_timer.Cpu();
  // As `labial train` trains: the same, with the dominance and window models fitted on the same
  // folds and the choice of auto.
  labial::TrainingSummary summary_selected;
  const Timer select_timer;
  labial::TrainWithModelSelection(items, inventory, options, labial::SynthesisOptions(),
                                  labial::ModelSelectionOptions(), labial::MetadataFor(manifest),
                                  nullptr, &summary_selected, &runs.selection);
  runs.select_wall = select_timer.Wall();
  runs.select_cpu = select_timer.Cpu();
  return runs;
}

// The samples of every relevant transition the one-thread training found (at least 5: both
// fitters need more samples than the 4 parameters), and their parameter's span.
void TransitionWindows(const std::vector<labial::TrainingItem>& items, const TrainingRuns& runs,
                       std::vector<labial::TransitionSamples>* samples,
                       std::vector<double>* spans) {
  std::map<std::string, const labial::TrainingItem*> by_id;
  for (const auto& item : items) by_id[item.id] = &item;
  for (const labial::TransitionRecord& r : runs.summary.transitions) {
    const labial::TrainingItem& item = *by_id.at(r.item_id);
    const int c = static_cast<int>(r.key.param);
    labial::TransitionSamples s;
    s.window_begin_s = r.window_begin_s;
    s.window_end_s = r.window_end_s;
    for (std::size_t f = 0; f < item.params.num_frames(); ++f) {
      const double t = item.params.time(f);
      if (t < r.window_begin_s - 1e-9 || t > r.window_end_s + 1e-9) continue;
      s.t.push_back(t);
      s.v.push_back(item.params.values(static_cast<Eigen::Index>(f), c));
    }
    if (s.t.size() < 5) continue;
    samples->push_back(std::move(s));
    spans->push_back(runs.set.ranges[c].span_mm());
  }
}

// The baseline run: scipy's fit errors and its fitting loop's CPU time.
struct ScipyRun {
  int rc = -1;
  std::vector<double> errors;
  double cpu = std::nan("");
  double wall = 0;
};

ScipyRun RunScipy(const std::string& python, const std::filesystem::path& tmp,
                  const std::vector<labial::TransitionSamples>& samples,
                  const std::vector<double>& spans) {
  std::filesystem::create_directories(tmp);
  {
    std::ofstream bin(tmp / "transitions.bin", std::ios::binary);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const auto& s = samples[k];
      const double head[4] = {static_cast<double>(s.t.size()), s.window_begin_s, s.window_end_s,
                              spans[k]};
      bin.write(reinterpret_cast<const char*>(head), sizeof head);
      bin.write(reinterpret_cast<const char*>(s.t.data()), s.t.size() * sizeof(double));
      bin.write(reinterpret_cast<const char*>(s.v.data()), s.v.size() * sizeof(double));
    }
    std::ofstream(tmp / "baseline.py") << kScipyBaseline;
  }
  const std::string cmd = python + " " + (tmp / "baseline.py").string() + " " +
                          (tmp / "transitions.bin").string() + " " +
                          (tmp / "baseline.txt").string() + " 2>&1";
  ScipyRun run;
  const Timer scipy_timer;
  run.rc = std::system(cmd.c_str());
  run.wall = scipy_timer.Wall();
  if (run.rc == 0) {
    std::ifstream in(tmp / "baseline.txt");
    for (std::string line; std::getline(in, line);) {
      run.errors.push_back(line == "nan" ? std::nan("") : std::stod(line));
    }
    run.cpu = run.errors.back();
    run.errors.pop_back();
  }
  return run;
}

void PrintFitComparison(const std::vector<double>& ours_err, double fit_cpu, const ScipyRun& scipy,
                        const std::string& python, std::size_t transitions) {
  std::printf("\nsigmoid fits of the same %zu transition windows (CPU s, one thread):\n",
              transitions);
  std::printf(
      "  labial FitSigmoid (Ceres, analytic Jacobian)   %8.3f s  median fit error %.3f %%\n",
      fit_cpu, Median(ours_err));
  if (scipy.rc == 0 && scipy.errors.size() == transitions) {
    std::size_t better = 0, close = 0, comparable = 0;
    for (std::size_t k = 0; k < transitions; ++k) {
      if (!std::isfinite(scipy.errors[k])) continue;
      ++comparable;
      better += ours_err[k] <= scipy.errors[k] + 1e-6;
      close += ours_err[k] <= scipy.errors[k] + 0.1;  // within 0.1 % of range
    }
    std::printf(
        "  scipy.optimize.curve_fit (trf, same bounds)     %8.3f s  median fit error %.3f %% "
        "(%.1f s wall with start-up)\n",
        scipy.cpu, Median(scipy.errors), scipy.wall);
    std::printf(
        "  ratio: labial %.1fx faster; fit error no worse than scipy's on %zu of %zu, within 0.1 "
        "%% of range on %zu (labial's Huber loss and flat fits do not minimise the plain RMS)\n",
        scipy.cpu / fit_cpu, better, comparable, close);
  } else {
    std::printf(
        "  scipy baseline not run (%s exited %d, %zu results for %zu transitions; needs "
        "python3-scipy)\n",
        python.c_str(), scipy.rc, scipy.errors.size(), transitions);
  }
}

void PrintTrainingTable(const TrainingRuns& runs, std::size_t items, double load_wall,
                        double load_cpu) {
  std::size_t fitted = 0, found = 0;
  for (const auto& p : runs.summary.params) {
    found += p.transitions_found;
    fitted += p.transitions_fitted;
  }
  std::printf(
      "\ntraining on the paper corpus: %zu items, %zu relevant transitions, %zu fitted, %zu "
      "reference sigmoids; %u hardware threads\n",
      items, found, fitted, runs.set.sigmoids.size(), std::thread::hardware_concurrency());
  std::printf("%-44s %10s %10s\n", "stage", "wall s", "cpu s");
  std::printf("%-44s %10.3f %10.3f\n", "load items (params from markers, GCV)", load_wall,
              load_cpu);
  std::printf("%-44s %10.3f %10.3f\n", "train reference set, 1 thread", runs.train1_wall,
              runs.train1_cpu);
  std::printf("%-44s %10.3f %10s\n", "train reference set, all threads", runs.trainn_wall, "-");
  std::printf("%-44s %10.3f %10.3f   %zu candidates, %d folds\n",
              "paper's model with selection, all threads", runs.paper_wall, runs.paper_cpu,
              runs.selection.candidates.size(), runs.selection.folds);
  std::printf("%-44s %10.3f %10.3f   window model %.2f s of it\n",
              "all three models and auto, all threads", runs.select_wall, runs.select_cpu,
              runs.selection.window.time_s);
  const double paper_total = load_wall + runs.paper_wall;
  const double total = load_wall + runs.select_wall;
  std::printf("%-44s %10.3f %10s   goal < 10 s: %s (%.2f of the goal)\n",
              "load + train, paper's model only", paper_total, "-",
              paper_total < 10.0 ? "met" : "MISSED", paper_total / 10.0);
  std::printf("%-44s %10.3f %10s   goal < 15 s: %s (%.2f of the goal)\n",
              "load + train as labial train does (3 models)", total, "-",
              total < 15.0 ? "met" : "MISSED", total / 15.0);
  std::printf("auto: %s\n", runs.selection.BriefReport().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  if (!ParseFlags(argc, argv, &flags)) return 2;
  labial::Log().set_level(spdlog::level::warn);
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() /
                                    ("labial_training_bench_" + std::to_string(getpid()));
  const std::filesystem::path corpus =
      flags.corpus.empty() ? SimulatePaperCorpus(flags, tmp / "corpus") : flags.corpus;
  const labial::Manifest manifest = labial::LoadManifest(corpus / "manifest.yaml");
  const labial::Inventory inventory = labial::Inventory::Load(manifest.speaker.language);

  // 1. Items: parameters from the markers (never the simulator's own parameters).
  const Timer load_timer;
  const std::vector<labial::TrainingItem> items =
      labial::LoadTrainingItems(manifest, inventory, labial::TrainingItemsOptions(), nullptr);
  const double load_wall = load_timer.Wall(), load_cpu = load_timer.Cpu();
  // 2. Training.
  const labial::TrainingOptions options;
  const TrainingRuns runs = TimeTraining(items, inventory, manifest, options);
  // 3. The same transitions' samples, fitted by FitSigmoid alone and by scipy's curve_fit.
  std::vector<labial::TransitionSamples> samples;
  std::vector<double> spans;
  TransitionWindows(items, runs, &samples, &spans);
  std::vector<double> ours_err;
  const Timer fit_timer;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const labial::SigmoidFit f = labial::FitSigmoid(samples[k], spans[k], options.fit);
    ours_err.push_back(f.rms_percent);
  }
  const double fit_cpu = fit_timer.Cpu();
  const ScipyRun scipy = RunScipy(flags.python, tmp, samples, spans);

  PrintTrainingTable(runs, items.size(), load_wall, load_cpu);
  PrintFitComparison(ours_err, fit_cpu, scipy, flags.python, samples.size());
  // The lines scripts/bench.sh gathers: name | labial | baseline | ratio | goal | status.
  const double paper_total = load_wall + runs.paper_wall;
  const double total = load_wall + runs.select_wall;
  std::printf(
      "RESULT|training on the paper corpus, paper's model, load + model selection + train (wall "
      "s)|%.2f s|goal 10 s|%.2f of the goal|< 10 s|%s\n",
      paper_total, paper_total / 10.0, paper_total < 10.0 ? "met" : "MISSED");
  std::printf(
      "RESULT|training on the paper corpus, all three models and auto, as labial train (wall "
      "s)|%.2f s|goal 15 s|%.2f of the goal|< 15 s|%s\n",
      total, total / 15.0, total < 15.0 ? "met" : "MISSED");
  if (scipy.rc == 0 && scipy.errors.size() == samples.size()) {
    std::printf(
        "RESULT|sigmoid fits of %zu transitions (CPU s)|%.3f s|scipy curve_fit %.2f s|%.1fx|"
        "faster than scipy|%s\n",
        samples.size(), fit_cpu, scipy.cpu, scipy.cpu / fit_cpu,
        scipy.cpu > fit_cpu ? "met" : "MISSED");
  }
  std::filesystem::remove_all(tmp);
  return 0;
}
