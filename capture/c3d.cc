#include "capture/c3d.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <string_view>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"

namespace labial::capture {
namespace {

constexpr std::size_t kBlock = 512;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string BytePlace(std::size_t offset) { return fmt::format("byte {}", offset); }

// Bounds-checked reads of the file's bytes in one processor format.
class Reader {
 public:
  Reader(const std::string& bytes, const std::filesystem::path& name)
      : bytes_(bytes), name_(name) {}

  void set_processor(C3dProcessor p) { processor_ = p; }
  C3dProcessor processor() const { return processor_; }
  std::size_t size() const { return bytes_.size(); }
  const std::filesystem::path& name() const { return name_; }

  [[noreturn]] void Fail(std::size_t offset, const std::string& message) const {
    throw DataError(name_, BytePlace(offset), message);
  }
  bool Has(std::size_t offset, std::size_t n) const {
    return offset <= bytes_.size() && n <= bytes_.size() - offset;
  }
  void Need(std::size_t offset, std::size_t n, const char* what) const {
    if (!Has(offset, n)) {
      Fail(offset, fmt::format("file ends inside the {} ({} bytes needed, file has {})", what,
                               offset + n, bytes_.size()));
    }
  }
  std::uint8_t U8(std::size_t o) const { return static_cast<std::uint8_t>(bytes_[o]); }
  std::int8_t I8(std::size_t o) const { return static_cast<std::int8_t>(bytes_[o]); }
  std::uint16_t U16(std::size_t o) const {
    const std::uint16_t a = U8(o), b = U8(o + 1);
    return processor_ == C3dProcessor::kMips ? static_cast<std::uint16_t>((a << 8) | b)
                                             : static_cast<std::uint16_t>((b << 8) | a);
  }
  std::int16_t I16(std::size_t o) const { return static_cast<std::int16_t>(U16(o)); }
  float F32(std::size_t o) const {
    std::uint8_t b[4] = {U8(o), U8(o + 1), U8(o + 2), U8(o + 3)};
    std::uint32_t bits = 0;
    if (processor_ == C3dProcessor::kMips) {
      bits = (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) |
             (std::uint32_t{b[2]} << 8) | b[3];
    } else if (processor_ == C3dProcessor::kIntel) {
      bits = (std::uint32_t{b[3]} << 24) | (std::uint32_t{b[2]} << 16) |
             (std::uint32_t{b[1]} << 8) | b[0];
    } else {
      // VAX F: two little-endian 16-bit words, the high one (sign, exponent) first.
      bits = (std::uint32_t{b[1]} << 24) | (std::uint32_t{b[0]} << 16) |
             (std::uint32_t{b[3]} << 8) | b[2];
      const std::uint32_t exponent = (bits >> 23) & 0xff;
      if (exponent == 0) return 0.0f;
      const double mantissa = 0.5 + static_cast<double>(bits & 0x7fffff) / 16777216.0;
      const double v = std::ldexp(mantissa, static_cast<int>(exponent) - 128);
      return static_cast<float>((bits >> 31) ? -v : v);
    }
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  std::string Text(std::size_t o, std::size_t n) const { return bytes_.substr(o, n); }

 private:
  const std::string& bytes_;
  const std::filesystem::path& name_;
  C3dProcessor processor_ = C3dProcessor::kIntel;
};

struct Parameter {
  int group_id = 0;
  std::string name;
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::size_t data_offset = 0;
  std::size_t record_offset = 0;
  std::size_t count() const {
    std::size_t n = 1;
    for (int d : dims) n *= static_cast<std::size_t>(d);
    return n;
  }
};

std::string Trim(std::string s) {
  const auto not_space = [](unsigned char c) { return c != ' ' && c != '\0' && c != '\t'; };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

class Parameters {
 public:
  Parameters(const Reader& r) : r_(r) {}

  void Walk(std::size_t start, std::size_t end, std::vector<std::string>* warnings) {
    std::size_t pos = start + 4;
    std::set<std::size_t> seen;
    while (pos + 2 <= end) {
      const int raw_length = r_.I8(pos);
      if (raw_length == 0) break;  // the end of the chain
      const std::size_t name_length = static_cast<std::size_t>(std::abs(raw_length));
      const int id = r_.I8(pos + 1);
      const std::size_t offset_pos = pos + 2 + name_length;
      if (offset_pos + 2 > end) {
        Stop(warnings, pos, "a record name runs past the end of the parameter section");
        break;
      }
      const std::string name = Upper(Trim(r_.Text(pos + 2, name_length)));
      const int offset = r_.I16(offset_pos);
      const std::size_t body = offset_pos + 2;
      const bool offset_valid = offset > 0 && offset_pos + static_cast<std::size_t>(offset) <= end;
      const std::size_t next = offset_valid ? offset_pos + static_cast<std::size_t>(offset) : end;
      // Where the record's own contents end (used when its offset is damaged).
      std::size_t contents_end = 0;
      if (id < 0) {
        if (body + 1 > next) {
          Stop(warnings, pos, fmt::format("group {} has no room for its description", name));
          break;
        }
        groups_[-id] = name;
        contents_end = body + 1 + r_.U8(body);
      } else if (id > 0) {
        Parameter p;
        p.group_id = id;
        p.name = name;
        p.record_offset = pos;
        if (body + 2 > next) {
          Stop(warnings, pos, fmt::format("parameter {} has no room for its type", name));
          break;
        }
        p.type = r_.I8(body);
        const int num_dims = r_.U8(body + 1);
        if ((p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) || num_dims > 7 ||
            body + 2 + static_cast<std::size_t>(num_dims) > next) {
          Stop(warnings, pos,
               fmt::format("parameter {} has type {} and {} dimensions", name, p.type, num_dims));
          break;
        }
        for (int d = 0; d < num_dims; ++d) p.dims.push_back(r_.U8(body + 2 + d));
        p.data_offset = body + 2 + static_cast<std::size_t>(num_dims);
        const std::size_t bytes = p.count() * static_cast<std::size_t>(std::abs(p.type));
        if (p.data_offset + bytes > next) {
          Stop(warnings, pos,
               fmt::format("parameter {} holds {} bytes of data but its record ends at byte {}",
                           name, bytes, next));
          break;
        }
        contents_end = p.data_offset + bytes + 1 +
                       (p.data_offset + bytes < end ? r_.U8(p.data_offset + bytes) : 0);
        params_.push_back(p);
      } else {
        Stop(warnings, pos, fmt::format("record {} has group id 0", name));
        break;
      }
      if (offset == 0) break;  // declared last record
      std::size_t next_pos = next;
      if (!offset_valid) {
        // Damaged offset: continue right after the record's contents if a record starts there.
        if (contents_end < end && r_.U8(contents_end) == 0) {
          warnings->push_back(fmt::format(
              "parameter section: record '{}' at byte {} points to byte {} outside the section; "
              "a zero byte follows its contents, so it was taken as the last record",
              name, pos, static_cast<long long>(offset_pos) + offset));
          break;
        }
        const bool plausible =
            contents_end + 2 <= end && r_.I8(contents_end) != 0 && r_.I8(contents_end + 1) != 0;
        if (!plausible) {
          Stop(warnings, pos,
               fmt::format("record '{}' points to byte {} outside the parameter section [{}, {})",
                           name, static_cast<long long>(offset_pos) + offset, start, end));
          break;
        }
        warnings->push_back(fmt::format(
            "parameter section: record '{}' at byte {} points to byte {} outside the section; "
            "continued after its contents at byte {}",
            name, pos, static_cast<long long>(offset_pos) + offset, contents_end));
        next_pos = contents_end;
      }
      if (next_pos <= pos || !seen.insert(next_pos).second) {
        Stop(warnings, pos, fmt::format("record '{}' points back to byte {}", name, next_pos));
        break;
      }
      pos = next_pos;
    }
  }

  const Parameter* Find(const std::string& group, const std::string& name) const {
    for (const Parameter& p : params_) {
      auto it = groups_.find(p.group_id);
      if (it != groups_.end() && it->second == group && p.name == name) return &p;
    }
    return nullptr;
  }

  std::vector<double> Numbers(const Parameter& p) const {
    std::vector<double> out;
    const std::size_t n = p.count();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t o = p.data_offset + i * static_cast<std::size_t>(std::abs(p.type));
      switch (p.type) {
        case 1:
          out.push_back(r_.U8(o));
          break;
        case 2:
          out.push_back(r_.I16(o));
          break;
        case 4:
          out.push_back(r_.F32(o));
          break;
        default:
          break;
      }
    }
    return out;
  }
  // Strings of a char parameter: dims[0] is the string length, the rest multiply up the count.
  std::vector<std::string> Strings(const Parameter& p) const {
    std::vector<std::string> out;
    if (p.type != -1) return out;
    if (p.dims.empty()) {
      out.push_back(Trim(r_.Text(p.data_offset, 1)));
      return out;
    }
    const std::size_t length = static_cast<std::size_t>(p.dims[0]);
    std::size_t count = 1;
    for (std::size_t d = 1; d < p.dims.size(); ++d) count *= static_cast<std::size_t>(p.dims[d]);
    if (length == 0) return out;
    for (std::size_t i = 0; i < count; ++i) {
      out.push_back(Trim(r_.Text(p.data_offset + i * length, length)));
    }
    return out;
  }
  bool Number(const std::string& group, const std::string& name, double* value) const {
    const Parameter* p = Find(group, name);
    if (p == nullptr || p->type == -1) return false;
    const std::vector<double> v = Numbers(*p);
    if (v.empty()) return false;
    *value = v[0];
    return true;
  }

  void Render(std::map<std::string, std::vector<std::string>>* out) const {
    for (const Parameter& p : params_) {
      auto it = groups_.find(p.group_id);
      const std::string key =
          (it == groups_.end() ? fmt::format("GROUP{}", p.group_id) : it->second) + ":" + p.name;
      std::vector<std::string> values;
      if (p.type == -1) {
        values = Strings(p);
      } else {
        for (double v : Numbers(p)) values.push_back(fmt::format("{}", v));
      }
      (*out)[key] = std::move(values);
    }
  }

 private:
  void Stop(std::vector<std::string>* warnings, std::size_t pos, const std::string& why) {
    warnings->push_back(
        fmt::format("parameter section damaged at byte {}: {}; kept the {} "
                    "parameters read before it",
                    pos, why, params_.size()));
  }

  const Reader& r_;
  std::map<int, std::string> groups_;
  std::vector<Parameter> params_;
};

double UnitsToMm(const std::string& units, std::vector<std::string>* warnings) {
  const std::string u = Upper(Trim(units));
  if (u == "MM" || u.empty()) return 1.0;
  if (u == "CM") return 10.0;
  if (u == "M") return 1000.0;
  if (u == "IN") return 25.4;
  warnings->push_back(fmt::format("POINT:UNITS '{}' is unknown; assumed mm", units));
  return 1.0;
}

// The header block's fields (16-bit words, 1-based in the spec) and where the parameters are.
struct C3dHeader {
  std::size_t param_block = 0;
  std::size_t param_start = 0;  // byte offset of the parameter section
  int points = 0;
  int analog = 0;
  int first = 0;
  int last = 0;
  double scale = 0;
  int data_start = 0;
  double rate = 0;
};

// The header and the processor type (which sets the reader's byte order).
C3dHeader ReadHeader(Reader& r, const std::string& bytes, C3dFile* out) {
  if (bytes.empty()) r.Fail(0, "empty file (not C3D)");
  r.Need(0, kBlock, "header block");
  if (r.U8(1) != 0x50) {
    r.Fail(1, fmt::format("not a C3D file: header key is 0x{:02x}, expected 0x50", r.U8(1)));
  }
  C3dHeader h;
  h.param_block = r.U8(0);
  if (h.param_block < 2)
    r.Fail(0, fmt::format("parameter section at block {} (expected >= 2)", h.param_block));
  h.param_start = (h.param_block - 1) * kBlock;
  r.Need(h.param_start, 4, "parameter section header");
  const int processor = r.U8(h.param_start + 3);
  if (processor < 84 || processor > 86) {
    r.Fail(h.param_start + 3,
           fmt::format("processor type {} (expected 84 Intel, 85 DEC, 86 MIPS)", processor));
  }
  out->processor = static_cast<C3dProcessor>(processor);
  r.set_processor(out->processor);
  h.points = r.U16(2);
  h.analog = r.U16(4);
  h.first = r.U16(6);
  h.last = r.U16(8);
  h.scale = r.F32(12);
  h.data_start = r.U16(16);
  h.rate = r.F32(20);
  return h;
}

// POINT:SCALE (the header's when absent or unusable; negative: float storage); the point rate.
double ScaleAndRate(const Parameters& params, const C3dHeader& h, Reader& r, C3dFile* out) {
  double value = 0;
  if (params.Number("POINT", "USED", &value) && static_cast<int>(value) != h.points) {
    out->warnings.push_back(
        fmt::format("POINT:USED {} differs from the header's {}; the header "
                    "describes the data section and is used",
                    value, h.points));
  }
  out->scale = params.Number("POINT", "SCALE", &value) ? value : h.scale;
  if (!std::isfinite(out->scale) || out->scale == 0) {
    if (std::isfinite(h.scale) && h.scale != 0) {
      out->scale = h.scale;
    } else {
      r.Fail(12, "POINT:SCALE is 0 or not a number");
    }
  }
  out->float_storage = out->scale < 0;
  double rate = params.Number("POINT", "RATE", &value) ? value : h.rate;
  if (!(rate > 0) || !std::isfinite(rate)) rate = h.rate;
  if (!(rate > 0) || !std::isfinite(rate)) r.Fail(20, "the point rate is not a positive number");
  return rate;
}

// The block where the data start: the header's, POINT:DATA_START when the header has none.
std::size_t DataStartBlock(const Parameters& params, const C3dHeader& h, Reader& r, C3dFile* out) {
  double value = 0;
  std::size_t data_start = h.data_start;
  if (params.Number("POINT", "DATA_START", &value) && value > 0) {
    data_start = static_cast<std::size_t>(static_cast<std::uint16_t>(static_cast<int>(value)));
    if (data_start != static_cast<std::size_t>(h.data_start) && h.data_start > 0) {
      out->warnings.push_back(
          fmt::format("POINT:DATA_START {} differs from the header's {}; "
                      "the header's is used",
                      data_start, h.data_start));
      data_start = h.data_start;
    }
  }
  if (data_start < 2)
    r.Fail(16, fmt::format("data section at block {} (expected >= 2)", data_start));
  return data_start;
}

// The first and last frame numbers: TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (32 bits, for
// long trials) when valid, else the header's.
std::pair<std::int64_t, std::int64_t> FrameRange(const Parameters& params, const C3dHeader& h,
                                                 Reader& r) {
  std::int64_t first = h.first;
  std::int64_t last = h.last;
  const Parameter* start_field = params.Find("TRIAL", "ACTUAL_START_FIELD");
  const Parameter* end_field = params.Find("TRIAL", "ACTUAL_END_FIELD");
  if (start_field != nullptr && end_field != nullptr && start_field->type == 2 &&
      end_field->type == 2 && start_field->count() >= 2 && end_field->count() >= 2) {
    const auto as_u32 = [&](const Parameter& p) {
      return static_cast<std::int64_t>(r.U16(p.data_offset)) +
             (static_cast<std::int64_t>(r.U16(p.data_offset + 2)) << 16);
    };
    const std::int64_t s = as_u32(*start_field), e = as_u32(*end_field);
    if (s >= 1 && e >= s) {
      first = s;
      last = e;
    }
  }
  if (last < first) r.Fail(8, fmt::format("last frame {} before first frame {}", last, first));
  return {first, last};
}

// Where the point data are and how many complete frames the file holds (fewer than declared: a
// warning, and those are read).
struct DataLayout {
  std::size_t word = 2;
  std::size_t frame_bytes = 0;
  std::size_t offset = 0;
  std::int64_t num_frames = 0;
};

DataLayout LayOutData(const std::string& bytes, const C3dHeader& h, std::size_t data_start,
                      std::int64_t num_frames, Reader& r, C3dFile* out) {
  DataLayout d;
  d.word = out->float_storage ? 4 : 2;
  d.frame_bytes =
      (4 * static_cast<std::size_t>(h.points) + static_cast<std::size_t>(h.analog)) * d.word;
  d.offset = (data_start - 1) * kBlock;
  d.num_frames = num_frames;
  if (d.offset > bytes.size()) {
    r.Fail(16, fmt::format("data section starts at byte {}, past the end of the file ({} bytes)",
                           d.offset, bytes.size()));
  }
  if (d.frame_bytes > 0) {
    const std::int64_t available =
        static_cast<std::int64_t>((bytes.size() - d.offset) / d.frame_bytes);
    if (available < num_frames) {
      if (available == 0) {
        r.Need(d.offset, d.frame_bytes, "first data frame");
      }
      out->warnings.push_back(
          fmt::format("the file holds {} complete frames of the {} its header "
                      "declares; read those",
                      available, num_frames));
      d.num_frames = available;
    }
  }
  return d;
}

// POINT:LABELS (LABELS2, ... for more), unique, M001... for unlabelled ones; the descriptions and
// units.
void ReadLabels(const Parameters& params, int num_points, C3dFile* out) {
  std::vector<std::string> labels;
  for (int k = 1; labels.size() < static_cast<std::size_t>(num_points); ++k) {
    const Parameter* p = params.Find("POINT", k == 1 ? "LABELS" : fmt::format("LABELS{}", k));
    if (p == nullptr) break;
    for (const std::string& s : params.Strings(*p)) labels.push_back(s);
  }
  if (const Parameter* p = params.Find("POINT", "DESCRIPTIONS"))
    out->descriptions = params.Strings(*p);
  std::set<std::string> used_names;
  for (int m = 0; m < num_points; ++m) {
    std::string label = m < static_cast<int>(labels.size()) ? labels[m] : "";
    if (label.empty()) label = fmt::format("M{:03d}", m + 1);
    std::string unique = label;
    for (int k = 2; !used_names.insert(unique).second; ++k) unique = fmt::format("{}_{}", label, k);
    out->tracks.names.push_back(unique);
  }
  if (const Parameter* p = params.Find("POINT", "UNITS")) {
    const auto s = params.Strings(*p);
    if (!s.empty()) out->units = s[0];
  }
}

// The points of every frame, in mm; a negative residual word (or a non-finite value) is a gap.
void ReadPoints(Reader& r, const DataLayout& d, int num_points, double to_mm, C3dFile* out) {
  out->tracks.positions.resize(d.num_frames, 3 * num_points);
  out->residuals.resize(d.num_frames, num_points);
  const double scale = std::abs(out->scale);
  const std::size_t word = d.word;
  for (std::int64_t f = 0; f < d.num_frames; ++f) {
    std::size_t o = d.offset + static_cast<std::size_t>(f) * d.frame_bytes;
    for (int m = 0; m < num_points; ++m, o += 4 * word) {
      double x, y, z;
      int residual_word;
      if (out->float_storage) {
        x = r.F32(o);
        y = r.F32(o + 4);
        z = r.F32(o + 8);
        const float w = r.F32(o + 12);
        residual_word = std::isfinite(w)
                            ? static_cast<int>(static_cast<std::int16_t>(
                                  static_cast<int>(std::max(-32768.f, std::min(32767.f, w)))))
                            : -1;
      } else {
        x = r.I16(o) * scale;
        y = r.I16(o + 2) * scale;
        z = r.I16(o + 4) * scale;
        residual_word = r.I16(o + 6);
      }
      if (residual_word < 0 || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        out->tracks.positions.block<1, 3>(f, 3 * m).setConstant(kNaN);
        out->residuals(f, m) = kNaN;
      } else {
        out->tracks.positions(f, 3 * m) = x * to_mm;
        out->tracks.positions(f, 3 * m + 1) = y * to_mm;
        out->tracks.positions(f, 3 * m + 2) = z * to_mm;
        out->residuals(f, m) = (residual_word & 0xff) * scale;
      }
    }
  }
}

}  // namespace

C3dFile ParseC3d(const std::string& bytes, const std::filesystem::path& name) {
  Reader r(bytes, name);
  C3dFile out;
  const C3dHeader header = ReadHeader(r, bytes, &out);
  // Parameters. The section ends where the data start (the block count byte is often wrong).
  std::size_t param_end = bytes.size();
  if (static_cast<std::size_t>(header.data_start) > header.param_block) {
    param_end = std::min(param_end, static_cast<std::size_t>(header.data_start - 1) * kBlock);
  }
  Parameters params(r);
  params.Walk(header.param_start, param_end, &out.warnings);
  params.Render(&out.parameters);
  // Points description: parameters first, the header for what is missing.
  const double rate = ScaleAndRate(params, header, r, &out);
  const std::size_t data_start = DataStartBlock(params, header, r, &out);
  const auto [first, last] = FrameRange(params, header, r);
  out.first_frame = static_cast<int>(first);
  const DataLayout data = LayOutData(bytes, header, data_start, last - first + 1, r, &out);
  ReadLabels(params, header.points, &out);
  const double to_mm = UnitsToMm(out.units, &out.warnings);
  out.tracks.rate_hz = rate;
  out.tracks.start_s = static_cast<double>(first - 1) / rate;
  out.tracks.frame = MarkerFrame::kWorld;
  ReadPoints(r, data, header.points, to_mm, &out);
  for (const std::string& w : out.warnings) Log().warn("{}: {}", name.string(), w);
  return out;
}

C3dFile ReadC3d(const std::filesystem::path& path) { return ParseC3d(ReadFile(path), path); }

// ----------------------------------------------------------------------------------------------
// Writer

bool C3dWriteOptions::Check() const { return residual >= 0 && residual <= 255; }

namespace {

class Writer {
 public:
  void U8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void I8(std::int8_t v) { U8(static_cast<std::uint8_t>(v)); }
  void U16(std::uint16_t v) {
    U8(static_cast<std::uint8_t>(v & 0xff));
    U8(static_cast<std::uint8_t>(v >> 8));
  }
  void I16(std::int16_t v) { U16(static_cast<std::uint16_t>(v)); }
  void F32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    for (int i = 0; i < 4; ++i) U8(static_cast<std::uint8_t>(bits >> (8 * i)));
  }
  void Text(std::string_view s) { bytes_.append(s); }
  void PadTo(std::size_t n) { bytes_.resize(n, '\0'); }
  void PatchU16(std::size_t o, std::uint16_t v) {
    bytes_[o] = static_cast<char>(v & 0xff);
    bytes_[o + 1] = static_cast<char>(v >> 8);
  }
  void PatchF32(std::size_t o, float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    for (int i = 0; i < 4; ++i) bytes_[o + i] = static_cast<char>(bits >> (8 * i));
  }
  std::size_t size() const { return bytes_.size(); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

struct ParamRecord {
  int group = 0;
  std::string name;
  int type = 0;
  std::vector<int> dims;
  std::string data;  // raw little-endian bytes
  std::string description;
};

std::string PackI16(const std::vector<int>& values) {
  Writer w;
  for (int v : values) w.I16(static_cast<std::int16_t>(v));
  return w.bytes();
}
std::string PackF32(const std::vector<double>& values) {
  Writer w;
  for (double v : values) w.F32(static_cast<float>(v));
  return w.bytes();
}
std::string PackStrings(const std::vector<std::string>& strings, std::size_t length) {
  std::string out;
  for (const std::string& s : strings) {
    std::string padded = s.substr(0, length);
    padded.resize(length, ' ');
    out += padded;
  }
  return out;
}

// The parameter records of a track file's C3D, in order (groups: 1 POINT, 2 ANALOG, 3 TRIAL);
// *data_start_index: the record of POINT:DATA_START, patched once the section's size is known.
std::vector<ParamRecord> ParameterRecords(const MarkerTracks& tracks, std::size_t label_length,
                                          std::int64_t first_frame, std::int64_t last_frame,
                                          std::size_t* data_start_index) {
  const std::size_t num_markers = tracks.num_markers();
  const std::size_t num_frames = tracks.num_frames();
  std::vector<ParamRecord> records;
  const auto add = [&](int group, std::string name, int type, std::vector<int> dims,
                       std::string data, std::string description) {
    records.push_back(
        {group, std::move(name), type, std::move(dims), std::move(data), std::move(description)});
  };
  add(1, "USED", 2, {}, PackI16({static_cast<int>(static_cast<std::int16_t>(num_markers))}),
      "Number of points");
  add(1, "FRAMES", 2, {},
      PackI16(
          {static_cast<int>(static_cast<std::int16_t>(std::min<std::size_t>(num_frames, 65535)))}),
      "Number of frames");
  add(1, "SCALE", 4, {}, PackF32({-1.0}), "Negative: float storage");
  add(1, "RATE", 4, {}, PackF32({tracks.rate_hz}), "Frame rate, Hz");
  *data_start_index = records.size();
  add(1, "DATA_START", 2, {}, PackI16({0}), "First block of the data section");
  add(1, "UNITS", -1, {2}, "mm", "Point units");
  for (std::size_t begin = 0, k = 1; begin < num_markers || k == 1; begin += 255, ++k) {
    const std::size_t end = std::min(num_markers, begin + 255);
    std::vector<std::string> names(tracks.names.begin() + static_cast<std::ptrdiff_t>(begin),
                                   tracks.names.begin() + static_cast<std::ptrdiff_t>(end));
    const std::string suffix = k == 1 ? "" : fmt::format("{}", k);
    add(1, "LABELS" + suffix, -1, {static_cast<int>(label_length), static_cast<int>(names.size())},
        PackStrings(names, label_length), "Marker labels");
    add(1, "DESCRIPTIONS" + suffix, -1,
        {static_cast<int>(label_length), static_cast<int>(names.size())},
        PackStrings(names, label_length), "Marker descriptions");
    if (end >= num_markers) break;
  }
  add(2, "USED", 2, {}, PackI16({0}), "No analog channels");
  add(2, "RATE", 4, {}, PackF32({tracks.rate_hz}), "Analog rate, Hz");
  const auto u32_words = [](std::int64_t v) {
    return std::vector<int>{static_cast<int>(static_cast<std::int16_t>(v & 0xffff)),
                            static_cast<int>(static_cast<std::int16_t>((v >> 16) & 0xffff))};
  };
  add(3, "ACTUAL_START_FIELD", 2, {2}, PackI16(u32_words(first_frame)), "First frame");
  add(3, "ACTUAL_END_FIELD", 2, {2}, PackI16(u32_words(last_frame)), "Last frame");
  return records;
}

// The header block; the offset of its data-start word (patched later).
std::size_t WriteHeader(const MarkerTracks& tracks, std::int64_t first_frame,
                        std::int64_t last_frame, Writer* w) {
  w->U8(2);
  w->U8(0x50);
  w->U16(static_cast<std::uint16_t>(tracks.num_markers()));
  w->U16(0);  // analog samples per frame
  w->U16(static_cast<std::uint16_t>(std::min<std::int64_t>(first_frame, 65535)));
  w->U16(static_cast<std::uint16_t>(std::min<std::int64_t>(last_frame, 65535)));
  w->U16(10);     // max interpolation gap
  w->F32(-1.0f);  // scale: float storage
  const std::size_t header_data_start = w->size();
  w->U16(0);  // data start block, patched below
  w->U16(0);  // analog samples per 3D frame
  w->F32(static_cast<float>(tracks.rate_hz));
  w->PadTo(kBlock);
  return header_data_start;
}

// The parameter section, padded to whole blocks, its data-start words patched; the block where
// the data section starts.
std::size_t WriteParameters(const std::filesystem::path& path,
                            const std::vector<ParamRecord>& records, std::size_t data_start_index,
                            std::size_t header_data_start, Writer* w) {
  const std::size_t param_start = w->size();
  w->U8(1);
  w->U8(0x50);
  w->U8(0);  // number of parameter blocks, patched below
  w->U8(static_cast<std::uint8_t>(C3dProcessor::kIntel));
  const auto group = [&](int id, const std::string& name, const std::string& description) {
    w->I8(static_cast<std::int8_t>(name.size()));
    w->I8(static_cast<std::int8_t>(-id));
    w->Text(name);
    w->I16(static_cast<std::int16_t>(2 + 1 + description.size()));
    w->U8(static_cast<std::uint8_t>(description.size()));
    w->Text(description);
  };
  group(1, "POINT", "3D point parameters");
  group(2, "ANALOG", "Analog parameters");
  group(3, "TRIAL", "Trial parameters");
  std::size_t data_start_patch = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const ParamRecord& p = records[i];
    w->I8(static_cast<std::int8_t>(p.name.size()));
    w->I8(static_cast<std::int8_t>(p.group));
    w->Text(p.name);
    const std::size_t size = 2 + 1 + 1 + p.dims.size() + p.data.size() + 1 + p.description.size();
    if (size > 32767) throw DataError(path, "parameter " + p.name, "too large for C3D");
    const bool last = i + 1 == records.size();
    w->I16(last ? 0 : static_cast<std::int16_t>(size));
    w->I8(static_cast<std::int8_t>(p.type));
    w->U8(static_cast<std::uint8_t>(p.dims.size()));
    for (int d : p.dims) w->U8(static_cast<std::uint8_t>(d));
    if (i == data_start_index) data_start_patch = w->size();
    w->Text(p.data);
    w->U8(static_cast<std::uint8_t>(p.description.size()));
    w->Text(p.description);
  }
  const std::size_t param_blocks = (w->size() - param_start + kBlock - 1) / kBlock;
  if (param_blocks > 255) throw DataError(path, "", "parameter section larger than 255 blocks");
  w->PadTo(param_start + param_blocks * kBlock);
  w->bytes()[param_start + 2] = static_cast<char>(param_blocks);
  const std::size_t data_start = 2 + param_blocks;  // blocks are 1-based
  if (data_start > 65535) throw DataError(path, "", "data section beyond block 65535");
  w->PatchU16(header_data_start, static_cast<std::uint16_t>(data_start));
  w->PatchU16(data_start_patch, static_cast<std::uint16_t>(data_start));
  return data_start;
}

// The data section: float x y z and the residual per marker and frame (-1: a gap).
void WritePoints(const MarkerTracks& tracks, const C3dWriteOptions& options, Writer* w) {
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    for (std::size_t m = 0; m < tracks.num_markers(); ++m) {
      const Eigen::Vector3d p = tracks.Position(f, m);
      if (p.allFinite()) {
        w->F32(static_cast<float>(p.x()));
        w->F32(static_cast<float>(p.y()));
        w->F32(static_cast<float>(p.z()));
        w->F32(static_cast<float>(std::round(options.residual)));
      } else {
        w->F32(0);
        w->F32(0);
        w->F32(0);
        w->F32(-1);
      }
    }
  }
  w->PadTo((w->size() + kBlock - 1) / kBlock * kBlock);
}

}  // namespace

void WriteC3d(const std::filesystem::path& path, const MarkerTracks& tracks,
              const C3dWriteOptions& options) {
  if (!options.Check()) throw UsageError("C3D residual must be in [0, 255]");
  const std::size_t num_markers = tracks.num_markers();
  const std::size_t num_frames = tracks.num_frames();
  if (static_cast<std::size_t>(tracks.positions.cols()) != 3 * num_markers) {
    throw DataError(path, "",
                    fmt::format("{} marker names for {} position columns", num_markers,
                                tracks.positions.cols()));
  }
  if (num_markers > 65535) throw DataError(path, "", "more than 65535 markers");
  if (!(tracks.rate_hz > 0)) throw DataError(path, "", "the tracks have no positive rate");
  std::size_t label_length = 4;
  for (const std::string& n : tracks.names) {
    if (n.size() > 32) throw DataError(path, "marker " + n, "longer than C3D's 32 characters");
    label_length = std::max(label_length, n.size());
  }
  const std::int64_t first_frame =
      std::max<std::int64_t>(1, std::llround(tracks.start_s * tracks.rate_hz) + 1);
  const std::int64_t last_frame = first_frame + static_cast<std::int64_t>(num_frames) - 1;
  std::size_t data_start_index = 0;
  const std::vector<ParamRecord> records =
      ParameterRecords(tracks, label_length, first_frame, last_frame, &data_start_index);
  Writer w;
  const std::size_t header_data_start = WriteHeader(tracks, first_frame, last_frame, &w);
  WriteParameters(path, records, data_start_index, header_data_start, &w);
  WritePoints(tracks, options, &w);
  WriteFileAtomically(path, w.bytes());
}

}  // namespace labial::capture
