#include "python/logging_bridge.h"

#include <algorithm>
#include <memory>

#include <spdlog/details/null_mutex.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include "core/log.h"

namespace labial::python {
namespace {

namespace py = pybind11;

// False once the interpreter is shutting down: messages are dropped from then on.
std::atomic<bool>& PythonAlive() {
  static std::atomic<bool> alive{false};
  return alive;
}

int PythonLevel(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
      return 5;
    case spdlog::level::debug:
      return 10;
    case spdlog::level::info:
      return 20;
    case spdlog::level::warn:
      return 30;
    case spdlog::level::err:
      return 40;
    default:
      return 50;
  }
}

// The GIL is the sink's lock: no mutex of its own, so that a thread waiting for the GIL never
// holds a lock another thread holding the GIL could want.
class PythonLoggingSink : public spdlog::sinks::base_sink<spdlog::details::null_mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (!PythonAlive().load()) return;
    const std::string text(msg.payload.data(), msg.payload.size());
    py::gil_scoped_acquire gil;
    if (!PythonAlive().load()) return;
    // A message must never turn into an exception in the C++ caller: errors of the handlers are
    // reported by Python and dropped here.
    try {
      py::module_::import("logging").attr("getLogger")("labial").attr("log")(PythonLevel(msg.level),
                                                                             text);
    } catch (py::error_already_set& e) {
      e.discard_as_unraisable("labial log message");
    }
  }
  void flush_() override {}
};

}  // namespace

void InstallLoggingBridge(py::module_& m) {
  PythonAlive() = true;
  auto logger = std::make_shared<spdlog::logger>("labial", std::make_shared<PythonLoggingSink>());
  SetLogger(logger);
  SyncLogLevel();
  py::module_::import("atexit").attr("register")(py::cpp_function([] { PythonAlive() = false; }));
}

void SyncLogLevel() {
  const int level = py::module_::import("logging")
                        .attr("getLogger")("labial")
                        .attr("getEffectiveLevel")()
                        .cast<int>();
  spdlog::level::level_enum spd = spdlog::level::critical;
  if (level < 10) {
    spd = spdlog::level::trace;
  } else if (level < 20) {
    spd = spdlog::level::debug;
  } else if (level < 30) {
    spd = spdlog::level::info;
  } else if (level < 40) {
    spd = spdlog::level::warn;
  } else if (level < 50) {
    spd = spdlog::level::err;
  }
  Log().set_level(spd);
}

void LoggingProgress::Start(std::string_view task, std::size_t total) {
  std::lock_guard lock(mutex_);
  task_ = std::string(task);
  total_ = total;
  done_ = 0;
  tenths_logged_ = 0;
  if (total > 0) {
    Log().info("{}: {} steps", task_, total);
  } else {
    Log().info("{}", task_);
  }
}

void LoggingProgress::Advance(std::size_t steps) {
  const std::size_t done = done_ += steps;
  if (total_ == 0) return;
  const int tenths = static_cast<int>(10 * std::min(done, total_) / total_);
  int logged = tenths_logged_.load();
  while (tenths > logged) {
    if (tenths_logged_.compare_exchange_weak(logged, tenths)) {
      std::lock_guard lock(mutex_);
      Log().info("{}: {} % ({}/{})", task_, 10 * tenths, done, total_);
      return;
    }
  }
}

void LoggingProgress::Finish() {
  std::lock_guard lock(mutex_);
  Log().info("{}: done", task_);
}

}  // namespace labial::python
