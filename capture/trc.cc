#include "capture/trc.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::capture {
namespace {

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == text.size()) break;
    start = end + 1;
  }
  while (!lines.empty() && lines.back().find_first_not_of(" \t") == std::string_view::npos) {
    lines.pop_back();
  }
  return lines;
}

std::vector<std::string_view> SplitTabs(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = line.find('\t', start);
    fields.push_back(line.substr(start, end == std::string_view::npos ? end : end - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return fields;
}

std::string_view Trim(std::string_view s) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string_view::npos) return {};
  const std::size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

bool ParseDouble(std::string_view s, double* value) {
  s = Trim(s);
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

double UnitsToMm(const std::string& units, const std::filesystem::path& name) {
  std::string u(units);
  for (char& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (u == "mm") return 1.0;
  if (u == "cm") return 10.0;
  if (u == "m") return 1000.0;
  throw DataError(name, LinePlace(3), "Units '" + units + "' (expected mm, cm or m)");
}

// Lines 2 and 3: the header's keys and values.
struct TrcHeader {
  double rate = 0;
  double frames_declared = 0;
  std::size_t declared_markers = 0;
  double to_mm = 1;
};

TrcHeader ReadHeader(const std::vector<std::string_view>& lines, const std::filesystem::path& name,
                     TrcFile* out) {
  const std::vector<std::string_view> keys = SplitTabs(lines[1]);
  const std::vector<std::string_view> values = SplitTabs(lines[2]);
  const auto value_of = [&](std::string_view key) -> std::string_view {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (Trim(keys[i]) == key) {
        if (i >= values.size()) {
          throw DataError(name, LinePlace(3), fmt::format("no value for {}", key));
        }
        return Trim(values[i]);
      }
    }
    throw DataError(name, LinePlace(2), fmt::format("header has no {}", key));
  };
  const auto number_of = [&](std::string_view key) {
    double v;
    if (!ParseDouble(value_of(key), &v)) {
      throw DataError(name, LinePlace(3),
                      fmt::format("{} is '{}', expected a number", key, value_of(key)));
    }
    return v;
  };
  TrcHeader h;
  h.rate = number_of("DataRate");
  if (!(h.rate > 0)) throw DataError(name, LinePlace(3), "DataRate must be positive");
  out->camera_rate_hz = number_of("CameraRate");
  h.frames_declared = number_of("NumFrames");
  const double markers_declared = number_of("NumMarkers");
  if (markers_declared < 0 || markers_declared > 100000 || h.frames_declared < 0 ||
      h.frames_declared > 1e9) {
    throw DataError(name, LinePlace(3), "NumFrames or NumMarkers out of range");
  }
  h.declared_markers = static_cast<std::size_t>(markers_declared);
  out->units = std::string(value_of("Units"));
  h.to_mm = UnitsToMm(out->units, name);
  return h;
}

// The data lines (0-based, from line 6 on: line 5 holds X1 Y1 Z1 ..., blank lines skipped), and
// the 0-based index of the last non-empty field in any of them.
std::vector<std::size_t> DataLines(const std::vector<std::string_view>& lines,
                                   std::size_t* last_column) {
  std::vector<std::size_t> data_lines;
  *last_column = 0;
  for (std::size_t i = 5; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    data_lines.push_back(i);
    const std::vector<std::string_view> fields = SplitTabs(lines[i]);
    for (std::size_t c = fields.size(); c-- > 2;) {
      if (!Trim(fields[c]).empty()) {
        *last_column = std::max(*last_column, c);
        break;
      }
    }
  }
  return data_lines;
}

// The markers: as many as declared, named on line 4 or holding data, whichever is most; the
// unnamed ones M<number>. Returns their number.
std::size_t MarkerNames(const std::vector<std::string_view>& name_fields, const TrcHeader& h,
                        std::size_t last_column, const std::filesystem::path& name, TrcFile* out) {
  std::size_t named = 0;
  for (std::size_t c = 2; c < name_fields.size(); c += 3) {
    if (!Trim(name_fields[c]).empty()) named = (c - 2) / 3 + 1;
  }
  const std::size_t with_data = last_column >= 2 ? (last_column - 2) / 3 + 1 : 0;
  const std::size_t num_markers = std::max({h.declared_markers, named, with_data});
  if (named < num_markers) {
    out->warnings.push_back(
        fmt::format("line 4 names {} markers, NumMarkers is {}, the data hold "
                    "{}: the unnamed ones are called M<number>",
                    named, h.declared_markers, with_data));
  }
  if (with_data > h.declared_markers) {
    out->warnings.push_back(
        fmt::format("data rows hold values for {} markers, more than NumMarkers {}; all are read",
                    with_data, h.declared_markers));
  }
  std::set<std::string> used;
  for (std::size_t m = 0; m < num_markers; ++m) {
    const std::size_t column = 2 + 3 * m;
    std::string marker =
        column < name_fields.size() ? std::string(Trim(name_fields[column])) : std::string();
    if (marker.empty()) marker = fmt::format("M{:03d}", m + 1);
    if (!used.insert(marker).second) {
      throw DataError(name, LinePlace(4), fmt::format("marker name '{}' appears twice", marker));
    }
    out->tracks.names.push_back(marker);
  }
  return num_markers;
}

// The data rows into the tracks, in mm; a marker is a gap in a frame unless all three
// coordinates are present.
void ReadRows(const std::vector<std::string_view>& lines,
              const std::vector<std::size_t>& data_lines, std::size_t num_markers, double to_mm,
              const std::filesystem::path& name, TrcFile* out) {
  out->tracks.positions.resize(static_cast<Eigen::Index>(data_lines.size()),
                               static_cast<Eigen::Index>(3 * num_markers));
  out->tracks.positions.setConstant(kGap);
  for (std::size_t r = 0; r < data_lines.size(); ++r) {
    const std::size_t line_number = data_lines[r] + 1;
    const std::vector<std::string_view> fields = SplitTabs(lines[data_lines[r]]);
    double frame_number = 0, time = 0;
    if (fields.size() < 2 || !ParseDouble(fields[0], &frame_number) ||
        !ParseDouble(fields[1], &time)) {
      throw DataError(name, LinePlace(line_number), "expected a frame number and a time");
    }
    if (r == 0) {
      out->first_frame = static_cast<int>(frame_number);
      out->tracks.start_s = time;
    }
    for (std::size_t c = 2; c < fields.size(); ++c) {
      const std::string_view field = Trim(fields[c]);
      if (field.empty()) continue;
      double v;
      if (!ParseDouble(field, &v)) {
        throw DataError(name, LinePlace(line_number),
                        fmt::format("column {} is '{}', expected a number", c + 1, field));
      }
      out->tracks.positions(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c - 2)) =
          v * to_mm;
    }
  }
  for (Eigen::Index f = 0; f < out->tracks.positions.rows(); ++f) {
    for (std::size_t m = 0; m < num_markers; ++m) {
      auto p = out->tracks.positions.block<1, 3>(f, static_cast<Eigen::Index>(3 * m));
      if (!p.allFinite()) p.setConstant(kGap);
    }
  }
}

}  // namespace

TrcFile ParseTrc(const std::string& text, const std::filesystem::path& name) {
  const std::vector<std::string_view> lines = SplitLines(text);
  if (lines.empty()) throw DataError(name, "", "empty file (expected a TRC header)");
  if (lines[0].substr(0, 12) != "PathFileType") {
    throw DataError(name, LinePlace(1), "expected 'PathFileType', not a TRC file");
  }
  if (lines.size() < 5) {
    throw DataError(name, LinePlace(lines.size() + 1),
                    "file ends inside the header (5 header lines expected)");
  }
  TrcFile out;
  const TrcHeader header = ReadHeader(lines, name, &out);
  // Line 4: Frame# Time NAME <tab> <tab> NAME ...
  const std::vector<std::string_view> name_fields = SplitTabs(lines[3]);
  if (name_fields.size() < 2 || Trim(name_fields[0]) != "Frame#") {
    throw DataError(name, LinePlace(4), "expected 'Frame#<TAB>Time<TAB>marker names'");
  }
  std::size_t last_column = 0;
  const std::vector<std::size_t> data_lines = DataLines(lines, &last_column);
  const std::size_t num_markers = MarkerNames(name_fields, header, last_column, name, &out);
  out.tracks.rate_hz = header.rate;
  out.tracks.frame = MarkerFrame::kWorld;
  ReadRows(lines, data_lines, num_markers, header.to_mm, name, &out);
  if (header.frames_declared != static_cast<double>(data_lines.size())) {
    out.warnings.push_back(fmt::format("NumFrames is {} but the file holds {} data rows",
                                       header.frames_declared, data_lines.size()));
  }
  return out;
}

TrcFile ReadTrc(const std::filesystem::path& path) { return ParseTrc(ReadFile(path), path); }

void WriteTrc(const std::filesystem::path& path, const MarkerTracks& tracks) {
  const std::size_t num_markers = tracks.num_markers();
  if (static_cast<std::size_t>(tracks.positions.cols()) != 3 * num_markers) {
    throw DataError(path, "",
                    fmt::format("{} marker names for {} position columns", num_markers,
                                tracks.positions.cols()));
  }
  if (!(tracks.rate_hz > 0)) throw DataError(path, "", "the tracks have no positive rate");
  for (const std::string& n : tracks.names) {
    if (n.empty() || n.find_first_of("\t\r\n") != std::string::npos) {
      throw DataError(path, "marker '" + n + "'", "TRC marker names cannot be empty or hold tabs");
    }
  }
  std::string out;
  out += fmt::format("PathFileType\t4\t(X/Y/Z)\t{}\n", path.filename().string());
  out +=
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames\n";
  out += fmt::format("{:.6g}\t{:.6g}\t{}\t{}\tmm\t{:.6g}\t1\t{}\n", tracks.rate_hz, tracks.rate_hz,
                     tracks.num_frames(), num_markers, tracks.rate_hz, tracks.num_frames());
  out += "Frame#\tTime";
  for (const std::string& n : tracks.names) out += "\t" + n + "\t\t";
  out += "\n\t";
  for (std::size_t m = 0; m < num_markers; ++m) {
    out += fmt::format("\tX{}\tY{}\tZ{}", m + 1, m + 1, m + 1);
  }
  out += "\n\n";
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    out += fmt::format("{}\t{:.6f}", f + 1, tracks.time(f));
    for (std::size_t m = 0; m < num_markers; ++m) {
      const Eigen::Vector3d p = tracks.Position(f, m);
      if (p.allFinite()) {
        out += fmt::format("\t{:.6f}\t{:.6f}\t{:.6f}", p.x(), p.y(), p.z());
      } else {
        out += "\t\t\t";
      }
    }
    out += "\n";
  }
  WriteFileAtomically(path, out);
}

}  // namespace labial::capture
