#ifndef LABIAL_CLI_COMMAND_H_
#define LABIAL_CLI_COMMAND_H_

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>

#include "core/progress.h"

namespace labial::cli {

// The command line is a table of subcommands. Each `*_command.cc` in this folder registers its own
// with LABIAL_REGISTER_COMMAND; its setup function adds the subcommand to `app`, binds flags to a
// local struct, and calls Defer() with the action to run after parsing. The action copies the
// flags into the library's Options struct (the only place flags and Options meet), calls the
// library, and prints results. It throws DataError for bad data (exit 1) and UsageError for
// contradicting options (exit 2).
using CommandSetup = void (*)(CLI::App& app);

struct CommandRegistration {
  // `order` sorts the subcommands in --help: pipeline order, 10 apart.
  CommandRegistration(int order, CommandSetup setup);
};

#define LABIAL_REGISTER_COMMAND(order, setup) \
  static const ::labial::cli::CommandRegistration labial_command_registration_##setup(order, setup)

// Every registered setup, sorted by order.
void AddAllCommands(CLI::App& app);

// Makes `action` the work to run once parsing succeeded (call from a subcommand's callback, or
// use DeferOn).
void Defer(std::function<void()> action);
// sub->callback that defers `action`.
void DeferOn(CLI::App* sub, std::function<void()> action);
// The deferred action, or an empty function when no subcommand chose one.
std::function<void()> TakeDeferred();

// A progress bar on stderr (when it is a terminal; a line per 10 % otherwise), or nothing when
// the log level is above info. Thread-safe.
std::unique_ptr<Progress> MakeProgressBar();

}  // namespace labial::cli

#endif  // LABIAL_CLI_COMMAND_H_
