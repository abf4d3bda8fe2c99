#ifndef LABIAL_CLI_LAB_UNITS_OPTION_H_
#define LABIAL_CLI_LAB_UNITS_OPTION_H_

// --lab-units seconds|htk|auto, for every command that reads annotations given on its command line
// (annotation check/convert, synth --in). core/annotation/annotation.h says how `auto` decides.

#include <string>

#include <CLI/CLI.hpp>

#include "core/annotation/annotation.h"
#include "core/error.h"

namespace labial::cli {

inline CLI::Option* AddLabUnitsOption(CLI::App* sub, std::string* units) {
  return sub
      ->add_option("--lab-units", *units,
                   "Time units of .lab files: seconds, htk (100 ns units), or auto (a fraction "
                   "means seconds, so do integers all below 10000; the log says which)")
      ->check(CLI::IsMember({"auto", "seconds", "htk"}))
      ->capture_default_str();
}

inline AnnotationReadOptions ReadOptionsFromFlags(const std::string& lab_units) {
  AnnotationReadOptions options;
  if (!ParseLabUnits(lab_units, &options.lab_units)) {
    throw UsageError("--lab-units '" + lab_units + "': expected seconds, htk or auto");
  }
  return options;
}

}  // namespace labial::cli

#endif  // LABIAL_CLI_LAB_UNITS_OPTION_H_
