// The simple JSON annotation format:
// {"xmin": 0, "xmax": 2.3, "tiers": [{"name": "phones", "type": "interval",
//   "intervals": [{"start": 0.0, "end": 0.12, "label": "y", "pitch": [[50, 120]]}, ...]}]}
// "type" ("interval" or "point") and "pitch" are optional; xmin/xmax default to the intervals'.
#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/annotation/annotation.h"
#include "core/error.h"

namespace labial {
namespace {

using nlohmann::json;

std::size_t LineOfByte(std::string_view text, std::size_t byte) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') ++line;
  }
  return line;
}

double NumberField(const json& object, const char* key, const std::filesystem::path& file,
                   const std::string& where, bool required, double fallback) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (!required) return fallback;
    throw DataError(file, where, fmt::format("missing \"{}\": expected a number of seconds", key));
  }
  if (!it->is_number()) {
    throw DataError(
        file, where,
        fmt::format("\"{}\" is {}: expected a number of seconds", key, it->type_name()));
  }
  const double value = it->get<double>();
  if (!std::isfinite(value)) {
    throw DataError(file, where, fmt::format("\"{}\" is not finite: expected a number", key));
  }
  return value;
}

}  // namespace

Annotation ParseJson(std::string_view text, const std::filesystem::path& file) {
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    throw DataError(file, LinePlace(1),
                    "empty file: expected a JSON annotation {\"tiers\": [{\"name\": ..., "
                    "\"intervals\": [...]}]}");
  }
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const std::size_t byte = e.byte > 0 ? e.byte - 1 : 0;
    std::string message = e.what();
    const std::size_t colon = message.find("syntax error");
    if (colon != std::string::npos) message = message.substr(colon);
    throw DataError(file, LinePlace(LineOfByte(text, byte)),
                    fmt::format("{} (byte {}): expected valid JSON", message, byte));
  } catch (const json::exception& e) {
    // Valid syntax the parser cannot hold, e.g. a number beyond the range of a double
    // (found by fuzz_json: 5586890.05191E480509110).
    std::string message = e.what();
    const std::size_t bracket = message.find("] ");
    if (bracket != std::string::npos) message = message.substr(bracket + 2);
    throw DataError(file, "", fmt::format("{}: expected valid JSON", message));
  }
  if (!root.is_object()) {
    throw DataError(
        file, LinePlace(1),
        fmt::format("top level is {}: expected an object with \"tiers\"", root.type_name()));
  }
  const auto tiers = root.find("tiers");
  if (tiers == root.end() || !tiers->is_array()) {
    throw DataError(file, "top level", "missing \"tiers\": expected an array of tiers");
  }
  Annotation annotation;
  double lo = 0.0;
  double hi = 0.0;
  bool any = false;
  for (std::size_t t = 0; t < tiers->size(); ++t) {
    const json& jt = (*tiers)[t];
    const std::string where = fmt::format("tiers[{}]", t);
    if (!jt.is_object()) {
      throw DataError(file, where, fmt::format("{}: expected a tier object", jt.type_name()));
    }
    Tier tier;
    const auto name = jt.find("name");
    if (name == jt.end() || !name->is_string()) {
      throw DataError(file, where, "missing \"name\": expected the tier's name as a string");
    }
    tier.name = name->get<std::string>();
    if (tier.name.find('\0') != std::string::npos) {
      throw DataError(file, where, "\"name\" holds a NUL character: expected text");
    }
    if (const auto type = jt.find("type"); type != jt.end()) {
      if (!type->is_string() || (*type != "interval" && *type != "point")) {
        throw DataError(file, where, "\"type\": expected \"interval\" or \"point\"");
      }
      tier.is_point_tier = *type == "point";
    }
    const auto intervals = jt.find("intervals");
    if (intervals == jt.end() || !intervals->is_array()) {
      throw DataError(file, where, "missing \"intervals\": expected an array of intervals");
    }
    for (std::size_t i = 0; i < intervals->size(); ++i) {
      const json& ji = (*intervals)[i];
      const std::string at = fmt::format("tiers[{}].intervals[{}]", t, i);
      if (!ji.is_object()) {
        throw DataError(
            file, at,
            fmt::format("{}: expected {{\"start\", \"end\", \"label\"}}", ji.type_name()));
      }
      Interval interval;
      interval.start_s = NumberField(ji, "start", file, at, true, 0.0);
      interval.end_s = NumberField(ji, "end", file, at, !tier.is_point_tier, interval.start_s);
      const auto label = ji.find("label");
      if (label != ji.end()) {
        if (!label->is_string()) {
          throw DataError(file, at, "\"label\": expected a string");
        }
        interval.label = label->get<std::string>();
        if (interval.label.find('\0') != std::string::npos) {
          throw DataError(file, at, "\"label\" holds a NUL character: expected text");
        }
      }
      if (const auto pitch = ji.find("pitch"); pitch != ji.end()) {
        if (!pitch->is_array()) {
          throw DataError(file, at, "\"pitch\": expected [[position_%, F0_Hz], ...]");
        }
        for (const json& pair : *pitch) {
          if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number() ||
              !pair[1].is_number()) {
            throw DataError(file, at, "\"pitch\": expected [[position_%, F0_Hz], ...]");
          }
          interval.pitch.emplace_back(pair[0].get<double>(), pair[1].get<double>());
        }
      }
      if (!any) {
        lo = interval.start_s;
        hi = interval.end_s;
        any = true;
      }
      lo = std::min(lo, interval.start_s);
      hi = std::max(hi, interval.end_s);
      tier.intervals.push_back(std::move(interval));
    }
    annotation.tiers.push_back(std::move(tier));
  }
  annotation.xmin = NumberField(root, "xmin", file, "top level", false, std::min(0.0, lo));
  annotation.xmax = NumberField(root, "xmax", file, "top level", false, hi);
  ValidateAnnotation(annotation, file);
  return annotation;
}

std::string JsonToText(const Annotation& annotation) {
  json root;
  root["xmin"] = annotation.xmin;
  root["xmax"] = annotation.xmax;
  json tiers = json::array();
  for (const Tier& tier : annotation.tiers) {
    json jt;
    jt["name"] = tier.name;
    jt["type"] = tier.is_point_tier ? "point" : "interval";
    json intervals = json::array();
    for (const Interval& interval : tier.intervals) {
      json ji;
      ji["start"] = interval.start_s;
      ji["end"] = interval.end_s;
      ji["label"] = interval.label;
      if (!interval.pitch.empty()) {
        json pitch = json::array();
        for (const auto& [position, f0] : interval.pitch) pitch.push_back({position, f0});
        ji["pitch"] = pitch;
      }
      intervals.push_back(std::move(ji));
    }
    jt["intervals"] = std::move(intervals);
    tiers.push_back(std::move(jt));
  }
  root["tiers"] = std::move(tiers);
  return root.dump(1) + "\n";
}

}  // namespace labial
