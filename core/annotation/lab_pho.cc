// HTK/HTS label files (.lab) and MBROLA phoneme files (.pho).
#include <cmath>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/annotation/internal.h"
#include "core/error.h"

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

bool ParseHtkTime(std::string_view field, double* seconds) {
  double value = 0.0;
  if (!internal::ParseDouble(field, &value)) return false;
  *seconds = value / kHtkUnitsPerSecond;
  return true;
}

}  // namespace

Annotation ParseLab(std::string_view bytes, const std::filesystem::path& file) {
  const std::string text = DecodeTextToUtf8(bytes, file);
  const auto lines = internal::SplitLines(text);
  Tier tier;
  tier.name = "phones";
  bool any_line = false;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::size_t line_number = n + 1;
    const auto fields = internal::SplitFields(lines[n]);
    if (fields.empty()) continue;
    if (fields[0] == "///") break;  // HTK multiple-level files: the first level only
    if (fields[0].front() == '#' && fields.size() == 1 && !any_line) continue;  // "#!MLF!#"-like
    any_line = true;
    if (fields.size() < 3) {
      throw DataError(
          file, LinePlace(line_number),
          fmt::format("'{}': expected 'start end label' with times in 100 ns units", lines[n]));
    }
    Interval interval;
    if (!ParseHtkTime(fields[0], &interval.start_s)) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("start time '{}': expected a number of 100 ns units", fields[0]));
    }
    if (!ParseHtkTime(fields[1], &interval.end_s)) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("end time '{}': expected a number of 100 ns units", fields[1]));
    }
    interval.label = std::string(fields[2]);
    interval.line = line_number;
    tier.intervals.push_back(std::move(interval));
  }
  if (tier.intervals.empty()) {
    throw DataError(file, LinePlace(std::max<std::size_t>(1, lines.size())),
                    "empty label file: expected lines 'start end label' (times in 100 ns units)");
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
    if (!internal::ParseDouble(fields[1], &duration_ms) || duration_ms < 0) {
      throw DataError(file, LinePlace(line_number),
                      fmt::format("duration '{}' of phoneme '{}': expected a number of ms >= 0",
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
