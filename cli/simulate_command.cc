// labial simulate: a simulated stereo corpus with ground truth at every stage.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/command.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "simulator/simulate.h"
#include "simulator/speaker.h"

namespace labial::cli {
namespace {

struct SimulateFlags {
  std::string preset = "tiny";
  std::string speaker = "spk_lookahead.yaml";
  std::string model;         // empty: the speaker file's
  std::string strategy;      // empty: the speaker file's
  double closure_mm = -1.0;  // < 0: the speaker file's
  std::uint64_t seed = 1;
  std::string out;
  bool no_render = false;
  int threads = 0;
  double occlusion = 0.3;
  double drop_frames = 0.0;
  double noise_sd = 2.0;
  int width = 640;
  int height = 480;
  double focal_px = 1500.0;
  std::string board = "9x6";
  double square_mm = 15.0;
  int poses = 15;
};

// A speaker file as given, or else by name in the data folder's speakers/.
std::filesystem::path ResolveSpeaker(const std::string& name) {
  const std::filesystem::path given(name);
  if (std::filesystem::exists(given)) return given;
  const std::filesystem::path in_data = DataDir() / "speakers" / given;
  if (std::filesystem::exists(in_data)) return in_data;
  const std::filesystem::path with_ext = DataDir() / "speakers" / (name + ".yaml");
  if (std::filesystem::exists(with_ext)) return with_ext;
  throw DataError(given, "",
                  "no such speaker file (nor in " + (DataDir() / "speakers").string() + ")");
}

void SetSpeakerOverrides(const SimulateFlags& flags, sim::SimulateOptions* options) {
  if (!flags.model.empty()) {
    sim::SpeakerModel model;
    if (!sim::ParseSpeakerModel(flags.model, &model)) {
      throw UsageError("--model " + flags.model + ": ta, ohman or gestural");
    }
    options->model = model;
  }
  if (!flags.strategy.empty()) {
    sim::Strategy strategy;
    if (!sim::ParseStrategy(flags.strategy, &strategy)) {
      throw UsageError("--strategy " + flags.strategy + ": look_ahead, time_locked, expansionist");
    }
    options->strategy = strategy;
  }
  if (flags.closure_mm >= 0) options->marker_distance_at_closure_mm = flags.closure_mm;
}

void SetupSimulate(CLI::App& app) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Generate a simulated corpus: a synthetic speaker's articulation (target approximation, "
      "Öhman's numerical model or a task-dynamics gestural score), painted face markers, a "
      "calibrated stereo rig at 120 Hz, rendered images and "
      "chessboard images, TextGrids, ground truth in HDF5 and the manifest");
  sub->add_option("--preset", flags->preset,
                  "tiny (unit tests), demo (the main job), paper (the full design)")
      ->capture_default_str();
  sub->add_option("--speaker", flags->speaker,
                  "Speaker YAML file, or the name of one in the data folder's speakers/ "
                  "(spk_lookahead, spk_timelocked, spk_expansionist, spk_ohman, spk_gestural)")
      ->capture_default_str();
  sub->add_option("--model", flags->model,
                  "Articulatory model, overriding the speaker file's `model`: ta (target "
                  "approximation), ohman (Öhman's vowel-to-vowel movement with superimposed "
                  "consonants), gestural (task-dynamics gestural score)")
      ->check(CLI::IsMember({"ta", "ohman", "gestural"}));
  sub->add_option("--strategy", flags->strategy,
                  "Anticipation strategy, overriding the speaker file's `strategy`")
      ->check(CLI::IsMember({"look_ahead", "time_locked", "expansionist"}));
  sub->add_option("--closure-mm", flags->closure_mm,
                  "Distance of the LA lip markers at lip contact, mm, overriding the speaker "
                  "file's (0: inner lip markers that meet; ~10: painted outer-lip markers); every "
                  "LA target moves with it, the lip gaps stay")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", flags->seed, "Random seed: the same seed gives the same bytes")
      ->capture_default_str();
  sub->add_option("--out", flags->out, "Corpus folder to write")->required();
  sub->add_flag(
      "--no-render", flags->no_render,
      "No images: items are recorded as ground-truth tracks (manifest `tracks:` entries)");
  sub->add_option("--threads", flags->threads,
                  "Worker threads (0: all cores); the output does not depend on it")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--occlusion", flags->occlusion,
                  "Probability per item and lip corner of an occlusion in one camera")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--drop-frames", flags->drop_frames,
                  "Probability per frame and camera of a dropped (repeated) frame")
      ->check(CLI::Range(0.0, 0.49))
      ->capture_default_str();
  sub->add_option("--noise", flags->noise_sd, "Sensor noise, 8-bit levels (0: noise-free)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--width", flags->width, "Image width, px")
      ->check(CLI::Range(64, 8192))
      ->capture_default_str();
  sub->add_option("--height", flags->height, "Image height, px")
      ->check(CLI::Range(64, 8192))
      ->capture_default_str();
  sub->add_option("--focal", flags->focal_px, "Focal length, px")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--board", flags->board, "Chessboard inner corners COLSxROWS")
      ->capture_default_str();
  sub->add_option("--square", flags->square_mm, "Chessboard square, mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--poses", flags->poses, "Chessboard poses")
      ->check(CLI::Range(3, 100))
      ->capture_default_str();
  DeferOn(sub, [flags] {
    sim::SimulateOptions options;
    options.preset = flags->preset;
    options.speaker_file = ResolveSpeaker(flags->speaker);
    SetSpeakerOverrides(*flags, &options);
    options.seed = flags->seed;
    options.out_dir = flags->out;
    options.render = !flags->no_render;
    options.threads = flags->threads;
    options.corner_occlusion_probability = flags->occlusion;
    options.drop_frame_probability = flags->drop_frames;
    options.render_options.noise_sd = flags->noise_sd;
    options.rig.width = flags->width;
    options.rig.height = flags->height;
    options.rig.focal_px = flags->focal_px;
    int cols = 0, rows = 0;
    char x = 0;
    if (std::sscanf(flags->board.c_str(), "%d%c%d", &cols, &x, &rows) != 3 ||
        (x != 'x' && x != 'X')) {
      throw UsageError("--board expects COLSxROWS inner corners, e.g. 9x6, not '" + flags->board +
                       "'");
    }
    options.board.cols = cols;
    options.board.rows = rows;
    options.board.square_mm = flags->square_mm;
    options.board.poses = flags->poses;
    if (!options.Check())
      throw UsageError("simulate: inconsistent options (board must not be square)");
    auto progress = MakeProgressBar();
    const sim::SimulateSummary summary = sim::Simulate(options, progress.get());
    std::printf("%s\n", summary.BriefReport().c_str());
  });
}

}  // namespace

LABIAL_REGISTER_COMMAND(30, SetupSimulate);

}  // namespace labial::cli
