#ifndef LABIAL_CORE_LOG_H_
#define LABIAL_CORE_LOG_H_

#include <spdlog/spdlog.h>

namespace labial {

// The project's one logger. Libraries log through it and never write to stdout; the command line
// configures its sinks and level in main. Until then it logs warnings and errors to stderr.
spdlog::logger& Log();

// Replaces the logger (the command line does this once, before any work starts).
void SetLogger(std::shared_ptr<spdlog::logger> logger);

}  // namespace labial

#endif  // LABIAL_CORE_LOG_H_
