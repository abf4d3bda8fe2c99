#include "faces/gltf.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/data_dir.h"

namespace labial::faces {
namespace {

using nlohmann::json;

constexpr int kFloat = 5126;           // componentType FLOAT
constexpr int kUnsignedInt = 5125;     // componentType UNSIGNED_INT
constexpr int kArrayBuffer = 34962;    // bufferView target: vertex attributes
constexpr int kElementBuffer = 34963;  // bufferView target: indices
constexpr double kMetresPerMm = 0.001;

// The BIN chunk under construction and the JSON arrays that describe it.
class BinaryBuffer {
 public:
  // Appends `values` as a new bufferView (4-byte aligned) and an accessor; returns the accessor.
  template <typename T>
  int Add(const std::vector<T>& values, int component_type, const char* type, int count, int target,
          json min = nullptr, json max = nullptr) {
    while (bytes_.size() % 4 != 0) bytes_.push_back('\0');
    const std::size_t offset = bytes_.size();
    const std::size_t length = values.size() * sizeof(T);
    bytes_.resize(offset + length);
    if (length > 0) std::memcpy(bytes_.data() + offset, values.data(), length);
    json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    if (target != 0) view["target"] = target;
    views_.push_back(view);
    json accessor = {{"bufferView", views_.size() - 1},
                     {"componentType", component_type},
                     {"count", count},
                     {"type", type}};
    if (!min.is_null()) accessor["min"] = min;
    if (!max.is_null()) accessor["max"] = max;
    accessors_.push_back(accessor);
    return static_cast<int>(accessors_.size() - 1);
  }
  // A VEC3 float accessor with its bounds (POSITION accessors must carry min and max).
  int AddVec3(const std::vector<Eigen::Vector3d>& points, double scale) {
    std::vector<float> flat;
    std::array<float, 3> lo{}, hi{};
    lo.fill(std::numeric_limits<float>::infinity());
    hi.fill(-std::numeric_limits<float>::infinity());
    for (const Eigen::Vector3d& p : points) {
      for (int k = 0; k < 3; ++k) {
        const auto value = static_cast<float>(p[k] * scale);
        flat.push_back(value);
        lo[k] = std::min(lo[k], value);
        hi[k] = std::max(hi[k], value);
      }
    }
    return Add(flat, kFloat, "VEC3", static_cast<int>(points.size()), kArrayBuffer, lo, hi);
  }

  std::string& bytes() { return bytes_; }
  json& views() { return views_; }
  json& accessors() { return accessors_; }

 private:
  std::string bytes_;
  json views_ = json::array();
  json accessors_ = json::array();
};

void AppendU32(std::string* out, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

// The two chunks of a .glb, each padded to 4 bytes (JSON with spaces, BIN with zeros).
std::string Glb(std::string json_text, std::string bin) {
  while (json_text.size() % 4 != 0) json_text.push_back(' ');
  while (bin.size() % 4 != 0) bin.push_back('\0');
  std::string out = "glTF";
  AppendU32(&out, 2);
  AppendU32(&out, static_cast<std::uint32_t>(12 + 8 + json_text.size() + 8 + bin.size()));
  AppendU32(&out, static_cast<std::uint32_t>(json_text.size()));
  out += "JSON";
  out += json_text;
  AppendU32(&out, static_cast<std::uint32_t>(bin.size()));
  out.append("BIN\0", 4);
  out += bin;
  return out;
}

}  // namespace

std::string GltfBinary(const LipMesh& mesh, const ParamTracks& tracks, const std::string& name) {
  BinaryBuffer buffer;
  const int positions = buffer.AddVec3(mesh.base, kMetresPerMm);
  std::vector<std::uint32_t> indices;
  for (const auto& t : mesh.triangles) indices.insert(indices.end(), t.begin(), t.end());
  const int index_accessor =
      buffer.Add(indices, kUnsignedInt, "SCALAR", static_cast<int>(indices.size()), kElementBuffer);
  json targets = json::array(), target_names = json::array(), rest_weights = json::array();
  for (const LipMesh::Target& t : mesh.targets) {
    targets.push_back({{"POSITION", buffer.AddVec3(t.offsets, kMetresPerMm)}});
    target_names.push_back(t.name);
    rest_weights.push_back(0.0);
  }
  json primitive = {{"attributes", {{"POSITION", positions}}},
                    {"indices", index_accessor},
                    {"material", 0},
                    {"mode", 4},
                    {"targets", targets}};
  json gltf = {
      {"asset", {{"version", "2.0"}, {"generator", std::string("labial ") + Version()}}},
      {"scene", 0},
      {"scenes", json::array({{{"name", name}, {"nodes", json::array({0})}}})},
      {"nodes", json::array({{{"name", name}, {"mesh", 0}}})},
      {"materials", json::array({{{"name", "lips"},
                                  {"doubleSided", true},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.72, 0.32, 0.32, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.6}}}}})},
      {"meshes", json::array({{{"name", name},
                               {"primitives", json::array({primitive})},
                               {"weights", rest_weights},
                               {"extras", {{"targetNames", target_names}}}}})},
  };
  if (tracks.num_frames() > 0 && !mesh.targets.empty()) {
    std::vector<float> times, weights;
    for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
      times.push_back(static_cast<float>(static_cast<double>(f) / tracks.rate_hz));
      double params[kNumLabialParams];
      for (int p = 0; p < kNumLabialParams; ++p)
        params[p] = tracks.values(static_cast<Eigen::Index>(f), p);
      for (double w : mesh.Weights(params)) weights.push_back(static_cast<float>(w));
    }
    const int input = buffer.Add(times, kFloat, "SCALAR", static_cast<int>(times.size()), 0,
                                 json::array({times.front()}), json::array({times.back()}));
    const int output = buffer.Add(weights, kFloat, "SCALAR", static_cast<int>(weights.size()), 0);
    gltf["animations"] = json::array(
        {{{"name", name},
          {"channels",
           json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}})},
          {"samplers",
           json::array({{{"input", input}, {"output", output}, {"interpolation", "LINEAR"}}})}}});
  }
  gltf["accessors"] = buffer.accessors();
  gltf["bufferViews"] = buffer.views();
  gltf["buffers"] = json::array({{{"byteLength", buffer.bytes().size()}}});
  return Glb(gltf.dump(), buffer.bytes());
}

}  // namespace labial::faces
