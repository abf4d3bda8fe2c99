#ifndef LABIAL_SYNTHESIS_TRAJECTORY_IO_H_
#define LABIAL_SYNTHESIS_TRAJECTORY_IO_H_

#include <filesystem>
#include <string>

#include "core/annotation/annotation.h"
#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "synthesis/synthesizer.h"

namespace labial {

// The phones of an annotation file in any supported format (core/annotation: TextGrid, .lab,
// .pho, .json), tier `tier` (empty: the first interval tier), mapped onto `inventory` with every
// built-in symbol map of its language (SAMPA, SPPAS with archiphonemes and fillers, IPA, espeak...)
// and, when given, a user map file overriding them. Throws DataError naming the file, the line
// and the symbol for an unknown label. `read`: how the file is read (.lab units).
PhoneSequence ReadPhonesFile(const std::filesystem::path& path, const Inventory& inventory,
                             const std::string& tier = "",
                             const std::filesystem::path& user_map = {},
                             const AnnotationReadOptions& read = {});

// Trajectories out. CSV: header `time_s,LA,PR,ST,JA`, one row per frame, times with 6 decimals,
// values in mm with 6 decimals, `nan` for a parameter that is not available. HDF5: a track file
// (core/io/track_file.h) with the tracks as /items/<item_id>/params. The format follows the
// extension (.csv, .h5, .hdf5); anything else is a UsageError. Written atomically.
void WriteTrajectory(const std::filesystem::path& path, const ParamTracks& tracks,
                     const std::string& item_id = "synthesis");
std::string TrajectoryCsv(const ParamTracks& tracks);

// The per-transition provenance as CSV: param,first_phone,last_phone,key,source,detail,t_min_s,
// t_max_s,vi,vf,c,t0,shift_mm; then a row per lip contact (source "contact", key "LA:p", vi and
// vf the closure, t_min_s..t_max_s the contact, c and t0 empty).
std::string ProvenanceCsv(const SynthesisResult& result);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_TRAJECTORY_IO_H_
