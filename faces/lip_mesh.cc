#include "faces/lip_mesh.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace labial::faces {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Depth of the face at lateral position x, mm (horizontal curvature radius 65 mm).
double SurfaceZ(double x) { return -x * x / (2.0 * 65.0); }

int Index(LabialParam p) { return static_cast<int>(p); }

}  // namespace

std::vector<Eigen::Vector3d> LipMeshGeometry(const GltfMap& map, const SpeakerValues& speaker,
                                             const std::array<double, kNumLabialParams>& params) {
  const int n = map.contour_points;
  // Each parameter's change from the speaker's rest (LA: from the closure); 0 when unavailable.
  const auto delta = [&](LabialParam p, double reference) {
    const double v = params[Index(p)];
    return std::isfinite(v) ? v - reference : 0.0;
  };
  const double gap = delta(LabialParam::kLA, speaker.closure_mm);
  const double pr = delta(LabialParam::kPR, speaker.rest_mm[Index(LabialParam::kPR)]);
  const double st = delta(LabialParam::kST, speaker.rest_mm[Index(LabialParam::kST)]);
  const double ja = delta(LabialParam::kJA, speaker.rest_mm[Index(LabialParam::kJA)]);
  const double half_width = 0.5 * map.mouth_width_mm;
  std::vector<Eigen::Vector3d> v(3 * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * kPi * i / n;
    const double c = std::cos(angle), s = std::sin(angle);
    const bool upper = s >= 0.0;
    const double lip = upper ? map.upper_lip_height_mm : map.lower_lip_height_mm;
    const double shape = std::pow(std::abs(s), 0.7);  // the vermilion thins towards the corners
    // Inner contour: the aperture shared 40 / 60 between the upper and the lower lip.
    const double x_inner = c * half_width + c * 0.5 * st;
    const double y_inner = s * (upper ? 0.4 : 0.6) * gap;
    const double forward = 0.8 + 0.2 * std::abs(s);
    v[i] = {x_inner, y_inner, SurfaceZ(c * half_width) + forward * pr};
    // Outer contour: the vermilion around it, protruding a little less.
    const double x_outer = c * (half_width + 2.0) + c * 0.5 * st;
    const double y_outer = y_inner + (upper ? 1.0 : -1.0) * lip * shape;
    v[n + i] = {x_outer, y_outer, SurfaceZ(c * (half_width + 2.0)) - 1.5 + 0.75 * forward * pr};
    // Skin ring, an ellipse around the lips: philtrum above (still), chin below (with the jaw,
    // and slightly back), narrower towards the chin.
    const double a = std::abs(s);
    const double x_skin = c * (half_width + 10.0) * (upper ? 1.0 : 1.0 - 0.3 * a) + c * 0.2 * st;
    double y_skin = 0.0, z_skin = SurfaceZ(c * (half_width + 10.0)) - 4.0;
    if (upper) {
      y_skin = (map.upper_lip_height_mm + 8.0) * a;
    } else {
      y_skin = -(map.lower_lip_height_mm + map.chin_height_mm) * a - ja * (0.5 + 0.5 * a);
      z_skin -= 0.25 * ja * a + 6.0 * a;
    }
    v[2 * n + i] = {x_skin, y_skin, z_skin};
  }
  return v;
}

LipMesh BuildLipMesh(const GltfMap& map, const SpeakerValues& speaker) {
  LipMesh mesh;
  std::array<double, kNumLabialParams> from{};
  for (int p = 0; p < kNumLabialParams; ++p) from[p] = speaker.rest_mm[p];
  from[Index(LabialParam::kLA)] = speaker.closure_mm;
  const std::string where = "the gltf mapping (data/faces/gltf.yaml or --face-map)";
  for (const GltfMap::Target& t : map.targets) {
    LipMesh::Target target;
    target.name = t.name;
    target.param = Index(t.param);
    target.from_mm = t.from.Resolve(t.param, speaker, where);
    target.to_mm = t.to.Resolve(t.param, speaker, where);
    if (!(std::abs(target.to_mm - target.from_mm) > 1e-9)) {
      throw DataError(
          where, "targets." + t.name,
          fmt::format("`from` and `to` are both {:.3f} mm for this speaker", target.from_mm));
    }
    const double rest = target.param == Index(LabialParam::kLA) ? speaker.closure_mm
                                                                : speaker.rest_mm[target.param];
    target.rest_weight = (rest - target.from_mm) / (target.to_mm - target.from_mm);
    from[target.param] = target.from_mm;
    mesh.targets.push_back(target);
  }
  mesh.base = LipMeshGeometry(map, speaker, from);
  for (LipMesh::Target& target : mesh.targets) {
    std::array<double, kNumLabialParams> moved = from;
    moved[target.param] = target.to_mm;
    const std::vector<Eigen::Vector3d> shape = LipMeshGeometry(map, speaker, moved);
    target.offsets.resize(shape.size());
    for (std::size_t i = 0; i < shape.size(); ++i) target.offsets[i] = shape[i] - mesh.base[i];
  }
  const auto n = static_cast<std::uint32_t>(map.contour_points);
  for (std::uint32_t ring = 0; ring < 3; ++ring) {
    for (std::uint32_t i = 0; i < n; ++i) mesh.vertex_ring.push_back(static_cast<int>(ring));
  }
  // Bands between consecutive rings, counter-clockwise seen from the front.
  for (std::uint32_t ring = 0; ring < 2; ++ring) {
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t j = (i + 1) % n;
      const std::uint32_t a = ring * n + i, b = (ring + 1) * n + i, c = (ring + 1) * n + j,
                          d = ring * n + j;
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  }
  return mesh;
}

std::vector<double> LipMesh::Weights(const double* params) const {
  std::vector<double> w;
  for (const Target& t : targets) {
    const double p = params[t.param];
    w.push_back(std::isfinite(p) ? (p - t.from_mm) / (t.to_mm - t.from_mm) : t.rest_weight);
  }
  return w;
}

std::vector<Eigen::Vector3d> LipMesh::Pose(const std::vector<double>& weights) const {
  std::vector<Eigen::Vector3d> v = base;
  for (std::size_t k = 0; k < targets.size() && k < weights.size(); ++k) {
    for (std::size_t i = 0; i < v.size(); ++i) v[i] += weights[k] * targets[k].offsets[i];
  }
  return v;
}

}  // namespace labial::faces
