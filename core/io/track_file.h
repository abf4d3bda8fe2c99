#ifndef LABIAL_CORE_IO_TRACK_FILE_H_
#define LABIAL_CORE_IO_TRACK_FILE_H_

// The project's track file (HDF5): 3D marker tracks and labial parameter tracks of many items,
// one group per item, readable with h5py as they are. The layout is in core/io/FORMATS.md:
//
//   /                      attrs labial_format="tracks", format_version=1, labial_version
//   /items/<id>/markers    float64 (frames, markers, 3), attrs unit="mm", rate_hz, start_s,
//                          frame="world"|"head"; NaN = gap
//   /items/<id>/marker_names  vlen UTF-8 strings (markers,)
//   /items/<id>/params     float64 (frames, 4), attrs names=["LA","PR","ST","JA"], unit="mm",
//                          rate_hz, start_s, available=[1,1,0,1] (int64); unavailable -> NaN column
//   /items/<id>/<extra>    float64 (frames, columns), attrs unit, rate_hz, start_s, columns
//
// Files are written atomically (temporary name, then rename) and are byte-for-byte reproducible.
//
//   TrackFileWriter out(path);
//   out.AddMarkers("vcv_apa", markers);
//   out.AddParams("vcv_apa", params);
//   out.Commit();
//
//   TrackFileReader in(path);
//   for (const std::string& id : in.ItemIds()) { ParamTracks p = in.ReadParams(id); ... }

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/io/hdf5.h"
#include "core/tracks.h"

namespace labial {

// Written at the root as `format_version`; readers reject newer versions.
inline constexpr int kTrackFileFormatVersion = 1;

// A per-item table beside markers and params (residuals, reprojection errors, per-frame
// confidences): frames x columns, float64.
struct ExtraTrack {
  double rate_hz = 0.0;  // 0 when the rows are not samples in time
  double start_s = 0.0;
  std::string unit;                  // e.g. "mm", "px"; may be empty
  std::vector<std::string> columns;  // one name per column, or empty
  Eigen::MatrixXd values;            // rows x columns; NaN allowed
};

// Writes a track file. Items may be added in any order and markers/params/extras of an item in
// any order; each (item, dataset) once. Nothing appears at `path` before Commit(); without Commit()
// the temporary file is removed.
class TrackFileWriter {
 public:
  explicit TrackFileWriter(std::filesystem::path path,
                           const hdf5::DatasetOptions& options = hdf5::DatasetOptions());
  ~TrackFileWriter();
  TrackFileWriter(const TrackFileWriter&) = delete;
  TrackFileWriter& operator=(const TrackFileWriter&) = delete;

  // Item ids: non-empty, no '/', not "." or "..". Throws DataError (naming the file and the item)
  // on a bad id, a dataset written twice, names.size() != positions.cols() / 3, a non-positive
  // rate, or duplicate marker names.
  void AddMarkers(const std::string& item_id, const MarkerTracks& tracks);
  void AddParams(const std::string& item_id, const ParamTracks& params);
  // `name` must not be "markers", "marker_names" or "params".
  void AddExtra(const std::string& item_id, const std::string& name, const ExtraTrack& extra);
  // A string attribute at the root (e.g. "speaker", "source_manifest_sha256").
  void SetRootAttribute(const std::string& name, const std::string& value);

  // Closes and renames into place. Throws DataError on failure (the previous file is intact).
  void Commit();

 private:
  hdf5::Group ItemGroup(const std::string& item_id);
  hdf5::FileWriter writer_;
  hdf5::DatasetOptions options_;
};

// Reads a track file written by TrackFileWriter (or by any tool following FORMATS.md).
class TrackFileReader {
 public:
  // Throws DataError naming the file when it is missing, not HDF5, not a track file, or of a newer
  // format version.
  explicit TrackFileReader(std::filesystem::path path);

  const std::filesystem::path& path() const { return path_; }
  int format_version() const { return format_version_; }

  // Item ids, sorted.
  std::vector<std::string> ItemIds() const;
  bool HasItem(const std::string& item_id) const;
  bool HasMarkers(const std::string& item_id) const;
  bool HasParams(const std::string& item_id) const;
  // Names of the item's extra tables, sorted.
  std::vector<std::string> ExtraNames(const std::string& item_id) const;

  // Throw DataError naming the file and "item <id>" when missing or malformed (wrong shape, missing
  // attribute, unit other than "mm").
  MarkerTracks ReadMarkers(const std::string& item_id) const;
  ParamTracks ReadParams(const std::string& item_id) const;
  ExtraTrack ReadExtra(const std::string& item_id, const std::string& name) const;
  // A root string attribute, or "" when absent.
  std::string RootAttribute(const std::string& name) const;

 private:
  hdf5::Group Item(const std::string& item_id) const;
  std::filesystem::path path_;
  hdf5::File file_;
  int format_version_ = 0;
};

}  // namespace labial

#endif  // LABIAL_CORE_IO_TRACK_FILE_H_
