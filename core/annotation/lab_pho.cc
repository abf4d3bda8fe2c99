// HTK/HTS label files (.lab) and MBROLA phoneme files (.pho).
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/annotation/internal.h"
#include "core/error.h"
#include "core/log.h"

namespace labial {
namespace {

constexpr double kHtkUnitsPerSecond = 1e7;  // 100 ns units
constexpr std::string_view kPhoPause = "_";

const Tier& TierToWrite(const Annotation& annotation, std::string_view tier_name,
                        const char* format) {
  const Tier* tier =
      tier_name.empty() ? annotation.FirstIntervalTier() : annotation.FindTier(tier_name);
  if (tier == nullptr || tier->is_point_tier) {
    throw DataError(fmt::format("writing {}: no interval tier{}{} to write", format,
                                tier_name.empty() ? "" : " named ", tier_name));
  }
  return *tier;
}

void CheckWritableLabel(const std::string& label, const char* format) {
  for (const char c : label) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      throw DataError(
          fmt::format("label \"{}\" contains white space, which {} cannot store: "
                      "expected labels without spaces",
                      label, format));
    }
  }
}

// Time fields above this, all integers, are HTK 100 ns units (10 000 units = 1 ms).
constexpr double kLabSecondsBelow = 10000.0;

struct LabLine {
  std::string_view start, end, label;
  std::size_t line = 0;
};

// The "start end label" lines of a .lab file (its first level).
std::vector<LabLine> SplitLabLines(const std::vector<std::string_view>& lines,
                                   const std::filesystem::path& file) {
  std::vector<LabLine> out;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::size_t line_number = n + 1;
    const auto fields = internal::SplitFields(lines[n]);
    if (fields.empty()) continue;
    if (fields[0] == "///") break;  // HTK multiple-level files: the first level only
    if (fields[0].front() == '#' && fields.size() == 1 && out.empty()) continue;  // "#!MLF!#"-like
    if (fields.size() < 3) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("'{}': expected 'start end label' (times in seconds or in "
                                  "100 ns units)",
                                  lines[n]));
    }
    out.push_back({fields[0], fields[1], fields[2], line_number});
  }
  return out;
}

}  // namespace

bool ParseLabUnits(std::string_view name, LabUnits* units) {
  if (name == "auto") {
    *units = LabUnits::kAuto;
  } else if (name == "seconds") {
    *units = LabUnits::kSeconds;
  } else if (name == "htk") {
    *units = LabUnits::kHtk;
  } else {
    return false;
  }
  return true;
}

const char* LabUnitsName(LabUnits units) {
  switch (units) {
    case LabUnits::kAuto:
      return "auto";
    case LabUnits::kSeconds:
      return "seconds";
    case LabUnits::kHtk:
      return "htk";
  }
  return "?";
}

LabUnits DecideLabUnits(const std::vector<std::string_view>& times, std::string* reason) {
  double largest = 0.0;
  for (const std::string_view t : times) {
    if (t.find('.') != std::string_view::npos) {
      if (reason != nullptr) *reason = fmt::format("a time has a fraction ('{}')", t);
      return LabUnits::kSeconds;
    }
    double value = 0.0;
    if (internal::ParseDouble(t, &value)) largest = std::max(largest, std::abs(value));
  }
  if (largest < kLabSecondsBelow) {
    if (reason != nullptr) {
      *reason = fmt::format(
          "integer times all below {:.0f} (in 100 ns units the file would last "
          "under 1 ms)",
          kLabSecondsBelow);
    }
    return LabUnits::kSeconds;
  }
  if (reason != nullptr) *reason = "integer times";
  return LabUnits::kHtk;
}

Annotation ParseLab(std::string_view bytes, const std::filesystem::path& file, LabUnits units) {
  const std::string text = DecodeTextToUtf8(bytes, file);
  const auto lines = internal::SplitLines(text);
  const std::vector<LabLine> lab = SplitLabLines(lines, file);
  if (lab.empty()) {
    throw DataError(file, LinePlace(std::max<std::size_t>(1, lines.size())),
                    "empty label file: expected lines 'start end label' (times in seconds or in "
                    "100 ns units)");
  }
  if (units == LabUnits::kAuto) {
    std::vector<std::string_view> times;
    for (const LabLine& l : lab) {
      times.push_back(l.start);
      times.push_back(l.end);
    }
    std::string reason;
    units = DecideLabUnits(times, &reason);
    // Small integers are the one guess (seconds, or a file of under 1 ms): said at warning level.
    const bool guess = units == LabUnits::kSeconds &&
                       std::none_of(times.begin(), times.end(), [](std::string_view t) {
                         return t.find('.') != std::string_view::npos;
                       });
    Log().log(guess ? spdlog::level::warn : spdlog::level::info,
              "{}: .lab times read in {} ({}; --lab-units seconds|htk to impose)", file.string(),
              units == LabUnits::kSeconds ? "seconds" : "HTK 100 ns units", reason);
  }
  const double per_second = units == LabUnits::kSeconds ? 1.0 : kHtkUnitsPerSecond;
  const char* unit_name = units == LabUnits::kSeconds ? "seconds" : "100 ns units";
  Tier tier;
  tier.name = "phones";
  for (const LabLine& l : lab) {
    Interval interval;
    const auto parse = [&](std::string_view field, const char* which, double* seconds) {
      double value = 0.0;
      if (!internal::ParseDouble(field, &value)) {
        throw DataError(
            file, LinePlace(l.line),
            fmt::format("{} time '{}': expected a number of {}", which, field, unit_name));
      }
      *seconds = value / per_second;
    };
    parse(l.start, "start", &interval.start_s);
    parse(l.end, "end", &interval.end_s);
    interval.label = std::string(l.label);
    interval.line = l.line;
    tier.intervals.push_back(std::move(interval));
  }
  Annotation annotation;
  annotation.xmin = std::min(0.0, tier.intervals.front().start_s);
  annotation.xmax = tier.intervals.back().end_s;
  ValidateTier(tier, file);
  for (const Interval& interval : tier.intervals) {
    annotation.xmax = std::max(annotation.xmax, interval.end_s);
  }
  annotation.tiers.push_back(std::move(tier));
  return annotation;
}

std::string LabToText(const Annotation& annotation, std::string_view tier_name) {
  const Tier& tier = TierToWrite(annotation, tier_name, ".lab");
  std::string out;
  for (const Interval& interval : tier.intervals) {
    if (interval.label.empty()) continue;  // pauses are gaps
    CheckWritableLabel(interval.label, ".lab");
    out += fmt::format("{} {} {}\n", std::llround(interval.start_s * kHtkUnitsPerSecond),
                       std::llround(interval.end_s * kHtkUnitsPerSecond), interval.label);
  }
  return out;
}

Annotation ParsePho(std::string_view bytes, const std::filesystem::path& file) {
  const std::string text = DecodeTextToUtf8(bytes, file);
  const auto lines = internal::SplitLines(text);
  Tier tier;
  tier.name = "phones";
  double cursor_ms = 0.0;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::size_t line_number = n + 1;
    std::string_view line = lines[n];
    const std::size_t comment = line.find(';');
    if (comment != std::string_view::npos) line = line.substr(0, comment);
    const auto fields = internal::SplitFields(line);
    if (fields.empty()) continue;
    if (fields.size() == 1 && fields[0] == "#") continue;  // MBROLA flush command
    if (fields.size() < 2) {
      throw DataError(
          file, LinePlace(line_number),
          fmt::format("'{}': expected 'phoneme duration_ms [position_% pitch_Hz]...'", lines[n]));
    }
    double duration_ms = 0.0;
    if (!internal::ParseDouble(fields[1], &duration_ms) || !(duration_ms > 0)) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("duration '{}' of phoneme '{}': expected a number of ms > 0 "
                                  "(a zero-length phoneme is an error)",
                                  fields[1], fields[0]));
    }
    if ((fields.size() - 2) % 2 != 0) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("{} pitch values after the duration: expected pairs of position "
                                  "(% of the phoneme) and pitch (Hz)",
                                  fields.size() - 2));
    }
    Interval interval;
    interval.start_s = cursor_ms / 1000.0;
    cursor_ms += duration_ms;
    interval.end_s = cursor_ms / 1000.0;
    interval.label = fields[0] == kPhoPause ? std::string() : std::string(fields[0]);
    interval.line = line_number;
    for (std::size_t k = 2; k + 1 < fields.size(); k += 2) {
      double position = 0.0;
      double pitch = 0.0;
      if (!internal::ParseDouble(fields[k], &position) || position < 0 || position > 100) {
        throw DataError(
            file, LinePlace(line_number),
            fmt::format("pitch position '{}': expected a percentage 0..100", fields[k]));
      }
      if (!internal::ParseDouble(fields[k + 1], &pitch) || pitch < 0) {
        throw DataError(file, LinePlace(line_number),
                        fmt::format("pitch '{}': expected a frequency in Hz >= 0", fields[k + 1]));
      }
      interval.pitch.emplace_back(position, pitch);
    }
    tier.intervals.push_back(std::move(interval));
  }
  if (tier.intervals.empty()) {
    throw DataError(file, LinePlace(std::max<std::size_t>(1, lines.size())),
                    "empty phoneme file: expected lines 'phoneme duration_ms [position_% "
                    "pitch_Hz]...'");
  }
  ValidateTier(tier, file);
  Annotation annotation;
  annotation.xmin = 0.0;
  annotation.xmax = tier.intervals.back().end_s;
  annotation.tiers.push_back(std::move(tier));
  return annotation;
}

std::string PhoToText(const Annotation& annotation, std::string_view tier_name) {
  using internal::FormatDouble;
  const Tier& tier = TierToWrite(annotation, tier_name, ".pho");
  std::string out = "; MBROLA phonemes written by labial: phoneme duration_ms [position_% F0_Hz]\n";
  // Durations are written as differences of absolute times in ms, so that the cumulative sum the
  // reader makes lands back on the original times.
  double cursor_ms = 0.0;
  auto emit = [&](std::string_view label, double end_s, const Interval* source) {
    const double end_ms = end_s * 1000.0;
    const double duration_ms = std::max(0.0, end_ms - cursor_ms);
    out += fmt::format("{} {}", label, FormatDouble(duration_ms));
    if (source != nullptr) {
      for (const auto& [position, pitch] : source->pitch) {
        out += " " + FormatDouble(position) + " " + FormatDouble(pitch);
      }
    }
    out += "\n";
    cursor_ms += duration_ms;
  };
  for (const Interval& interval : tier.intervals) {
    if (interval.start_s * 1000.0 > cursor_ms + 1e-9) emit(kPhoPause, interval.start_s, nullptr);
    if (!interval.label.empty()) CheckWritableLabel(interval.label, ".pho");
    emit(interval.label.empty() ? kPhoPause : std::string_view(interval.label), interval.end_s,
         &interval);
  }
  if (annotation.xmax * 1000.0 > cursor_ms + 1e-6) emit(kPhoPause, annotation.xmax, nullptr);
  return out;
}

}  // namespace labial
