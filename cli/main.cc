// labial: one program, a subcommand per stage. Exit codes: 0 done, 1 failed on the data, 2 usage.
#include <cstdio>
#include <exception>
#include <mutex>
#include <set>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "cli/command.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/log.h"

namespace {

constexpr int kExitDone = 0;
constexpr int kExitDataFailure = 1;
constexpr int kExitUsage = 2;

// Info and warning lines said once: a line repeated word for word (a training's remark made
// again for every fold and candidate of a model selection) is passed on at debug level, so shown
// only with --log-level debug or trace. Errors always pass.
class RepeatsAtDebugSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  RepeatsAtDebugSink(std::shared_ptr<spdlog::sinks::sink> out, bool show_debug)
      : out_(std::move(out)), show_debug_(show_debug) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (msg.level == spdlog::level::info || msg.level == spdlog::level::warn) {
      constexpr std::size_t kMaxRemembered = 100000;
      std::string key(msg.payload.data(), msg.payload.size());
      key += static_cast<char>('0' + msg.level);
      if (seen_.count(key)) {
        if (!show_debug_) return;
        spdlog::details::log_msg repeat = msg;
        repeat.level = spdlog::level::debug;
        out_->log(repeat);
        return;
      }
      if (seen_.size() < kMaxRemembered) seen_.insert(std::move(key));
    }
    out_->log(msg);
  }
  void flush_() override { out_->flush(); }

 private:
  std::shared_ptr<spdlog::sinks::sink> out_;
  bool show_debug_;
  std::set<std::string> seen_;
};

void SetUpLogging(const std::string& level) {
  const spdlog::level::level_enum parsed = spdlog::level::from_str(level);
  auto out = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  out->set_pattern("%^[%l]%$ %v");
  auto logger = std::make_shared<spdlog::logger>(
      "labial", std::make_shared<RepeatsAtDebugSink>(out, parsed <= spdlog::level::debug));
  logger->set_level(parsed);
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
