// Training benchmark on the simulator's `paper` corpus (DESIGN.md: 546 items, 516 in training).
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

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path corpus, speaker = labial::DataFile("speakers/spk_lookahead.yaml");
  std::string python = "/usr/bin/python3";
  unsigned seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--corpus")
      corpus = argv[i + 1];
    else if (a == "--speaker")
      speaker = argv[i + 1];
    else if (a == "--seed")
      seed = static_cast<unsigned>(std::atoi(argv[i + 1]));
    else if (a == "--python")
      python = argv[i + 1];
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr,
                 "usage: training_bench [--corpus DIR] [--speaker FILE] [--seed N] [--python P]\n");
    return 2;
  }
  labial::Log().set_level(spdlog::level::warn);

  const std::filesystem::path tmp = std::filesystem::temp_directory_path() /
                                    ("labial_training_bench_" + std::to_string(getpid()));
  const bool simulated = corpus.empty();
  if (simulated) {
    labial::sim::SimulateOptions so;
    so.preset = "paper";
    so.speaker_file = speaker;
    so.seed = seed;
    so.out_dir = tmp / "corpus";
    so.render = false;
    const Timer t;
    labial::sim::Simulate(so, nullptr);
    corpus = so.out_dir;
    std::printf("simulated the paper corpus (tracks only) in %.1f s wall: %s\n", t.Wall(),
                corpus.c_str());
  }

  const labial::Manifest manifest = labial::LoadManifest(corpus / "manifest.yaml");
  const labial::Inventory inventory = labial::Inventory::Load(manifest.speaker.language);

  // 1. Items: parameters from the markers (never the simulator's own parameters).
  labial::TrainingItemsOptions item_options;
  const Timer load_timer;
  const std::vector<labial::TrainingItem> items =
      labial::LoadTrainingItems(manifest, inventory, item_options, nullptr);
  const double load_wall = load_timer.Wall(), load_cpu = load_timer.Cpu();

  // 2. Training, one thread and all cores.
  labial::TrainingOptions options;
  options.num_threads = 1;
  labial::TrainingSummary summary;
  const Timer train1_timer;
  labial::TrainReferenceSet(items, inventory, options, labial::MetadataFor(manifest), nullptr,
                            &summary);
  const double train1_wall = train1_timer.Wall(), train1_cpu = train1_timer.Cpu();
  options.num_threads = 0;
  labial::TrainingSummary summary_mt;
  const Timer trainn_timer;
  const labial::ReferenceSet set = labial::TrainReferenceSet(
      items, inventory, options, labial::MetadataFor(manifest), nullptr, &summary_mt);
  const double trainn_wall = trainn_timer.Wall();
  // 2b. The paper's model as `labial train --paper-only` trains it: the adopt thresholds and
  // Eq. 2 settings chosen by 4-fold cross-validation over the training sentences, then the final
  // training.
  labial::ModelSelectionOptions paper_only;
  paper_only.other_models = false;
  labial::TrainingSummary summary_paper;
  const Timer paper_timer;
  labial::TrainWithModelSelection(items, inventory, options, labial::SynthesisOptions(), paper_only,
                                  labial::MetadataFor(manifest), nullptr, &summary_paper, nullptr);
  const double paper_wall = paper_timer.Wall(), paper_cpu = paper_timer.Cpu();
  // 2c. As `labial train` trains: the same, with the dominance and window models fitted on the
  // same folds and the choice of auto.
  labial::TrainingSummary summary_selected;
  labial::ModelSelectionSummary selection;
  const Timer select_timer;
  labial::TrainWithModelSelection(items, inventory, options, labial::SynthesisOptions(),
                                  labial::ModelSelectionOptions(), labial::MetadataFor(manifest),
                                  nullptr, &summary_selected, &selection);
  const double select_wall = select_timer.Wall();
  const double select_cpu = select_timer.Cpu();

  // 3. The same transitions' samples, fitted by FitSigmoid alone and by scipy's curve_fit.
  std::vector<labial::TransitionSamples> samples;
  std::vector<double> spans;
  std::map<std::string, const labial::TrainingItem*> by_id;
  for (const auto& item : items) by_id[item.id] = &item;
  for (const labial::TransitionRecord& r : summary.transitions) {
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
    if (s.t.size() < 5) continue;  // both fitters need more samples than the 4 parameters
    samples.push_back(std::move(s));
    spans.push_back(set.ranges[c].span_mm());
  }
  std::vector<double> ours_err;
  const Timer fit_timer;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const labial::SigmoidFit f = labial::FitSigmoid(samples[k], spans[k], options.fit);
    ours_err.push_back(f.rms_percent);
  }
  const double fit_cpu = fit_timer.Cpu();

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
  const Timer scipy_timer;
  const int rc = std::system(cmd.c_str());
  const double scipy_wall = scipy_timer.Wall();
  std::vector<double> scipy_err;
  double scipy_cpu = std::nan("");
  if (rc == 0) {
    std::ifstream in(tmp / "baseline.txt");
    for (std::string line; std::getline(in, line);) {
      scipy_err.push_back(line == "nan" ? std::nan("") : std::stod(line));
    }
    scipy_cpu = scipy_err.back();
    scipy_err.pop_back();
  }

  std::size_t fitted = 0, found = 0;
  for (const auto& p : summary.params) {
    found += p.transitions_found;
    fitted += p.transitions_fitted;
  }
  std::printf(
      "\ntraining on the paper corpus: %zu items, %zu relevant transitions, %zu fitted, %zu "
      "reference sigmoids; %u hardware threads\n",
      items.size(), found, fitted, set.sigmoids.size(), std::thread::hardware_concurrency());
  std::printf("%-44s %10s %10s\n", "stage", "wall s", "cpu s");
  std::printf("%-44s %10.3f %10.3f\n", "load items (params from markers, GCV)", load_wall,
              load_cpu);
  std::printf("%-44s %10.3f %10.3f\n", "train reference set, 1 thread", train1_wall, train1_cpu);
  std::printf("%-44s %10.3f %10s\n", "train reference set, all threads", trainn_wall, "-");
  std::printf("%-44s %10.3f %10.3f   %zu candidates, %d folds\n",
              "paper's model with selection, all threads", paper_wall, paper_cpu,
              selection.candidates.size(), selection.folds);
  std::printf("%-44s %10.3f %10.3f   window model %.2f s of it\n",
              "all three models and auto, all threads", select_wall, select_cpu,
              selection.window.time_s);
  const double paper_total = load_wall + paper_wall;
  const double total = load_wall + select_wall;
  std::printf("%-44s %10.3f %10s   goal < 10 s: %s (%.2f of the goal)\n",
              "load + train, paper's model only", paper_total, "-",
              paper_total < 10.0 ? "met" : "MISSED", paper_total / 10.0);
  std::printf("%-44s %10.3f %10s   goal < 15 s: %s (%.2f of the goal)\n",
              "load + train as labial train does (3 models)", total, "-",
              total < 15.0 ? "met" : "MISSED", total / 15.0);
  std::printf("auto: %s\n", selection.BriefReport().c_str());
  std::printf("\nsigmoid fits of the same %zu transition windows (CPU s, one thread):\n",
              samples.size());
  std::printf(
      "  labial FitSigmoid (Ceres, analytic Jacobian)   %8.3f s  median fit error %.3f %%\n",
      fit_cpu, Median(ours_err));
  if (rc == 0 && scipy_err.size() == samples.size()) {
    std::size_t better = 0, close = 0, comparable = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (!std::isfinite(scipy_err[k])) continue;
      ++comparable;
      better += ours_err[k] <= scipy_err[k] + 1e-6;
      close += ours_err[k] <= scipy_err[k] + 0.1;  // within 0.1 % of range
    }
    std::printf(
        "  scipy.optimize.curve_fit (trf, same bounds)     %8.3f s  median fit error %.3f %% "
        "(%.1f s wall with start-up)\n",
        scipy_cpu, Median(scipy_err), scipy_wall);
    std::printf(
        "  ratio: labial %.1fx faster; fit error no worse than scipy's on %zu of %zu, within 0.1 "
        "%% of range on %zu (labial's Huber loss and flat fits do not minimise the plain RMS)\n",
        scipy_cpu / fit_cpu, better, comparable, close);
  } else {
    std::printf(
        "  scipy baseline not run (%s exited %d, %zu results for %zu transitions; needs "
        "python3-scipy)\n",
        python.c_str(), rc, scipy_err.size(), samples.size());
  }
  // The lines scripts/bench.sh gathers: name | labial | baseline | ratio | goal | status.
  std::printf(
      "RESULT|training on the paper corpus, paper's model, load + model selection + train (wall "
      "s)|%.2f s|goal 10 s|%.2f of the goal|< 10 s|%s\n",
      paper_total, paper_total / 10.0, paper_total < 10.0 ? "met" : "MISSED");
  std::printf(
      "RESULT|training on the paper corpus, all three models and auto, as labial train (wall "
      "s)|%.2f s|goal 15 s|%.2f of the goal|< 15 s|%s\n",
      total, total / 15.0, total < 15.0 ? "met" : "MISSED");
  if (rc == 0 && scipy_err.size() == samples.size()) {
    std::printf(
        "RESULT|sigmoid fits of %zu transitions (CPU s)|%.3f s|scipy curve_fit %.2f s|%.1fx|"
        "faster than scipy|%s\n",
        samples.size(), fit_cpu, scipy_cpu, scipy_cpu / fit_cpu,
        scipy_cpu > fit_cpu ? "met" : "MISSED");
  }
  std::filesystem::remove_all(tmp);
  return 0;
}
