#ifndef LABIAL_PYTHON_LOGGING_BRIDGE_H_
#define LABIAL_PYTHON_LOGGING_BRIDGE_H_

// labial's log and progress in Python's `logging`: an spdlog sink that hands every message to the
// logger "labial" (holding the GIL only while it does), and a Progress that logs a line per tenth
// of a task, as the command line does when stderr is not a terminal.

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>

#include <pybind11/pybind11.h>

#include "core/progress.h"

namespace labial::python {

// Makes labial's logger forward to logging.getLogger("labial"). Call once, at import.
void InstallLoggingBridge(pybind11::module_& m);

// Sets the level of labial's logger from the effective level of the Python logger "labial", so
// that messages Python would drop are not even formatted. Call with the GIL held.
void SyncLogLevel();

// Progress as log lines ("fit: 40 % (36/90)") at info level. Thread-safe; needs no GIL itself.
class LoggingProgress : public Progress {
 public:
  void Start(std::string_view task, std::size_t total) override;
  void Advance(std::size_t steps) override;
  void Finish() override;

 private:
  std::mutex mutex_;
  std::string task_;
  std::size_t total_ = 0;
  std::atomic<std::size_t> done_{0};
  std::atomic<int> tenths_logged_{0};
};

}  // namespace labial::python

#endif  // LABIAL_PYTHON_LOGGING_BRIDGE_H_
