// labial live --refset speaker.h5 [--lang fr] [--rate 120] [--model auto]: timed phones in as
//   JSON lines on stdin, frames out as JSON lines on stdout as soon as they are due, provisional
//   until no later phone can change them, then final and equal to `labial synth --model M` of the
//   same phones (synthesis/live_stream.h has the protocol). stdout is flushed after each batch of
//   input.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include "cli/command.h"
#include "core/error.h"
#include "core/log.h"
#include "core/phonetics/inventory.h"
#include "synthesis/live_stream.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "training/reference_set.h"

namespace labial::cli {
namespace {

struct LiveFlags {
  std::string refset, lang;
  double rate_hz = SynthesisOptions().rate_hz;
  std::string model = "auto";  // as `labial synth --model`
};

void WriteOut(const std::string& text) {
  if (text.empty()) return;
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    throw DataError("stdout", "", fmt::format("cannot write the frames: {}", std::strerror(errno)));
  }
}

// Reads stdin as it comes: each read's complete lines are one batch, after which the due frames
// are written and flushed. Stops after end_of_input.
void RunLive(LiveStream* live) {
  std::string pending;
  std::string out;
  std::size_t line_number = 0;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = ::read(STDIN_FILENO, buffer, sizeof(buffer));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw DataError("stdin", "", fmt::format("cannot read: {}", std::strerror(errno)));
    if (got == 0) {
      if (!pending.empty()) live->ReadLine(pending, ++line_number);
      if (!live->ended()) {
        throw DataError("stdin", fmt::format("line {}", line_number + 1),
                        "the input ended without {\"end_of_input\": true}: expected it last");
      }
      break;
    }
    pending.append(buffer, static_cast<std::size_t>(got));
    std::size_t begin = 0;
    for (std::size_t nl; (nl = pending.find('\n', begin)) != std::string::npos; begin = nl + 1) {
      live->ReadLine(std::string_view(pending).substr(begin, nl - begin), ++line_number);
    }
    pending.erase(0, begin);
    out.clear();
    live->WriteDue(&out);
    WriteOut(out);
    if (live->ended()) {
      if (!pending.empty()) live->ReadLine(pending, ++line_number);
      break;
    }
  }
  out.clear();
  live->WriteDue(&out);
  WriteOut(out);
  Log().info("live: {} final frames, {} provisional", live->final_frames(),
             live->provisional_frames());
}

void SetupLive(CLI::App& app) {
  auto f = std::make_shared<LiveFlags>();
  CLI::App* sub = app.add_subcommand(
      "live",
      "Timed phones in on stdin (JSON lines), frames out on stdout as they become due, "
      "provisional until no later phone can change them, then final (final frames equal "
      "`labial synth --model M` of the same phones)");
  sub->add_option("--refset", f->refset, "The speaker's reference set (HDF5, `labial train`)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--lang", f->lang, "Language of the phones (default: the reference set's)");
  sub->add_option("--rate", f->rate_hz, "Frames per second written on stdout, Hz")
      ->capture_default_str();
  sub->add_option("--model", f->model,
                  "Synthesis model, as `labial synth --model`: paper, dominance, window, or auto "
                  "(per parameter the model the reference set chose in training)")
      ->check(CLI::IsMember({"paper", "dominance", "window", "auto"}))
      ->capture_default_str();
  DeferOn(sub, [f] {
    SynthesisOptions options;
    options.rate_hz = f->rate_hz;
    if (!options.Check()) throw UsageError("--rate must be > 0");
    const ReferenceSet refset = ReadReferenceSet(f->refset);
    std::string lang = f->lang;
    if (lang.empty()) lang = refset.metadata.language.empty() ? "fr" : refset.metadata.language;
    const Inventory inventory = Inventory::Load(lang);
    ModelRequest request = ModelRequest::kAuto;
    if (!ParseModelRequest(f->model, &request)) {
      throw UsageError("--model " + f->model + ": paper, dominance, window or auto");
    }
    const Synthesizer synthesizer(refset, inventory, options);
    LiveStream live(synthesizer, inventory, request);
    Log().info("live: models {}", live.models().Describe());
    RunLive(&live);
  });
}

}  // namespace

LABIAL_REGISTER_COMMAND(82, SetupLive);

}  // namespace labial::cli
