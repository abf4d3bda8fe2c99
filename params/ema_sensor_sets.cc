#include "params/ema_sensor_sets.h"

#include <algorithm>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"

namespace labial {
namespace {

std::string Line(const YAML::Node& node) { return LinePlace(node.Mark().line + 1); }

std::vector<std::string> Strings(const YAML::Node& node, const std::filesystem::path& path,
                                 const std::string& what) {
  if (!node.IsSequence()) throw DataError(path, Line(node), what + " must be a list of names");
  std::vector<std::string> out;
  for (const YAML::Node& n : node) {
    if (!n.IsScalar()) throw DataError(path, Line(n), what + " must be a list of names");
    out.push_back(n.as<std::string>());
  }
  return out;
}

ParamDefinition ParseDefinition(const YAML::Node& node, const std::filesystem::path& path) {
  if (!node.IsMap())
    throw DataError(path, Line(node), "a parameter must be {distance: ..} or {mean_of: ..}");
  ParamDefinition d;
  bool has_kind = false, has_deviation = false;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (key == "distance" || key == "mean_of") {
      if (has_kind) throw DataError(path, Line(kv.first), "give one of distance or mean_of");
      has_kind = true;
      d.kind =
          key == "distance" ? ParamDefinition::Kind::kDistance : ParamDefinition::Kind::kMeanOf;
      d.markers = Strings(v, path, key);
    } else if (key == "axis") {
      const std::string a = v.as<std::string>();
      std::string axis = a;
      d.axis_sign = 1;
      if (!axis.empty() && (axis[0] == '-' || axis[0] == '+')) {
        d.axis_sign = axis[0] == '-' ? -1 : 1;
        axis = axis.substr(1);
      }
      if (axis != "x" && axis != "y" && axis != "z") {
        throw DataError(path, Line(v), fmt::format("axis '{}' is not x, y, z, -x, -y or -z", a));
      }
      d.axis = axis[0] - 'x';
    } else if (key == "deviation") {
      try {
        d.deviation = v.as<bool>();
      } catch (const YAML::Exception&) {
        throw DataError(path, Line(v), "deviation must be true or false");
      }
      has_deviation = true;
    } else if (key == "scale") {
      try {
        d.scale = v.as<double>();
      } catch (const YAML::Exception&) {
        throw DataError(path, Line(v), "scale must be a number");
      }
    } else {
      throw DataError(
          path, Line(kv.first),
          fmt::format("unknown key '{}' (expected distance, mean_of, axis, deviation, scale)",
                      key));
    }
  }
  if (!has_kind) throw DataError(path, Line(node), "a parameter needs distance or mean_of");
  if (!has_deviation) d.deviation = d.kind == ParamDefinition::Kind::kMeanOf;
  if (const std::string p = d.Problem(); !p.empty()) throw DataError(path, Line(node), p);
  return d;
}

}  // namespace

std::vector<EmaSensorSet> LoadEmaSensorSets(const std::filesystem::path& path) {
  const std::string text = ReadFile(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw DataError(path, LinePlace(e.mark.line + 1), e.msg);
  }
  if (!root.IsMap() || !root["labial_ema_sensor_sets"]) {
    throw DataError(path, "", "not a sensor-set file (no 'labial_ema_sensor_sets: 1')");
  }
  if (root["labial_ema_sensor_sets"].as<int>(0) != 1) {
    throw DataError(path, Line(root["labial_ema_sensor_sets"]), "unsupported version (expected 1)");
  }
  const YAML::Node sets = root["sets"];
  if (!sets || !sets.IsSequence()) throw DataError(path, "", "expected a 'sets' list");
  std::vector<EmaSensorSet> out;
  for (const YAML::Node& s : sets) {
    if (!s.IsMap()) throw DataError(path, Line(s), "a set must be a map");
    EmaSensorSet set;
    for (const auto& kv : s) {
      const std::string key = kv.first.as<std::string>();
      if (key == "name") {
        set.name = kv.second.as<std::string>();
      } else if (key == "description") {
        set.description = kv.second.as<std::string>();
      } else if (key == "formats") {
        set.formats = Strings(kv.second, path, "formats");
      } else if (key == "require") {
        set.require = Strings(kv.second, path, "require");
      } else if (key == "params") {
        if (!kv.second.IsMap()) throw DataError(path, Line(kv.second), "params must be a map");
        for (const auto& pv : kv.second) {
          LabialParam p;
          const std::string pname = pv.first.as<std::string>();
          if (!ParseLabialParam(pname, &p)) {
            throw DataError(path, Line(pv.first),
                            fmt::format("unknown parameter '{}' (LA, PR, ST, JA)", pname));
          }
          set.params[static_cast<int>(p)] = ParseDefinition(pv.second, path);
        }
      } else {
        throw DataError(path, Line(kv.first), fmt::format("unknown key '{}'", key));
      }
    }
    if (set.name.empty()) throw DataError(path, Line(s), "a set needs a name");
    out.push_back(std::move(set));
  }
  return out;
}

std::vector<EmaSensorSet> DefaultEmaSensorSets() {
  return LoadEmaSensorSets(DataFile("ema/sensor_sets.yaml"));
}

const EmaSensorSet& ChooseSensorSet(const std::vector<EmaSensorSet>& sets,
                                    const EmaRecording& recording, const std::string& name) {
  const std::filesystem::path& file = recording.phones.source_file;
  if (!name.empty()) {
    for (const EmaSensorSet& s : sets) {
      if (s.name == name) return s;
    }
    throw DataError(file, "", fmt::format("no EMA sensor set named '{}'", name));
  }
  const auto& have = recording.sensors.names;
  for (const EmaSensorSet& s : sets) {
    if (std::find(s.formats.begin(), s.formats.end(), recording.format) == s.formats.end())
      continue;
    bool all = true;
    for (const std::string& r : s.require) {
      all = all && std::find(have.begin(), have.end(), r) != have.end();
    }
    if (all) return s;
  }
  std::string names;
  for (const std::string& n : have) names += (names.empty() ? "" : ", ") + n;
  throw DataError(file, "",
                  fmt::format("no EMA sensor set applies to a {} recording with sensors {}",
                              recording.format, names));
}

}  // namespace labial
