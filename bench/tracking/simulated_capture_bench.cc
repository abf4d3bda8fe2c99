// Capture of a simulated corpus against its ground truth: issue 7's "demo corpus" figures.
//
//   simulated_capture_bench [--preset demo] [--seed 1] [--speaker spk_lookahead] [--dir DIR]
//                           [--threads N]
//
// Renders the corpus with the simulator (library call of `labial simulate --preset P --seed S
// --out DIR`; an existing DIR/manifest.yaml is reused), runs `labial capture` on it (RunCapture,
// calibration from the chessboard renders, not the true cameras) into DIR/capture (--force), and
// prints the 3D marker error (median, 95th percentile, mm), identity swaps, the share of
// marker-frames recovered, and the RMSE of LA, PR, ST, JA from the captured markers against the
// ground-truth parameters. See tracking/simulated_capture_eval.h and params/captured_params_eval.h
// for the definitions.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "params/captured_params_eval.h"
#include "simulator/simulate.h"
#include "tracking/capture_pipeline.h"
#include "tracking/simulated_capture_eval.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string preset = "demo", speaker = "spk_lookahead";
  std::uint64_t seed = 1;
  int threads = 0;
  fs::path dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--preset") {
      preset = value;
    } else if (flag == "--seed") {
      seed = std::stoull(value);
    } else if (flag == "--speaker") {
      speaker = value;
    } else if (flag == "--dir") {
      dir = value;
    } else if (flag == "--threads") {
      threads = std::stoi(value);
    } else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  if (dir.empty()) dir = fs::temp_directory_path() / ("labial_simcap_" + preset);
  try {
    const auto start = std::chrono::steady_clock::now();
    if (!fs::exists(dir / "manifest.yaml")) {
      labial::sim::SimulateOptions sim;
      sim.preset = preset;
      sim.speaker_file = labial::DataFile("speakers/" + speaker + ".yaml");
      sim.seed = seed;
      sim.out_dir = dir;
      sim.threads = threads;
      const labial::sim::SimulateSummary s = labial::sim::Simulate(sim, nullptr);
      std::printf("simulated: %s\n", s.BriefReport().c_str());
    } else {
      std::printf("reusing the corpus in %s\n", dir.string().c_str());
    }
    const double sim_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const labial::Manifest manifest = labial::LoadManifest(dir / "manifest.yaml");
    labial::CaptureRunOptions options;
    options.threads = threads;
    options.force = true;
    options.capture.detection = labial::DetectionOptionsFromManifest(manifest.detection);
    options.capture.recording.rate_hz = manifest.rate_hz;
    const auto cap_start = std::chrono::steady_clock::now();
    const labial::CaptureRunSummary run =
        labial::RunCapture(manifest, dir / "capture", options, nullptr);
    const double cap_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - cap_start).count();
    std::printf("%s", run.FullReport().c_str());
    labial::testing::SimulatedCaptureScore score;
    labial::testing::CapturedParamsScore params;
    for (const labial::ItemCaptureSummary& item : run.items) {
      if (item.failed) continue;
      const fs::path ours = dir / "capture" / (item.item_id + ".h5");
      const fs::path truth = dir / "truth" / (item.item_id + ".h5");
      labial::testing::ScoreCapturedItem(item.item_id, ours, truth, &score);
      labial::testing::ScoreCapturedParams(manifest, item.item_id, ours, truth, &params);
    }
    std::printf(
        "preset %s seed %llu: %d items scored (%d failed); simulate %.1f s, capture %.1f s\n"
        "3D marker error (world frame): median %.3f mm, 95th percentile %.3f mm\n"
        "3D marker error (head frame): median %.3f mm, 95th percentile %.3f mm\n"
        "marker-frames recovered: %ld of %ld (%.2f %%)\n"
        "identity swaps: %ld marker-frames in %d events (goal 0)\n"
        "params RMSE vs ground truth (goal < 0.2 mm): LA %.3f PR %.3f ST %.3f JA %.3f mm\n",
        preset.c_str(), static_cast<unsigned long long>(seed), score.items, run.failed, sim_s,
        cap_s, score.Percentile(0.5), score.Percentile(0.95), score.HeadPercentile(0.5),
        score.HeadPercentile(0.95), score.recovered_marker_frames, score.truth_marker_frames,
        100.0 * score.Recovered(), score.swapped_marker_frames, score.swap_events,
        params.ParamRmse(0), params.ParamRmse(1), params.ParamRmse(2), params.ParamRmse(3));
    for (const std::string& swap : score.swaps) std::printf("  swap: %s\n", swap.c_str());
    // The lines scripts/bench.sh gathers: what | labial | baseline | ratio | goal | status.
    double worst = 0.0;
    for (int p = 0; p < 4; ++p) worst = std::max(worst, params.ParamRmse(p));
    std::printf(
        "RESULT|captured %s corpus: worst of LA PR ST JA RMSE (mm)|%.3f mm|ground truth|-|"
        "< 0.2 mm|%s\n",
        preset.c_str(), worst, worst < 0.2 ? "met" : "MISSED");
    std::printf(
        "RESULT|captured %s corpus: identity swaps (marker-frames)|%ld|ground truth|-|0|%s\n",
        preset.c_str(), score.swapped_marker_frames,
        score.swapped_marker_frames == 0 ? "met" : "MISSED");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simulated_capture_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
