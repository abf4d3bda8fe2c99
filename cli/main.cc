// labial: one program, a subcommand per stage. Exit codes: 0 done, 1 failed on the data, 2 usage.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <cstdio>
#include <exception>
#include <string>

#include "cli/command.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/log.h"

namespace {

constexpr int kExitDone = 0;
constexpr int kExitDataFailure = 1;
constexpr int kExitUsage = 2;

void SetUpLogging(const std::string& level) {
  auto logger = std::make_shared<spdlog::logger>(
      "labial", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  logger->set_pattern("%^[%l]%$ %v");
  logger->set_level(spdlog::level::from_str(level));
  labial::SetLogger(std::move(logger));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "labial: a speaker's labial coarticulation, from a stereo marker corpus to lip and jaw\n"
      "trajectories (Robert, Laprie & Bonneau, Interspeech 2007)."};
  app.set_version_flag("--version", std::string("labial ") + labial::Version());
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "Logging: trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.require_subcommand(1);
  // Logging is set before any subcommand callback runs.
  app.parse_complete_callback([&log_level] { SetUpLogging(log_level); });
  labial::cli::AddAllCommands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitDone : kExitUsage;
  } catch (const labial::UsageError& e) {
    std::fprintf(stderr, "labial: %s\n", e.what());
    return kExitUsage;
  }

  auto action = labial::cli::TakeDeferred();
  if (!action) {
    std::fprintf(stderr, "labial: nothing to do (see --help)\n");
    return kExitUsage;
  }
  try {
    action();
  } catch (const labial::UsageError& e) {
    std::fprintf(stderr, "labial: %s\n", e.what());
    return kExitUsage;
  } catch (const labial::DataError& e) {
    std::fprintf(stderr, "labial: error: %s\n", e.what());
    return kExitDataFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "labial: error: %s\n", e.what());
    return kExitDataFailure;
  }
  return kExitDone;
}
