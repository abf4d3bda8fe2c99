#ifndef LABIAL_TRAINING_TRAINING_ITEMS_H_
#define LABIAL_TRAINING_TRAINING_ITEMS_H_

// Building training items from a corpus manifest, from any ingest path: parameter tracks from a
// params file (`labial params`, `labial capture`, the main job), or computed from the items' track
// recordings (our .h5 track files, Haskins .mat and EMU .json EMA recordings) with params/; phones
// from the item's annotation file, or, without one, from the EMA recording's own segmentation;
// labels mapped onto the manifest language's inventory (core/phonetics).

#include <filesystem>
#include <vector>

#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "core/phonetics/symbol_map.h"
#include "core/progress.h"
#include "params/item_params.h"
#include "training/training.h"

namespace labial {

struct TrainingItemsOptions {
  // A track file holding /items/<id>/params for every item used; empty: compute the parameters
  // from each item's recording (a tracks file; stereo items need `labial capture` first).
  std::filesystem::path params_file;
  ItemParamsOptions item_params;
  // A user symbol map (core/phonetics/symbol_map.h format) whose entries override the built-in
  // maps of the language; empty: the built-in maps only.
  std::filesystem::path symbol_map_file;
  // Without a params file: for an item whose recording is one of our .h5 track files that already
  // holds parameter tracks for it (/items/<id>/params: the main job's, or a simulator's ground
  // truth), use those instead of recomputing them from its markers.
  bool use_recorded_params = false;
  // Load items of split `train` only.
  bool train_split_only = true;

  bool Check() const { return item_params.Check(); }
};

// One TrainingItem per manifest item used, in manifest order. Throws DataError naming the file
// and item for a missing params entry, an item without phones, or an unknown label (with its
// line); UsageError for a stereo item without a params file. `progress` may be null.
std::vector<TrainingItem> LoadTrainingItems(const Manifest& manifest, const Inventory& inventory,
                                            const TrainingItemsOptions& options,
                                            Progress* progress);

// The metadata of a set trained from `manifest` now (speaker, language, tool version, manifest
// SHA-256, UTC time).
ReferenceSetMetadata MetadataFor(const Manifest& manifest);

}  // namespace labial

#endif  // LABIAL_TRAINING_TRAINING_ITEMS_H_
