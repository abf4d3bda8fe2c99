#ifndef LABIAL_PARAMS_LABIAL_PARAMS_H_
#define LABIAL_PARAMS_LABIAL_PARAMS_H_

// Marker (or EMA sensor) tracks -> the four labial parameters LA, PR, ST, JA in mm.
// Which markers make which parameter is data: a ParamDefinition per parameter, from the corpus
// manifest's marker map (core/io/manifest.h ParamMapping) or from an EMA sensor set
// (params/ema_sensor_sets.h). Nothing here knows a marker name.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/io/manifest.h"
#include "core/tracks.h"

namespace labial {

// How one parameter is computed from markers.
struct ParamDefinition {
  enum class Kind {
    // Euclidean distance between two markers; with an axis, the signed component of
    // (markers[1] - markers[0]) along it.
    kDistance,
    // Coordinate of the mean position of the markers along `axis` (axis required).
    kMeanOf,
  };
  Kind kind = Kind::kDistance;
  std::vector<std::string> markers;  // distance: exactly 2; mean_of: 1 or more
  int axis = -1;                     // 0 x, 1 y, 2 z of the (head) frame; -1 none
  int axis_sign = 1;                 // -1 for "-x", "-y", "-z"
  // Report the deviation from the value at the mean marker positions (the reference positions,
  // see ParamOptions) instead of the absolute value.
  bool deviation = false;
  // Multiplies the result (e.g. 2 when one mouth-corner sensor stands for the corner distance
  // of a symmetric face). 1 for manifest marker maps.
  double scale = 1.0;

  // Empty when valid, else what is wrong.
  std::string Problem() const;
  // "distance(UL, LL)", "mean_of(UL, LL) along -z, deviation", for reports.
  std::string ToString() const;
  static ParamDefinition FromMapping(const ParamMapping& mapping);
};

// Per LabialParam (LA, PR, ST, JA); nullopt: the layout cannot give it (unavailable).
using ParamDefinitions = std::array<std::optional<ParamDefinition>, kNumLabialParams>;

// The definitions of a manifest's marker map.
ParamDefinitions DefinitionsFromManifest(const MarkerSetup& markers);

struct ParamOptions {
  // Reference positions for `deviation`: the template's mean marker positions when given (name ->
  // position in the head frame), else the item's own mean marker positions (over frames without a
  // gap for that marker).
  std::vector<TemplateMarker> reference_positions;
  // A frame where some marker of a parameter is a gap gives a gap (NaN) in that parameter.
  bool Check() const { return true; }
};

// Computes the parameters from marker tracks (in the head frame for stereo recordings; EMA is
// already head-corrected). A parameter without a definition, or whose markers the tracks lack,
// is unavailable (available = false, all NaN). `missing`, when given, receives for each
// unavailable parameter the reason ("ST: no definition", "ST: no marker ML").
// Throws DataError when a definition is invalid (Problem() not empty).
ParamTracks ComputeParams(const MarkerTracks& tracks, const ParamDefinitions& definitions,
                          const ParamOptions& options = ParamOptions(),
                          std::vector<std::string>* missing = nullptr);

}  // namespace labial

#endif  // LABIAL_PARAMS_LABIAL_PARAMS_H_
