#include "params/labial_params.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string AxisName(int axis, int sign) {
  if (axis < 0) return "";
  return std::string(sign < 0 ? "-" : "") + "xyz"[axis];
}

// The parameter's value for one set of marker positions (rows of `pos`: one per marker of the
// definition, in its order).
double Evaluate(const ParamDefinition& d, const Eigen::Matrix<double, Eigen::Dynamic, 3>& pos) {
  double v;
  if (d.kind == ParamDefinition::Kind::kDistance) {
    const Eigen::RowVector3d diff = pos.row(1) - pos.row(0);
    v = d.axis < 0 ? diff.norm() : d.axis_sign * diff[d.axis];
  } else {
    v = d.axis_sign * pos.col(d.axis).mean();
  }
  return d.scale * v;
}

}  // namespace

std::string ParamDefinition::Problem() const {
  if (kind == Kind::kDistance && markers.size() != 2) {
    return fmt::format("distance needs exactly 2 markers, got {}", markers.size());
  }
  if (kind == Kind::kMeanOf && markers.empty()) return "mean_of needs at least one marker";
  if (kind == Kind::kMeanOf && axis < 0) return "mean_of needs an axis";
  if (axis > 2) return fmt::format("axis {} is not x, y or z", axis);
  if (axis_sign != 1 && axis_sign != -1) return "axis sign must be +1 or -1";
  if (!std::isfinite(scale) || scale == 0.0) return "scale must be finite and non-zero";
  return "";
}

std::string ParamDefinition::ToString() const {
  std::string names;
  for (const std::string& m : markers) names += (names.empty() ? "" : ", ") + m;
  std::string s = fmt::format("{}({})", kind == Kind::kDistance ? "distance" : "mean_of", names);
  if (axis >= 0) s += " along " + AxisName(axis, axis_sign);
  if (deviation) s += ", deviation";
  if (scale != 1.0) s += fmt::format(", x{}", scale);
  return s;
}

ParamDefinition ParamDefinition::FromMapping(const ParamMapping& mapping) {
  ParamDefinition d;
  d.kind = mapping.kind == MappingKind::kDistance ? Kind::kDistance : Kind::kMeanOf;
  d.markers = mapping.markers;
  d.axis = mapping.axis;
  d.axis_sign = mapping.axis_sign;
  d.deviation = mapping.deviation;
  return d;
}

ParamDefinitions DefinitionsFromManifest(const MarkerSetup& markers) {
  ParamDefinitions defs;
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (markers.params[p]) defs[p] = ParamDefinition::FromMapping(*markers.params[p]);
  }
  return defs;
}

ParamTracks ComputeParams(const MarkerTracks& tracks, const ParamDefinitions& definitions,
                          const ParamOptions& options, std::vector<std::string>* missing) {
  const Eigen::Index frames = tracks.positions.rows();
  if (tracks.positions.cols() != static_cast<Eigen::Index>(3 * tracks.num_markers())) {
    throw DataError(fmt::format("marker tracks: {} columns for {} markers", tracks.positions.cols(),
                                tracks.num_markers()));
  }
  ParamTracks out;
  out.rate_hz = tracks.rate_hz;
  out.start_s = tracks.start_s;
  out.values = Eigen::MatrixXd::Constant(frames, kNumLabialParams, kNaN);
  for (int p = 0; p < kNumLabialParams; ++p) {
    const char* pname = LabialParamName(static_cast<LabialParam>(p));
    out.available[p] = false;
    if (!definitions[p]) {
      if (missing) missing->push_back(fmt::format("{}: no definition", pname));
      continue;
    }
    const ParamDefinition& d = *definitions[p];
    if (const std::string problem = d.Problem(); !problem.empty()) {
      throw DataError(fmt::format("{} definition {}: {}", pname, d.ToString(), problem));
    }
    std::vector<int> index;
    std::string absent;
    for (const std::string& name : d.markers) {
      const int i = tracks.MarkerIndex(name);
      if (i < 0) absent += (absent.empty() ? "" : ", ") + name;
      index.push_back(i);
    }
    if (!absent.empty()) {
      if (missing) missing->push_back(fmt::format("{}: no marker {}", pname, absent));
      continue;
    }
    const int k = static_cast<int>(index.size());
    Eigen::Matrix<double, Eigen::Dynamic, 3> pos(k, 3);
    for (Eigen::Index f = 0; f < frames; ++f) {
      bool gap = false;
      for (int j = 0; j < k; ++j) {
        pos.row(j) = tracks.positions.block<1, 3>(f, 3 * index[j]);
        gap = gap || !pos.row(j).allFinite();
      }
      if (!gap) out.values(f, p) = Evaluate(d, pos);
    }
    out.available[p] = true;
    if (!d.deviation) continue;
    // The value at the reference (mean) marker positions.
    Eigen::Matrix<double, Eigen::Dynamic, 3> ref(k, 3);
    for (int j = 0; j < k; ++j) {
      bool found = false;
      for (const TemplateMarker& t : options.reference_positions) {
        if (t.name == d.markers[j]) {
          ref.row(j) = t.position_mm.transpose();
          found = true;
        }
      }
      if (found) continue;
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      int count = 0;
      for (Eigen::Index f = 0; f < frames; ++f) {
        const Eigen::RowVector3d r = tracks.positions.block<1, 3>(f, 3 * index[j]);
        if (r.allFinite()) {
          sum += r;
          ++count;
        }
      }
      ref.row(j) = count ? Eigen::RowVector3d(sum / count) : Eigen::RowVector3d::Constant(kNaN);
    }
    out.values.col(p).array() -= Evaluate(d, ref);
  }
  return out;
}

}  // namespace labial
