#include "cli/command.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/log.h"

namespace labial::cli {
namespace {

std::vector<std::pair<int, CommandSetup>>& Registry() {
  static std::vector<std::pair<int, CommandSetup>> registry;
  return registry;
}

std::function<void()>& DeferredSlot() {
  static std::function<void()> action;
  return action;
}

class ProgressBar final : public Progress {
 public:
  void Start(std::string_view task, std::size_t total) override {
    std::lock_guard lock(mutex_);
    task_ = std::string(task);
    total_ = total;
    done_ = 0;
    last_decile_ = -1;
    started_ = std::chrono::steady_clock::now();
    DrawLocked(false);
  }
  void Advance(std::size_t steps) override {
    std::lock_guard lock(mutex_);
    done_ += steps;
    DrawLocked(false);
  }
  void Finish() override {
    std::lock_guard lock(mutex_);
    if (total_ > 0) done_ = total_;
    DrawLocked(true);
  }

 private:
  void DrawLocked(bool finished) {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    if (total_ == 0) {
      if (finished) std::fprintf(stderr, "%s: done, %zu in %.1f s\n", task_.c_str(), done_, seconds);
      return;
    }
    const double fraction = std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_));
    if (tty) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(fraction * kWidth);
      std::fprintf(stderr, "\r%-24.24s [%s%s] %zu/%zu %5.1f s", task_.c_str(),
                   std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(),
                   done_, total_, seconds);
      if (finished) std::fputc('\n', stderr);
      std::fflush(stderr);
      return;
    }
    const int decile = static_cast<int>(fraction * 10);
    if (decile != last_decile_ || finished) {
      last_decile_ = decile;
      if (finished || decile > 0) {
        std::fprintf(stderr, "%s: %zu/%zu (%.1f s)\n", task_.c_str(), done_, total_, seconds);
      }
    }
  }

  std::mutex mutex_;
  std::string task_;
  std::size_t total_ = 0;
  std::size_t done_ = 0;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace

CommandRegistration::CommandRegistration(int order, CommandSetup setup) {
  Registry().emplace_back(order, setup);
}

void AddAllCommands(CLI::App& app) {
  auto registry = Registry();
  std::stable_sort(registry.begin(), registry.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [order, setup] : registry) setup(app);
}

void Defer(std::function<void()> action) { DeferredSlot() = std::move(action); }

void DeferOn(CLI::App* sub, std::function<void()> action) {
  sub->callback([action = std::move(action)] { Defer(action); });
}

std::function<void()> TakeDeferred() { return std::exchange(DeferredSlot(), {}); }

std::unique_ptr<Progress> MakeProgressBar() {
  if (Log().level() > spdlog::level::info) return nullptr;
  return std::make_unique<ProgressBar>();
}

}  // namespace labial::cli
