#ifndef LABIAL_PARAMS_ITEM_PARAMS_H_
#define LABIAL_PARAMS_ITEM_PARAMS_H_

// The parameter stage for one manifest item whose recording is a tracks file: read the tracks
// (our .h5 track file, C3D, TRC, BTS TDF (params/mocap_tracks.h), a Haskins .mat, an EMU .json
// bundle), compute LA, PR, ST, JA from the marker
// map or the EMA sensor set, and smooth them with the GCV smoothing spline. Training and the main
// job call LoadItemParams; `labial params` and `labial import ema` are thin layers over it.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/annotation/annotation.h"
#include "core/io/manifest.h"
#include "core/numerics/smoothing_spline.h"
#include "core/tracks.h"
#include "params/labial_params.h"

namespace labial {

struct ItemParamsOptions {
  // Smoothing of each parameter (GCV unless spline.lam >= 0); gaps up to max_gap_s are filled.
  ResampleOptions smoothing;
  bool smooth = true;  // false: the raw parameters
  // EMA: the sensor-set file (empty: data/ema/sensor_sets.yaml) and the set to use (empty: the
  // first that applies to the recording).
  std::filesystem::path ema_sensor_sets_file;
  std::string ema_sensor_set;
  bool Check() const { return smoothing.Check(); }
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
};

struct ItemParams {
  std::string item_id;
  std::string source_format;  // "h5", "c3d", "trc", "tdf", "mat", "json"
  MarkerTracks markers;       // the tracks the parameters came from (EMA: the sensors)
  ParamTracks raw;            // before smoothing
  ParamTracks params;         // smoothed (== raw when options.smooth is false)
  // The phone intervals when the recording carries them (EMA), else nullopt (the item's annotation
  // file is read by whoever needs it).
  std::optional<Tier> phones;
  std::string phone_set;                          // "arpabet", "sampa", or empty
  std::string definitions_source;                 // "manifest marker map" or "EMA sensor set NAME"
  ParamDefinitions definitions;                   // what was used
  std::vector<std::string> unavailable;           // reasons, e.g. "ST: no definition"
  std::vector<SmoothingSplineSummary> smoothing;  // per parameter (empty entries if unavailable)
  std::size_t dropout_frames =
      0;  // EMA sensor samples (sensor x frame) that were dropouts, now gaps
};

// Smooths each available column of `params`; unavailable columns stay NaN.
ParamTracks SmoothParams(const ParamTracks& params, const ResampleOptions& options,
                         std::vector<SmoothingSplineSummary>* summaries = nullptr);

// EMA recording -> parameters with the sensor-set definitions.
ItemParams ParamsFromEma(const std::filesystem::path& file, const ItemParamsOptions& options);

// Marker tracks -> parameters with a manifest's marker map (and its template as the reference
// positions for deviations, when it has one).
ItemParams ParamsFromMarkers(const MarkerTracks& markers, const MarkerSetup& marker_setup,
                             const ItemParamsOptions& options);

// The item's recording must be a tracks file (.h5: markers of item `tracks.item` or the item's id,
// or, without markers, its params; .c3d / .trc / .tdf: motion capture, ReadMocapTracks; .mat /
// .json: EMA). For EMA the manifest's marker map is used
// when every marker it names is a sensor of the recording, else the EMA sensor set. Throws
// DataError naming the file and the item; UsageError for a stereo item (run `labial capture`
// first) and for options failing Check().
ItemParams LoadItemParams(const Manifest& manifest, const ManifestItem& item,
                          const ItemParamsOptions& options = ItemParamsOptions());

}  // namespace labial

#endif  // LABIAL_PARAMS_ITEM_PARAMS_H_
