#include "params/item_params.h"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/fingerprint.h"
#include "core/io/track_file.h"
#include "core/log.h"
#include "params/ema_import.h"
#include "params/ema_sensor_sets.h"
#include "params/mocap_tracks.h"
#include "tracking/head_motion.h"

namespace labial {
namespace {

void Finish(ItemParams* out, const ItemParamsOptions& options) {
  out->params =
      options.smooth ? SmoothParams(out->raw, options.smoothing, &out->smoothing) : out->raw;
}

bool MapFitsSensors(const MarkerSetup& setup, const MarkerTracks& tracks) {
  bool any = false;
  for (const auto& m : setup.params) {
    if (!m) continue;
    any = true;
    for (const std::string& name : m->markers) {
      if (tracks.MarkerIndex(name) < 0) return false;
    }
  }
  return any;
}

}  // namespace

std::map<std::string, std::string> ItemParamsOptions::ToMap() const {
  std::map<std::string, std::string> map = {{"smooth", OptionValue(smooth)},
                                            {"ema_sensor_sets_file", ema_sensor_sets_file.string()},
                                            {"ema_sensor_set", ema_sensor_set}};
  for (const auto& [name, value] : smoothing.ToMap()) map.emplace("smoothing." + name, value);
  return map;
}

ParamTracks SmoothParams(const ParamTracks& params, const ResampleOptions& options,
                         std::vector<SmoothingSplineSummary>* summaries) {
  ParamTracks out = params;
  if (summaries) summaries->assign(kNumLabialParams, SmoothingSplineSummary{});
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!params.available[p]) continue;
    const Eigen::VectorXd col = params.values.col(p);
    if (!col.array().isFinite().any()) continue;
    SmoothingSplineSummary s;
    out.values.col(p) = SmoothUniform(col, params.rate_hz, options, &s);
    if (summaries) (*summaries)[p] = s;
  }
  return out;
}

ItemParams ParamsFromMarkers(const MarkerTracks& markers, const MarkerSetup& marker_setup,
                             const ItemParamsOptions& options) {
  if (!options.Check()) throw UsageError("params: invalid options");
  ItemParams out;
  out.markers = markers;
  out.definitions = DefinitionsFromManifest(marker_setup);
  out.definitions_source = "manifest marker map";
  ParamOptions popt;
  popt.reference_positions = marker_setup.template_markers;
  // Axis-based parameters (PR along the head's forward axis) are defined in the head frame: world-
  // frame tracks (imported, simulated) are aligned on the rigid markers' template positions first,
  // as capture does for stereo recordings.
  if (markers.frame != MarkerFrame::kHead) {
    std::vector<Eigen::Vector3d> reference;
    for (const std::string& name : marker_setup.rigid) {
      for (const TemplateMarker& marker : marker_setup.template_markers) {
        if (marker.name == name) reference.push_back(marker.position_mm);
      }
    }
    if (reference.size() >= 3 && reference.size() == marker_setup.rigid.size()) {
      out.markers = RemoveHeadMotion(markers, marker_setup.rigid, reference, HeadMotionOptions());
    } else {
      Log().warn(
          "params: marker tracks are in the world frame and the manifest names fewer than 3 "
          "rigid template markers; head motion is not removed");
    }
  }
  out.raw = ComputeParams(out.markers, out.definitions, popt, &out.unavailable);
  Finish(&out, options);
  return out;
}

ItemParams ParamsFromEma(const std::filesystem::path& file, const ItemParamsOptions& options) {
  if (!options.Check()) throw UsageError("params: invalid options");
  EmaRecording rec = ReadEmaFile(file);
  const std::vector<EmaSensorSet> sets = options.ema_sensor_sets_file.empty()
                                             ? DefaultEmaSensorSets()
                                             : LoadEmaSensorSets(options.ema_sensor_sets_file);
  const EmaSensorSet& set = ChooseSensorSet(sets, rec, options.ema_sensor_set);
  ItemParams out;
  out.item_id = rec.name;
  out.source_format = rec.format;
  out.definitions = set.params;
  out.definitions_source = "EMA sensor set " + set.name;
  out.raw = ComputeParams(rec.sensors, set.params, ParamOptions(), &out.unavailable);
  out.markers = std::move(rec.sensors);
  out.dropout_frames = rec.dropout_frames;
  if (!rec.phones.intervals.empty()) out.phones = std::move(rec.phones);
  out.phone_set = rec.phone_set;
  Finish(&out, options);
  return out;
}

ItemParams LoadItemParams(const Manifest& manifest, const ManifestItem& item,
                          const ItemParamsOptions& options) {
  if (!options.Check()) throw UsageError("params: invalid options");
  if (item.recording_kind != RecordingKind::kTracks) {
    throw UsageError(fmt::format(
        "item {} is a stereo recording: run `labial capture` to get its marker tracks first",
        item.id));
  }
  const std::filesystem::path& file = item.tracks.file.path;
  const std::string place = "item " + item.id;
  ItemParams out;
  switch (item.tracks.format) {
    case TracksFormat::kLabialHdf5: {
      TrackFileReader reader(file);
      const std::string id = item.tracks.item.empty() ? item.id : item.tracks.item;
      if (!reader.HasItem(id))
        throw DataError(file, place, fmt::format("no item '{}' in the track file", id));
      if (reader.HasMarkers(id)) {
        out = ParamsFromMarkers(reader.ReadMarkers(id), manifest.markers, options);
      } else if (reader.HasParams(id)) {
        out.raw = reader.ReadParams(id);
        out.definitions_source = "track file params";
        for (int p = 0; p < kNumLabialParams; ++p) {
          if (!out.raw.available[p]) {
            out.unavailable.push_back(fmt::format("{}: unavailable in the track file",
                                                  LabialParamName(static_cast<LabialParam>(p))));
          }
        }
        Finish(&out, options);
      } else {
        throw DataError(file, place, fmt::format("item '{}' has neither markers nor params", id));
      }
      out.source_format = "h5";
      break;
    }
    case TracksFormat::kEmaMat:
    case TracksFormat::kEmuJson: {
      EmaRecording rec = ReadEmaFile(file);
      if (MapFitsSensors(manifest.markers, rec.sensors)) {
        out = ParamsFromMarkers(rec.sensors, manifest.markers, options);
        out.source_format = rec.format;
        out.dropout_frames = rec.dropout_frames;
        if (!rec.phones.intervals.empty()) out.phones = std::move(rec.phones);
        out.phone_set = rec.phone_set;
      } else {
        out = ParamsFromEma(file, options);
      }
      break;
    }
    case TracksFormat::kC3d:
    case TracksFormat::kTrc:
    case TracksFormat::kTdf: {
      MocapTracks mocap = ReadMocapTracks(file, item.tracks.format, manifest.markers);
      Log().debug("item {}: {} from {} ({} frames at {} Hz, {} markers)", item.id, mocap.source,
                  file.string(), mocap.tracks.num_frames(), mocap.tracks.rate_hz,
                  mocap.tracks.num_markers());
      for (const std::string& note : mocap.notes) {
        Log().info("item {}: {}: {}", item.id, file.string(), note);
      }
      out = ParamsFromMarkers(mocap.tracks, manifest.markers, options);
      out.source_format = TracksFormatName(item.tracks.format);
      break;
    }
  }
  out.item_id = item.id;
  return out;
}

}  // namespace labial
