#include "faces/testing/format_readers.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace labial::faces::testing {
namespace {

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot be opened");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& message) {
  throw std::runtime_error(path.string() + ": " + message);
}

std::vector<std::string> Split(const std::string& line, char separator) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream s(line);
  while (std::getline(s, field, separator)) fields.push_back(field);
  if (!line.empty() && line.back() == separator) fields.emplace_back();
  return fields;
}

const std::set<std::string> kRhubarbShapes = {"A", "B", "C", "D", "E", "F", "G", "H", "X"};

void CheckCues(const std::filesystem::path& path, const RhubarbCues& cues) {
  double t = 0.0;
  for (const RhubarbCue& cue : cues.cues) {
    if (!kRhubarbShapes.count(cue.value)) Fail(path, "unknown mouth shape '" + cue.value + "'");
    if (std::abs(cue.start_s - t) > 1e-9) Fail(path, "cues are not contiguous from 0");
    if (!(cue.end_s > cue.start_s)) Fail(path, "a cue ends before it starts");
    t = cue.end_s;
  }
}

}  // namespace

LiveLinkTake ReadLiveLinkCsv(const std::filesystem::path& path, double fps) {
  std::istringstream in(Slurp(path));
  LiveLinkTake take;
  std::string line;
  if (!std::getline(in, line)) Fail(path, "empty");
  take.header = Split(line, ',');
  if (take.header.size() < 2 || take.header[0] != "Timecode" || take.header[1] != "BlendShapeCount")
    Fail(path, "the header must start with Timecode,BlendShapeCount");
  for (std::size_t c = 2; c < take.header.size(); ++c) take.columns[take.header[c]];
  if (take.columns.size() != take.header.size() - 2) Fail(path, "duplicate column names");
  const std::regex timecode(R"((\d\d):(\d\d):(\d\d):(\d\d)\.(\d\d\d))");
  std::size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    const std::vector<std::string> fields = Split(line, ',');
    if (fields.size() != take.header.size())
      Fail(path, "row " + std::to_string(row) + " has " + std::to_string(fields.size()) +
                     " fields, the header " + std::to_string(take.header.size()));
    std::smatch m;
    if (!std::regex_match(fields[0], m, timecode))
      Fail(path,
           "row " + std::to_string(row) + ": timecode '" + fields[0] + "' is not HH:MM:SS:FF.mmm");
    const int frame = std::stoi(m[4]);
    if (frame >= fps) Fail(path, "row " + std::to_string(row) + ": frame field beyond the rate");
    take.times_s.push_back(std::stoi(m[1]) * 3600.0 + std::stoi(m[2]) * 60.0 + std::stoi(m[3]) +
                           (frame + std::stoi(m[5]) / 1000.0) / fps);
    if (std::stoul(fields[1]) != take.header.size() - 2)
      Fail(path, "row " + std::to_string(row) + ": BlendShapeCount is not the number of columns");
    for (std::size_t c = 2; c < fields.size(); ++c) {
      take.columns[take.header[c]].push_back(std::stod(fields[c]));
    }
  }
  return take;
}

FapFile ReadFapFile(const std::filesystem::path& path) {
  std::istringstream in(Slurp(path));
  FapFile fap;
  std::string line;
  // Comment lines start with '#'.
  const auto next_line = [&](std::string* out) {
    while (std::getline(in, *out)) {
      if (!out->empty() && (*out)[0] != '#') return true;
    }
    return false;
  };
  if (!next_line(&line)) Fail(path, "no header line");
  std::istringstream header(line);
  std::string extra;
  if (!(header >> fap.version >> fap.name >> fap.fps >> fap.num_frames) || (header >> extra))
    Fail(path, "the header must be 'VERSION NAME FPS FRAMES'");
  if (fap.version != "2.1") Fail(path, "version " + fap.version + ", expected 2.1");
  for (int f = 0; f < fap.num_frames; ++f) {
    std::array<bool, 68> mask{};
    std::array<double, 68> values{};
    if (!next_line(&line)) Fail(path, "frame " + std::to_string(f) + ": no mask line");
    std::istringstream mask_line(line);
    for (int i = 0; i < 68; ++i) {
      int bit = -1;
      if (!(mask_line >> bit) || (bit != 0 && bit != 1))
        Fail(path, "frame " + std::to_string(f) + ": the mask needs 68 bits 0 or 1");
      mask[i] = bit == 1;
    }
    if (mask_line >> extra) Fail(path, "frame " + std::to_string(f) + ": more than 68 mask bits");
    if (mask[0] || mask[1]) Fail(path, "visemes and expressions (FAP 1, 2) are not expected here");
    if (!next_line(&line)) Fail(path, "frame " + std::to_string(f) + ": no value line");
    std::istringstream value_line(line);
    int number = -1;
    if (!(value_line >> number) || number != f)
      Fail(path,
           "frame " + std::to_string(f) + ": the value line must start with the frame number");
    for (int i = 0; i < 68; ++i) {
      if (mask[i] && !(value_line >> values[i]))
        Fail(path,
             "frame " + std::to_string(f) + ": missing the value of FAP " + std::to_string(i + 1));
    }
    if (value_line >> extra)
      Fail(path, "frame " + std::to_string(f) + ": more values than set FAPs");
    fap.masks.push_back(mask);
    fap.values.push_back(values);
  }
  if (next_line(&line)) Fail(path, "lines after the last frame");
  return fap;
}

RhubarbCues ReadRhubarbJson(const std::filesystem::path& path) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(Slurp(path));
  } catch (const nlohmann::json::exception& e) {
    Fail(path, std::string("not JSON: ") + e.what());
  }
  RhubarbCues cues;
  if (!json.contains("metadata") || !json.contains("mouthCues") || !json["mouthCues"].is_array())
    Fail(path, "expected {\"metadata\": ..., \"mouthCues\": [...]}");
  cues.sound_file = json["metadata"].at("soundFile").get<std::string>();
  cues.duration_s = json["metadata"].at("duration").get<double>();
  for (const auto& cue : json["mouthCues"]) {
    cues.cues.push_back({cue.at("start").get<double>(), cue.at("end").get<double>(),
                         cue.at("value").get<std::string>()});
  }
  CheckCues(path, cues);
  if (!cues.cues.empty() && std::abs(cues.cues.back().end_s - cues.duration_s) > 1e-9)
    Fail(path, "the last cue does not end at metadata.duration");
  return cues;
}

RhubarbCues ReadRhubarbTsv(const std::filesystem::path& path) {
  std::istringstream in(Slurp(path));
  std::vector<std::pair<double, std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    const std::vector<std::string> fields = Split(line, '\t');
    if (fields.size() != 2) Fail(path, "expected START<TAB>SHAPE, found '" + line + "'");
    rows.emplace_back(std::stod(fields[0]), fields[1]);
  }
  if (rows.empty() || rows.back().second != "X") Fail(path, "the last line must be END<TAB>X");
  RhubarbCues cues;
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
    cues.cues.push_back({rows[i].first, rows[i + 1].first, rows[i].second});
  }
  cues.duration_s = rows.back().first;
  CheckCues(path, cues);
  return cues;
}

GlbMorphAnimation ReadGlb(const std::filesystem::path& path) {
  const std::string bytes = Slurp(path);
  const auto u32 = [&](std::size_t at) {
    if (at + 4 > bytes.size()) Fail(path, "truncated");
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  if (bytes.compare(0, 4, "glTF") != 0) Fail(path, "no glTF magic");
  if (u32(4) != 2) Fail(path, "not glTF version 2");
  if (u32(8) != bytes.size()) Fail(path, "the header's length is not the file's");
  const std::uint32_t json_length = u32(12);
  if (bytes.compare(16, 4, "JSON") != 0 || json_length % 4 != 0) Fail(path, "bad JSON chunk");
  const std::size_t bin_at = 20 + json_length;
  const std::uint32_t bin_length = u32(bin_at);
  if (bytes.compare(bin_at + 4, 4, std::string("BIN\0", 4)) != 0 || bin_length % 4 != 0)
    Fail(path, "bad BIN chunk");
  if (bin_at + 8 + bin_length != bytes.size()) Fail(path, "bytes after the BIN chunk");
  const std::string bin = bytes.substr(bin_at + 8, bin_length);
  const nlohmann::json gltf = nlohmann::json::parse(bytes.substr(20, json_length));
  if (gltf.at("asset").at("version") != "2.0") Fail(path, "asset.version is not 2.0");
  if (gltf.at("buffers").at(0).at("byteLength").get<std::size_t>() > bin.size())
    Fail(path, "the buffer is longer than the BIN chunk");

  // The floats (or uint32) of an accessor, tightly packed.
  const auto read = [&](int index, int components, std::vector<float>* floats,
                        std::vector<std::uint32_t>* ints) {
    const auto& accessor = gltf.at("accessors").at(index);
    const auto& view = gltf.at("bufferViews").at(accessor.at("bufferView").get<int>());
    const std::size_t offset =
        view.value("byteOffset", std::size_t{0}) + accessor.value("byteOffset", std::size_t{0});
    const std::size_t count = accessor.at("count").get<std::size_t>() * components;
    if (offset % 4 != 0) Fail(path, "an accessor is not 4-byte aligned");
    if (offset + 4 * count > bin.size() || 4 * count > view.at("byteLength").get<std::size_t>())
      Fail(path, "an accessor runs past its buffer view");
    const int type = accessor.at("componentType").get<int>();
    if (floats != nullptr) {
      if (type != 5126) Fail(path, "expected FLOAT components");
      floats->resize(count);
      std::memcpy(floats->data(), bin.data() + offset, 4 * count);
    } else {
      if (type != 5125) Fail(path, "expected UNSIGNED_INT indices");
      ints->resize(count);
      std::memcpy(ints->data(), bin.data() + offset, 4 * count);
    }
  };
  const auto vec3 = [&](int index) {
    const auto& accessor = gltf.at("accessors").at(index);
    if (accessor.at("type") != "VEC3" || !accessor.contains("min") || !accessor.contains("max"))
      Fail(path, "POSITION accessors must be VEC3 with min and max");
    std::vector<float> flat;
    read(index, 3, &flat, nullptr);
    std::vector<std::array<float, 3>> out(flat.size() / 3);
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
    return out;
  };

  GlbMorphAnimation anim;
  const auto& mesh = gltf.at("meshes").at(0);
  const auto& primitive = mesh.at("primitives").at(0);
  anim.positions = vec3(primitive.at("attributes").at("POSITION").get<int>());
  read(primitive.at("indices").get<int>(), 1, nullptr, &anim.indices);
  for (std::uint32_t i : anim.indices) {
    if (i >= anim.positions.size()) Fail(path, "an index beyond the vertices");
  }
  for (const auto& target : primitive.at("targets")) {
    anim.target_offsets.push_back(vec3(target.at("POSITION").get<int>()));
  }
  for (const auto& name : mesh.at("extras").at("targetNames")) anim.target_names.push_back(name);
  if (anim.target_names.size() != anim.target_offsets.size())
    Fail(path, "one target name per morph target expected");
  const auto& animation = gltf.at("animations").at(0);
  const auto& channel = animation.at("channels").at(0);
  if (channel.at("target").at("path") != "weights")
    Fail(path, "the channel does not drive weights");
  const auto& sampler = animation.at("samplers").at(channel.at("sampler").get<int>());
  anim.interpolation = sampler.value("interpolation", "LINEAR");
  read(sampler.at("input").get<int>(), 1, &anim.times_s, nullptr);
  std::vector<float> flat;
  read(sampler.at("output").get<int>(), 1, &flat, nullptr);
  const std::size_t k = anim.target_names.size();
  if (flat.size() != anim.times_s.size() * k)
    Fail(path, "output is not one weight per target per key");
  anim.weights.assign(k, {});
  for (std::size_t key = 0; key < anim.times_s.size(); ++key) {
    for (std::size_t t = 0; t < k; ++t) anim.weights[t].push_back(flat[key * k + t]);
  }
  return anim;
}

}  // namespace labial::faces::testing
