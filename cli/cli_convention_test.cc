// One convention on the command line, checked over the whole app as `labial` builds it (every
// registered command, cli::AddAllCommands): a subcommand that writes an output takes it as
// `--out FILE|DIR`, and no positional argument is an output. The commands are enumerated, never
// listed here, so that a subcommand added later is checked too.

#include <algorithm>
#include <regex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <gtest/gtest.h>

#include "cli/command.h"

namespace labial::cli {
namespace {

// What an output option's description says (CLI11 keeps it): "File to write", "Output folder".
bool DescribesAnOutput(const CLI::Option& option) {
  static const std::regex output(
      R"((^|\W)(to write|output (file|folder|directory|csv))\b|^output\b)", std::regex::icase);
  return std::regex_search(option.get_description(), output);
}

bool NamedAsAnOutput(const CLI::Option& option) {
  static const std::regex name(R"(^(out|output|dest|out_?dir|output_?dir|out_?file)$)",
                               std::regex::icase);
  for (const std::string& n : option.get_lnames()) {
    if (n != "out" && std::regex_match(n, name)) return true;
  }
  return std::regex_match(option.get_name(true, false), name) && option.get_positional();
}

// The convention's breaches in `sub` and below, one line each ("export c3d: ...").
void Check(const CLI::App& sub, const std::string& path, std::vector<std::string>* breaches) {
  bool writes = false;
  bool has_out = false;
  for (const CLI::Option* option : sub.get_options()) {
    const bool positional =
        option->get_positional() && option->get_lnames().empty() && option->get_snames().empty();
    const bool output = DescribesAnOutput(*option) || NamedAsAnOutput(*option);
    if (positional && output) {
      breaches->push_back(path + ": positional output " + option->get_name(true, false) + " (\"" +
                          option->get_description() + "\"): take it as --out");
    } else if (!positional && NamedAsAnOutput(*option)) {
      breaches->push_back(path + ": output flag " + option->get_name() + ": spell it --out");
    }
    writes = writes || output;
    for (const std::string& n : option->get_lnames()) has_out = has_out || n == "out";
  }
  if (writes && !has_out) breaches->push_back(path + ": writes an output but has no --out");
  for (const CLI::App* child : sub.get_subcommands([](const CLI::App*) { return true; })) {
    Check(*child, path.empty() ? child->get_name() : path + " " + child->get_name(), breaches);
  }
}

std::vector<std::string> Breaches(const CLI::App& app) {
  std::vector<std::string> breaches;
  Check(app, "", &breaches);
  return breaches;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

// Walks the subcommands recursively, so collects the leaves of the tree ("export c3d").
void Leaves(const CLI::App& app, const std::string& path, std::vector<std::string>* leaves) {
  const auto children = app.get_subcommands([](const CLI::App*) { return true; });
  if (children.empty() && !path.empty()) leaves->push_back(path);
  for (const CLI::App* child : children) {
    Leaves(*child, path.empty() ? child->get_name() : path + " " + child->get_name(), leaves);
  }
}

TEST(CommandLine, EveryOutputIsTakenAsOut) {
  CLI::App app;
  AddAllCommands(app);
  std::vector<std::string> leaves;
  Leaves(app, "", &leaves);
  // The walk reaches nested subcommands, and the tree is the program's (a few known ones).
  for (const char* known : {"export c3d", "import c3d", "capture", "run", "smooth"}) {
    EXPECT_NE(std::find(leaves.begin(), leaves.end(), known), leaves.end()) << known;
  }
  EXPECT_GT(leaves.size(), 15u) << Joined(leaves);
  const std::vector<std::string> breaches = Breaches(app);
  EXPECT_TRUE(breaches.empty()) << Joined(breaches);
}

// The check finds what it must: a positional output, an output flag spelled otherwise, a
// subcommand that writes without --out; and passes the convention itself.
TEST(CommandLine, TheCheckFindsEachBreach) {
  std::string in, out;
  CLI::App good;
  CLI::App* convert = good.add_subcommand("convert");
  convert->add_option("IN", in, "Input file");
  convert->add_option("--out", out, "File to write");
  convert->add_option("--report", out, "Also write a report to this file");
  EXPECT_TRUE(Breaches(good).empty()) << Joined(Breaches(good));

  CLI::App positional;
  CLI::App* exporter = positional.add_subcommand("export")->add_subcommand("trc");
  exporter->add_option("TRACKS", in, "Track file");
  exporter->add_option("OUT", out, "File to write");
  ASSERT_EQ(Breaches(positional).size(), 2u) << Joined(Breaches(positional));
  EXPECT_NE(Breaches(positional)[0].find("export trc: positional output OUT"), std::string::npos);

  CLI::App described;
  described.add_subcommand("smooth")->add_option("RESULT", out, "Output CSV (same times)");
  EXPECT_EQ(Breaches(described).size(), 2u) << Joined(Breaches(described));

  CLI::App spelled;
  spelled.add_subcommand("run")->add_option("--output", out, "Folder");
  EXPECT_EQ(Breaches(spelled).size(), 2u) << Joined(Breaches(spelled));
}

}  // namespace
}  // namespace labial::cli
