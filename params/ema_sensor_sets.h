#ifndef LABIAL_PARAMS_EMA_SENSOR_SETS_H_
#define LABIAL_PARAMS_EMA_SENSOR_SETS_H_

// EMA sensor sets: which sensors give which labial parameter, read from a YAML file
// (data/ema/sensor_sets.yaml, documented there). Any lab's sensor layout is one more entry.

#include <filesystem>
#include <string>
#include <vector>

#include "params/ema_import.h"
#include "params/labial_params.h"

namespace labial {

struct EmaSensorSet {
  std::string name;
  std::string description;
  std::vector<std::string> formats;  // "mat", "json"
  std::vector<std::string> require;  // sensors that must be present for the set to apply
  ParamDefinitions params;           // nullopt: unavailable with this set
};

// Reads a sensor-set file. Throws DataError naming the file and line on malformed YAML, unknown
// keys or parameters, bad axes, definitions failing ParamDefinition::Problem().
std::vector<EmaSensorSet> LoadEmaSensorSets(const std::filesystem::path& path);
// The project's own file: DataFile("ema/sensor_sets.yaml").
std::vector<EmaSensorSet> DefaultEmaSensorSets();

// The set named `name` when not empty, else the first whose formats include the recording's and
// whose required sensors are all present. Throws DataError naming the recording's file when none
// applies (listing the sensors found).
const EmaSensorSet& ChooseSensorSet(const std::vector<EmaSensorSet>& sets,
                                    const EmaRecording& recording, const std::string& name = "");

}  // namespace labial

#endif  // LABIAL_PARAMS_EMA_SENSOR_SETS_H_
