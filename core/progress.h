#ifndef LABIAL_CORE_PROGRESS_H_
#define LABIAL_CORE_PROGRESS_H_

#include <cstddef>
#include <string_view>

namespace labial {

// Progress of a long stage, reported by library code and shown by the command line as a progress
// bar (cli/progress_bar.h). Implementations must be thread-safe: items are processed in parallel.
// Library functions take a `Progress*` that may be null; they never own it.
class Progress {
 public:
  virtual ~Progress() = default;
  // A new task of `total` steps (0 when unknown).
  virtual void Start(std::string_view task, std::size_t total) = 0;
  virtual void Advance(std::size_t steps = 1) = 0;
  virtual void Finish() = 0;
};

// Null-safe helpers so that library code reads `ReportStart(progress, "fit", n)`.
inline void ReportStart(Progress* progress, std::string_view task, std::size_t total) {
  if (progress != nullptr) progress->Start(task, total);
}
inline void ReportAdvance(Progress* progress, std::size_t steps = 1) {
  if (progress != nullptr) progress->Advance(steps);
}
inline void ReportFinish(Progress* progress) {
  if (progress != nullptr) progress->Finish();
}

}  // namespace labial

#endif  // LABIAL_CORE_PROGRESS_H_
