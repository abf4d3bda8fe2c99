#include "training/training_items.h"

#include <chrono>
#include <ctime>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/track_file.h"
#include "core/log.h"
#include "params/ema_import.h"

namespace labial {
namespace {

bool IsEma(const ManifestItem& item) {
  return item.recording_kind == RecordingKind::kTracks &&
         (item.tracks.format == TracksFormat::kEmaMat ||
          item.tracks.format == TracksFormat::kEmuJson);
}

}  // namespace

std::vector<TrainingItem> LoadTrainingItems(const Manifest& manifest, const Inventory& inventory,
                                            const TrainingItemsOptions& options,
                                            Progress* progress) {
  if (!options.Check()) throw UsageError("training items: invalid parameter options");
  SymbolMap map = SymbolMap::AllBuiltin(manifest.speaker.language);
  if (!options.symbol_map_file.empty()) {
    const SymbolMap user = SymbolMap::LoadFile(options.symbol_map_file);
    inventory.CheckMap(user, options.symbol_map_file);
    map.MergeOverriding(user);
  }
  std::unique_ptr<TrackFileReader> params_file;
  if (!options.params_file.empty()) {
    params_file = std::make_unique<TrackFileReader>(options.params_file);
  }

  std::vector<const ManifestItem*> chosen;
  for (const ManifestItem& item : manifest.items) {
    if (options.train_split_only && item.split != Split::kTrain) continue;
    chosen.push_back(&item);
  }
  ReportStart(progress, "loading training items", chosen.size());
  std::vector<TrainingItem> out;
  out.reserve(chosen.size());
  for (const ManifestItem* item : chosen) {
    const std::string place = "item " + item->id;
    TrainingItem t;
    t.id = item->id;
    t.category = item->category;
    t.split = item->split;
    std::optional<Tier> recording_phones;
    if (params_file) {
      if (!params_file->HasParams(item->id)) {
        throw DataError(options.params_file, place,
                        "no parameter tracks for this item (/items/" + item->id + "/params)");
      }
      t.params = params_file->ReadParams(item->id);
      if (!item->annotation && IsEma(*item)) {
        EmaRecording rec = ReadEmaFile(item->tracks.file.path);
        if (!rec.phones.intervals.empty()) recording_phones = std::move(rec.phones);
      }
    } else if (options.use_recorded_params && item->recording_kind == RecordingKind::kTracks &&
               item->tracks.format == TracksFormat::kLabialHdf5 &&
               TrackFileReader(item->tracks.file.path)
                   .HasParams(item->tracks.item.empty() ? item->id : item->tracks.item)) {
      t.params = TrackFileReader(item->tracks.file.path)
                     .ReadParams(item->tracks.item.empty() ? item->id : item->tracks.item);
    } else {
      if (item->recording_kind == RecordingKind::kStereo) {
        throw UsageError(fmt::format(
            "{}: item {} is a stereo recording: run `labial capture` and `labial params` first "
            "and pass --params",
            manifest.path.string(), item->id));
      }
      ItemParams ip = LoadItemParams(manifest, *item, options.item_params);
      t.params = std::move(ip.params);
      if (ip.phones) recording_phones = std::move(ip.phones);
    }
    Tier tier;
    if (item->annotation) {
      tier = ReadPhoneTier(item->annotation->file.path, item->annotation->tier,
                           item->annotation->read);
    } else if (recording_phones) {
      tier = std::move(*recording_phones);
      if (tier.source_file.empty()) tier.source_file = item->tracks.file.path;
    } else {
      throw DataError(manifest.path, item->line > 0 ? LinePlace(item->line) : place,
                      "item " + item->id +
                          " has no annotation and its recording carries no phones; training "
                          "needs a phone segmentation");
    }
    t.phones = MapTier(tier, inventory, map);
    t.phones.language = inventory.language();
    out.push_back(std::move(t));
    ReportAdvance(progress);
  }
  ReportFinish(progress);
  return out;
}

ReferenceSetMetadata MetadataFor(const Manifest& manifest) {
  ReferenceSetMetadata m;
  m.speaker = manifest.speaker.id;
  m.language = manifest.speaker.language;
  m.tool_version = Version();
  m.manifest_sha256 = manifest.sha256;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  m.created_utc = buffer;
  return m;
}

}  // namespace labial
