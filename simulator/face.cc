#include "simulator/face.h"

#include <cmath>

#include "simulator/random.h"

namespace labial::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Def {
  const char* name;
  bool rigid;
};

// Marker order: rigid first, then lips, then chin, jaw and cheeks.
constexpr Def kMarkers[] = {
    {"F1", true},    {"F2", true},    {"F3", true},    {"NB", true},     // forehead, nose bridge
    {"UL", false},   {"LL", false},                                      // inner lip midpoints
    {"UIL", false},  {"UIR", false},  {"LIL", false},  {"LIR", false},   // inner contour sides
    {"ULO", false},  {"LLO", false},                                     // outer midpoints
    {"ULOL", false}, {"ULOR", false}, {"LLOL", false}, {"LLOR", false},  // outer contour sides
    {"LC", false},   {"RC", false},                                      // lip corners
    {"CH", false},                                                       // chin
    {"JL1", false},  {"JR1", false},  {"JL2", false},  {"JR2", false},   // jaw line
    {"CKL", false},  {"CKR", false},                                     // cheeks
};

// Depth of the face surface at lateral position x (horizontal curvature radius 65 mm).
double SurfaceZ(double x) { return -x * x / (2.0 * 65.0); }

}  // namespace

FaceModel::FaceModel(const Speaker& speaker)
    : closure_mm_(speaker.closure_mm),
      half_width_mm_(0.5 * speaker.mouth_width_mm),
      scale_(speaker.face_scale) {
  for (const Def& d : kMarkers) markers_.push_back({d.name, Eigen::Vector3d::UnitZ(), d.rigid});
  // Normals from the rest shape: horizontal curvature of the face, jaw markers facing down-out.
  const Eigen::Matrix3Xd rest = Template();
  for (std::size_t m = 0; m < markers_.size(); ++m) {
    const Eigen::Vector3d p = rest.col(static_cast<Eigen::Index>(m));
    Eigen::Vector3d n(p.x() / 65.0, 0.0, 1.0);
    const std::string& name = markers_[m].name;
    if (name == "CH") n = Eigen::Vector3d(0.0, -0.45, 1.0);
    if (name[0] == 'J') n = Eigen::Vector3d(p.x() / 50.0, -0.5, 1.0);
    if (name[0] == 'F') n = Eigen::Vector3d(p.x() / 80.0, 0.25, 1.0);
    markers_[m].normal = n.normalized();
  }
}

std::vector<std::string> FaceModel::names() const {
  std::vector<std::string> out;
  for (const auto& m : markers_) out.push_back(m.name);
  return out;
}

std::vector<std::string> FaceModel::rigid_names() const {
  std::vector<std::string> out;
  for (const auto& m : markers_) {
    if (m.rigid) out.push_back(m.name);
  }
  return out;
}

int FaceModel::Index(const std::string& name) const {
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    if (markers_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Matrix3Xd FaceModel::Template() const { return Pose({closure_mm_, 0.0, 0.0, 0.0}); }

Eigen::Matrix3Xd FaceModel::Pose(const std::array<double, kNumLabialParams>& v) const {
  const double la = v[0], pr = v[1], st = v[2], ja = v[3];
  const double s = scale_;
  const double c = closure_mm_;
  const double gap = std::max(0.0, la - c);
  const double hw = half_width_mm_ * s + 0.5 * st;  // corner half-distance
  Eigen::Matrix3Xd p(3, markers_.size());
  int i = 0;
  auto put = [&](double x, double y, double z) { p.col(i++) = Eigen::Vector3d(x, y, z); };
  // Rigid.
  put(-28 * s, 98 * s, -20 * s);
  put(0, 103 * s, -16 * s);
  put(28 * s, 98 * s, -20 * s);
  put(0, 66 * s, 2 * s);
  // Inner lip midpoints: |UL - LL| = LA exactly (same x and z).
  const double y_ul = 0.5 * c + 0.4 * gap;
  const double y_ll = -0.5 * c - 0.6 * gap;
  put(0, y_ul, pr);
  put(0, y_ll, pr);
  // Inner contour sides, at 45 % of the corner distance; the opening narrows towards the corners.
  const double xi = 0.45 * hw;
  const double shape = std::sqrt(1.0 - 0.45 * 0.45);
  const double zi = SurfaceZ(xi) + 0.8 * pr;
  put(xi, 0.5 * c + 0.4 * gap * shape, zi);
  put(-xi, 0.5 * c + 0.4 * gap * shape, zi);
  put(xi, -0.5 * c - 0.6 * gap * shape, zi);
  put(-xi, -0.5 * c - 0.6 * gap * shape, zi);
  // Outer contour: the vermilion (8 mm upper, 10 mm lower) follows the inner contour, protruding
  // a little less.
  put(0, y_ul + 8.0 * s, 0.9 * pr - 1.5 * s);
  put(0, y_ll - 10.0 * s, 0.9 * pr - 2.0 * s);
  const double xo = 0.5 * hw;
  const double zo = SurfaceZ(xo) + 0.75 * pr - 1.5 * s;
  put(xo, 0.5 * c + 0.4 * gap * 0.85 + 7.0 * s, zo);
  put(-xo, 0.5 * c + 0.4 * gap * 0.85 + 7.0 * s, zo);
  put(xo, -0.5 * c - 0.6 * gap * 0.85 - 8.5 * s, zo);
  put(-xo, -0.5 * c - 0.6 * gap * 0.85 - 8.5 * s, zo);
  // Corners: same y and z on both sides, so |LC - RC| = 2 hw = template + ST exactly.
  const double zc = SurfaceZ(half_width_mm_ * s) + 0.35 * pr;
  put(hw, -0.15 * gap, zc);
  put(-hw, -0.15 * gap, zc);
  // Chin: straight down with the jaw (and slightly back, the jaw rotates).
  put(0, -40 * s - ja, -9 * s - 0.25 * ja);
  // Jaw line, moving less towards the joint.
  put(34 * s, -32 * s - 0.75 * ja, -24 * s - 0.15 * ja);
  put(-34 * s, -32 * s - 0.75 * ja, -24 * s - 0.15 * ja);
  put(52 * s, -16 * s - 0.4 * ja, -42 * s);
  put(-52 * s, -16 * s - 0.4 * ja, -42 * s);
  // Cheeks: pulled out by stretching, down by the jaw.
  put(44 * s + 0.2 * st, 14 * s - 0.12 * ja, -24 * s + 0.1 * pr);
  put(-44 * s - 0.2 * st, 14 * s - 0.12 * ja, -24 * s + 0.1 * pr);
  return p;
}

HeadMotion::HeadMotion(const Speaker& speaker, std::uint64_t seed) {
  Rng rng(seed);
  const double rot = speaker.head_rotation_deg * kPi / 180.0;
  const double tra = speaker.head_translation_mm;
  constexpr int kComponents = 3;
  for (int axis = 0; axis < 6; ++axis) {
    const double rms = axis < 3 ? rot : tra;
    // Each sinusoid has rms amplitude/sqrt(2); scale so that the sum has the requested rms.
    const double amplitude = rms * std::sqrt(2.0 / kComponents);
    for (int k = 0; k < kComponents; ++k) {
      components_[axis].push_back(
          {amplitude * rng.Uniform(0.6, 1.4), rng.Uniform(0.1, 1.2), rng.Uniform(0, 2 * kPi)});
    }
  }
}

Eigen::Isometry3d HeadMotion::At(double t, const Eigen::Isometry3d& placement) const {
  double v[6];
  for (int axis = 0; axis < 6; ++axis) {
    v[axis] = 0.0;
    for (const Component& c : components_[axis]) {
      v[axis] += c.amplitude * std::sin(2 * kPi * c.frequency_hz * t + c.phase);
    }
  }
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  // Rotate about a point near the top of the neck (60 mm back, 70 mm down), as a head does.
  const Eigen::Vector3d pivot(0, -70, -60);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(v[1], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(v[0], Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(v[2], Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  motion.linear() = r;
  motion.translation() = pivot - r * pivot + Eigen::Vector3d(v[3], v[4], v[5]);
  return placement * motion;
}

}  // namespace labial::sim
