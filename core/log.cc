#include "core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <atomic>
#include <mutex>

namespace labial {
namespace {

std::mutex& LoggerMutex() {
  static std::mutex mutex;
  return mutex;
}

std::shared_ptr<spdlog::logger>& LoggerSlot() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto made = std::make_shared<spdlog::logger>(
        "labial", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    made->set_level(spdlog::level::warn);
    return made;
  }();
  return logger;
}

}  // namespace

spdlog::logger& Log() {
  std::lock_guard lock(LoggerMutex());
  return *LoggerSlot();
}

void SetLogger(std::shared_ptr<spdlog::logger> logger) {
  std::lock_guard lock(LoggerMutex());
  LoggerSlot() = std::move(logger);
}

}  // namespace labial
