#include "core/annotation/annotation.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

#include <fmt/format.h>

#include "core/annotation/internal.h"
#include "core/atomic_file.h"
#include "core/error.h"

namespace labial {
namespace internal {

std::string FormatDouble(double value) {
  if (value == 0.0) return "0";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

bool ParseDouble(std::string_view token, double* value) {
  if (token.empty()) return false;
  if (token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto result = std::from_chars(token.data(), token.data() + token.size(), *value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size() &&
         std::isfinite(*value);
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    std::string_view line =
        text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (end == std::string_view::npos) {
      if (!line.empty()) lines.push_back(line);
      break;
    }
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

}  // namespace internal

namespace {

constexpr double kTimeTolerance = 1e-9;  // s

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string IntervalPlace(const Tier& tier, std::size_t index) {
  const Interval& interval = tier.intervals[index];
  if (interval.line > 0) return LinePlace(interval.line);
  return fmt::format("interval {} of tier \"{}\"", index + 1, tier.name);
}

}  // namespace

const Tier* Annotation::FindTier(std::string_view name) const {
  for (const Tier& tier : tiers) {
    if (tier.name == name) return &tier;
  }
  return nullptr;
}

const Tier* Annotation::FirstIntervalTier() const {
  for (const Tier& tier : tiers) {
    if (!tier.is_point_tier) return &tier;
  }
  return nullptr;
}

AnnotationFormat FormatFromPath(const std::filesystem::path& path) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".textgrid") return AnnotationFormat::kTextGrid;
  if (ext == ".lab") return AnnotationFormat::kLab;
  if (ext == ".pho") return AnnotationFormat::kPho;
  if (ext == ".json") return AnnotationFormat::kJson;
  throw DataError(path, "",
                  fmt::format("unknown annotation extension '{}': expected .TextGrid, .lab, .pho "
                              "or .json",
                              path.extension().string()));
}

const char* AnnotationFormatName(AnnotationFormat format) {
  switch (format) {
    case AnnotationFormat::kTextGrid:
      return "TextGrid";
    case AnnotationFormat::kLab:
      return "lab";
    case AnnotationFormat::kPho:
      return "pho";
    case AnnotationFormat::kJson:
      return "json";
  }
  return "?";
}

void ValidateTier(const Tier& tier, const std::filesystem::path& file) {
  if (tier.is_point_tier) {
    for (std::size_t i = 0; i < tier.intervals.size(); ++i) {
      const Interval& point = tier.intervals[i];
      if (!std::isfinite(point.start_s) || point.start_s < -kTimeTolerance) {
        throw DataError(file, IntervalPlace(tier, i),
                        fmt::format("point time {} in tier \"{}\": expected a time >= 0 s",
                                    point.start_s, tier.name));
      }
      if (i > 0 && point.start_s < tier.intervals[i - 1].start_s - kTimeTolerance) {
        throw DataError(file, IntervalPlace(tier, i),
                        fmt::format("point at {} s in tier \"{}\" comes before the previous one "
                                    "at {} s: expected points in time order",
                                    point.start_s, tier.name, tier.intervals[i - 1].start_s));
      }
    }
    return;
  }
  for (std::size_t i = 0; i < tier.intervals.size(); ++i) {
    const Interval& interval = tier.intervals[i];
    if (!std::isfinite(interval.start_s) || !std::isfinite(interval.end_s)) {
      throw DataError(file, IntervalPlace(tier, i),
                      fmt::format("interval \"{}\" in tier \"{}\" has a non-finite time: expected "
                                  "finite times in seconds",
                                  interval.label, tier.name));
    }
    if (interval.start_s < -kTimeTolerance) {
      throw DataError(file, IntervalPlace(tier, i),
                      fmt::format("interval \"{}\" in tier \"{}\" starts at {} s: expected a "
                                  "non-negative time",
                                  interval.label, tier.name, interval.start_s));
    }
    if (interval.end_s < interval.start_s - kTimeTolerance) {
      throw DataError(file, IntervalPlace(tier, i),
                      fmt::format("interval \"{}\" in tier \"{}\" ends at {} s before it starts at "
                                  "{} s (reversed): expected end > start",
                                  interval.label, tier.name, interval.end_s, interval.start_s));
    }
    if (interval.end_s <= interval.start_s + kTimeTolerance) {
      throw DataError(file, IntervalPlace(tier, i),
                      fmt::format("interval \"{}\" in tier \"{}\" has zero length (starts and "
                                  "ends at {} s): expected end > start",
                                  interval.label, tier.name, interval.start_s));
    }
    if (i > 0) {
      const Interval& previous = tier.intervals[i - 1];
      if (interval.start_s < previous.end_s - kTimeTolerance) {
        throw DataError(
            file, IntervalPlace(tier, i),
            fmt::format("interval \"{}\" in tier \"{}\" starts at {} s, before the previous "
                        "interval \"{}\" ends at {} s: expected ordered, non-overlapping intervals",
                        interval.label, tier.name, interval.start_s, previous.label,
                        previous.end_s));
      }
    }
  }
}

void ValidateAnnotation(const Annotation& annotation, const std::filesystem::path& file) {
  // Intervals start at 0 s or later, so the time domain does too: a writer fills the time from
  // xmin to the first interval, and that filler must read back (fuzz_textgrid found xmin = -1).
  if (!std::isfinite(annotation.xmin) || !std::isfinite(annotation.xmax) ||
      annotation.xmax < annotation.xmin || annotation.xmin < -kTimeTolerance) {
    throw DataError(file, "",
                    fmt::format("time domain [{}, {}] s: expected finite 0 <= xmin <= xmax",
                                annotation.xmin, annotation.xmax));
  }
  for (const Tier& tier : annotation.tiers) ValidateTier(tier, file);
}

Annotation ReadAnnotation(const std::filesystem::path& path, const AnnotationReadOptions& options) {
  const AnnotationFormat format = FormatFromPath(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path, "", "no such file");
  if (std::filesystem::is_directory(path, ec)) {
    throw DataError(path, "", "is a directory: expected an annotation file");
  }
  const std::string bytes = ReadFile(path);
  Annotation annotation;
  switch (format) {
    case AnnotationFormat::kTextGrid:
      annotation = ParseTextGrid(bytes, path);
      break;
    case AnnotationFormat::kLab:
      annotation = ParseLab(bytes, path, options.lab_units);
      break;
    case AnnotationFormat::kPho:
      annotation = ParsePho(bytes, path);
      break;
    case AnnotationFormat::kJson:
      annotation = ParseJson(bytes, path);
      break;
  }
  for (Tier& tier : annotation.tiers) tier.source_file = path;
  return annotation;
}

void WriteAnnotation(const Annotation& annotation, const std::filesystem::path& path,
                     TextEncoding encoding) {
  const AnnotationFormat format = FormatFromPath(path);
  std::string bytes;
  switch (format) {
    case AnnotationFormat::kTextGrid:
      bytes = TextGridToBytes(annotation, encoding);
      break;
    case AnnotationFormat::kLab:
      bytes = LabToText(annotation);
      break;
    case AnnotationFormat::kPho:
      bytes = PhoToText(annotation);
      break;
    case AnnotationFormat::kJson:
      bytes = JsonToText(annotation);
      break;
  }
  WriteFileAtomically(path, bytes);
}

Tier ReadPhoneTier(const std::filesystem::path& path, std::string_view tier_name,
                   const AnnotationReadOptions& options) {
  const Annotation annotation = ReadAnnotation(path, options);
  const Tier* tier =
      tier_name.empty() ? annotation.FirstIntervalTier() : annotation.FindTier(tier_name);
  if (tier == nullptr) {
    std::string names;
    for (const Tier& t : annotation.tiers) {
      if (!names.empty()) names += ", ";
      names += "\"" + t.name + "\"" + (t.is_point_tier ? " (points)" : "");
    }
    if (names.empty()) names = "none";
    throw DataError(
        path, "",
        tier_name.empty()
            ? fmt::format("no interval tier: expected at least one (tiers: {})", names)
            : fmt::format("no tier named \"{}\": expected one of {}", tier_name, names));
  }
  if (tier->is_point_tier) {
    throw DataError(path, "",
                    fmt::format("tier \"{}\" is a point tier: expected an interval tier of phones",
                                tier->name));
  }
  Tier result = *tier;
  result.source_file = path;
  return result;
}

}  // namespace labial
