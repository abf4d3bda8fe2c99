#include "core/io/track_file.h"

#include <cmath>
#include <set>
#include <utility>

#include "core/data_dir.h"
#include "core/error.h"

namespace labial {
namespace {

constexpr const char* kFormatName = "tracks";

std::string ItemPlace(const std::string& item_id) { return "item " + item_id; }

bool IsReservedName(const std::string& name) {
  return name == "markers" || name == "marker_names" || name == "params";
}

void CheckName(const std::filesystem::path& path, const std::string& item_id,
               const std::string& what, const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    throw DataError(path, ItemPlace(item_id),
                    what + " '" + name + "' is not a valid HDF5 name (empty, '.', '..' or '/')");
  }
}

void CheckTiming(const std::filesystem::path& path, const std::string& item_id,
                 const std::string& what, double rate_hz, double start_s, bool rate_required) {
  if (!std::isfinite(rate_hz) || rate_hz < 0.0 || (rate_required && rate_hz <= 0.0)) {
    throw DataError(path, ItemPlace(item_id),
                    what + ": rate_hz must be positive, got " + std::to_string(rate_hz));
  }
  if (!std::isfinite(start_s)) {
    throw DataError(path, ItemPlace(item_id), what + ": start_s must be finite");
  }
}

}  // namespace

// ---------------------------------------------------------------- writer

TrackFileWriter::TrackFileWriter(std::filesystem::path path, const hdf5::DatasetOptions& options)
    : writer_(std::move(path)), options_(options) {
  const hdf5::Group& root = writer_.root();
  root.SetAttribute("labial_format", kFormatName);
  root.SetAttribute("format_version", kTrackFileFormatVersion);
  root.SetAttribute("labial_version", Version());
  root.CreateGroup("items");
}

TrackFileWriter::~TrackFileWriter() = default;

hdf5::Group TrackFileWriter::ItemGroup(const std::string& item_id) {
  CheckName(writer_.path(), item_id, "item id", item_id);
  return writer_.root().OpenOrCreateGroup("items/" + item_id);
}

void TrackFileWriter::AddMarkers(const std::string& item_id, const MarkerTracks& tracks) {
  const std::filesystem::path& path = writer_.path();
  CheckTiming(path, item_id, "markers", tracks.rate_hz, tracks.start_s, true);
  const std::size_t markers = tracks.names.size();
  if (static_cast<std::size_t>(tracks.positions.cols()) != 3 * markers) {
    throw DataError(path, ItemPlace(item_id),
                    "markers: " + std::to_string(markers) + " names but " +
                        std::to_string(tracks.positions.cols()) +
                        " columns (expected 3 per marker)");
  }
  std::set<std::string> unique;
  for (const std::string& name : tracks.names) {
    if (name.empty()) throw DataError(path, ItemPlace(item_id), "markers: empty marker name");
    if (!unique.insert(name).second) {
      throw DataError(path, ItemPlace(item_id), "markers: duplicate marker name '" + name + "'");
    }
  }
  hdf5::Group item = ItemGroup(item_id);
  if (item.Has("markers")) {
    throw DataError(path, ItemPlace(item_id), "markers written twice");
  }
  // positions(f, 3 m + k) in row-major order is exactly (frames, markers, 3).
  hdf5::Array<double> array;
  array.dims = {tracks.num_frames(), markers, 3};
  array.values.resize(array.size());
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    for (std::size_t c = 0; c < 3 * markers; ++c) {
      array.values[f * 3 * markers + c] =
          tracks.positions(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c));
    }
  }
  hdf5::Dataset dataset = item.WriteArray("markers", array, options_);
  dataset.SetAttribute("unit", "mm");
  dataset.SetAttribute("rate_hz", tracks.rate_hz);
  dataset.SetAttribute("start_s", tracks.start_s);
  dataset.SetAttribute("frame", tracks.frame == MarkerFrame::kHead ? "head" : "world");
  item.WriteStrings("marker_names", tracks.names);
}

void TrackFileWriter::AddParams(const std::string& item_id, const ParamTracks& params) {
  const std::filesystem::path& path = writer_.path();
  CheckTiming(path, item_id, "params", params.rate_hz, params.start_s, true);
  if (params.values.cols() != kNumLabialParams) {
    throw DataError(path, ItemPlace(item_id),
                    "params: " + std::to_string(params.values.cols()) +
                        " columns, expected 4 (LA, PR, ST, JA)");
  }
  hdf5::Group item = ItemGroup(item_id);
  if (item.Has("params")) throw DataError(path, ItemPlace(item_id), "params written twice");
  Eigen::MatrixXd values = params.values;
  std::vector<std::int64_t> available;
  std::vector<std::string> names;
  for (LabialParam p : kAllLabialParams) {
    const int c = static_cast<int>(p);
    available.push_back(params.available[c] ? 1 : 0);
    names.emplace_back(LabialParamName(p));
    // An unavailable parameter is NaN on disk, never zeros.
    if (!params.available[c]) values.col(c).setConstant(kGap);
  }
  hdf5::Dataset dataset = item.WriteMatrix("params", values, options_);
  dataset.SetAttribute("names", names);
  dataset.SetAttribute("unit", "mm");
  dataset.SetAttribute("rate_hz", params.rate_hz);
  dataset.SetAttribute("start_s", params.start_s);
  dataset.SetAttribute("available", available);
}

void TrackFileWriter::AddExtra(const std::string& item_id, const std::string& name,
                               const ExtraTrack& extra) {
  const std::filesystem::path& path = writer_.path();
  CheckName(path, item_id, "extra table", name);
  if (IsReservedName(name)) {
    throw DataError(path, ItemPlace(item_id), "extra table name '" + name + "' is reserved");
  }
  CheckTiming(path, item_id, name, extra.rate_hz, extra.start_s, false);
  if (!extra.columns.empty() &&
      extra.columns.size() != static_cast<std::size_t>(extra.values.cols())) {
    throw DataError(path, ItemPlace(item_id),
                    name + ": " + std::to_string(extra.columns.size()) + " column names for " +
                        std::to_string(extra.values.cols()) + " columns");
  }
  hdf5::Group item = ItemGroup(item_id);
  if (item.Has(name)) throw DataError(path, ItemPlace(item_id), name + " written twice");
  hdf5::Dataset dataset = item.WriteMatrix(name, extra.values, options_);
  dataset.SetAttribute("unit", extra.unit);
  dataset.SetAttribute("rate_hz", extra.rate_hz);
  dataset.SetAttribute("start_s", extra.start_s);
  dataset.SetAttribute("columns", extra.columns);
}

void TrackFileWriter::SetRootAttribute(const std::string& name, const std::string& value) {
  if (name == "labial_format" || name == "format_version") {
    throw DataError(writer_.path(), "", "root attribute '" + name + "' is reserved");
  }
  writer_.root().SetAttribute(name, value);
}

void TrackFileWriter::Commit() { writer_.Commit(); }

// ---------------------------------------------------------------- reader

TrackFileReader::TrackFileReader(std::filesystem::path path)
    : path_(std::move(path)), file_(hdf5::File::OpenReadOnly(path_)) {
  if (!file_.HasAttribute("format_version") || !file_.HasGroup("items")) {
    throw DataError(path_, "",
                    "not a labial track file (expected a root attribute 'format_version' and a "
                    "group '/items')");
  }
  format_version_ = static_cast<int>(file_.ReadIntAttribute("format_version"));
  if (format_version_ < 1 || format_version_ > kTrackFileFormatVersion) {
    throw DataError(path_, "",
                    "track file format version " + std::to_string(format_version_) +
                        " is not supported (this labial reads up to " +
                        std::to_string(kTrackFileFormatVersion) + ")");
  }
}

std::vector<std::string> TrackFileReader::ItemIds() const {
  return file_.OpenGroup("items").ChildNames();
}

bool TrackFileReader::HasItem(const std::string& item_id) const {
  return !item_id.empty() && item_id.find('/') == std::string::npos &&
         file_.HasGroup("items/" + item_id);
}

bool TrackFileReader::HasMarkers(const std::string& item_id) const {
  return HasItem(item_id) && file_.HasDataset("items/" + item_id + "/markers");
}

bool TrackFileReader::HasParams(const std::string& item_id) const {
  return HasItem(item_id) && file_.HasDataset("items/" + item_id + "/params");
}

hdf5::Group TrackFileReader::Item(const std::string& item_id) const {
  if (!HasItem(item_id)) {
    throw DataError(path_, ItemPlace(item_id), "no such item in the track file");
  }
  return file_.OpenGroup("items/" + item_id);
}

std::vector<std::string> TrackFileReader::ExtraNames(const std::string& item_id) const {
  hdf5::Group item = Item(item_id);
  std::vector<std::string> names;
  for (const std::string& name : item.ChildNames()) {
    if (!IsReservedName(name) && item.HasDataset(name)) names.push_back(name);
  }
  return names;
}

namespace {

// Reads rate_hz and start_s; checks unit == "mm" when `unit_mm`.
void ReadTiming(const std::filesystem::path& path, const std::string& item_id,
                const hdf5::Dataset& dataset, const std::string& what, bool unit_mm,
                double* rate_hz, double* start_s) {
  try {
    *rate_hz = dataset.ReadDoubleAttribute("rate_hz");
    *start_s = dataset.HasAttribute("start_s") ? dataset.ReadDoubleAttribute("start_s") : 0.0;
    if (unit_mm) {
      const std::string unit = dataset.ReadStringAttribute("unit");
      if (unit != "mm") {
        throw DataError(path, ItemPlace(item_id), what + ": unit is '" + unit + "', expected 'mm'");
      }
    }
  } catch (const DataError& e) {
    if (e.place() == ItemPlace(item_id)) throw;
    throw DataError(path, ItemPlace(item_id), what + ": " + e.message());
  }
  if (!std::isfinite(*rate_hz) || *rate_hz <= 0.0) {
    throw DataError(path, ItemPlace(item_id),
                    what + ": rate_hz must be positive, got " + std::to_string(*rate_hz));
  }
}

}  // namespace

MarkerTracks TrackFileReader::ReadMarkers(const std::string& item_id) const {
  hdf5::Group item = Item(item_id);
  if (!item.HasDataset("markers")) {
    throw DataError(path_, ItemPlace(item_id), "has no marker tracks ('markers')");
  }
  MarkerTracks tracks;
  hdf5::Dataset dataset = item.OpenDataset("markers");
  ReadTiming(path_, item_id, dataset, "markers", true, &tracks.rate_hz, &tracks.start_s);
  const std::string frame =
      dataset.HasAttribute("frame") ? dataset.ReadStringAttribute("frame") : "world";
  if (frame == "world") {
    tracks.frame = MarkerFrame::kWorld;
  } else if (frame == "head") {
    tracks.frame = MarkerFrame::kHead;
  } else {
    throw DataError(path_, ItemPlace(item_id),
                    "markers: frame is '" + frame + "', expected 'world' or 'head'");
  }
  const hdf5::Array<double> array = item.ReadArray("markers");
  if (array.dims.size() != 3 || array.dims[2] != 3) {
    throw DataError(path_, ItemPlace(item_id),
                    "markers: expected shape (frames, markers, 3), got rank " +
                        std::to_string(array.dims.size()));
  }
  if (!item.HasDataset("marker_names")) {
    throw DataError(path_, ItemPlace(item_id), "markers without 'marker_names'");
  }
  tracks.names = item.ReadStrings("marker_names");
  if (tracks.names.size() != array.dims[1]) {
    throw DataError(path_, ItemPlace(item_id),
                    "marker_names has " + std::to_string(tracks.names.size()) + " names for " +
                        std::to_string(array.dims[1]) + " markers");
  }
  const std::size_t frames = array.dims[0];
  const std::size_t cols = 3 * array.dims[1];
  tracks.positions.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(cols));
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < cols; ++c) {
      tracks.positions(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) =
          array.values[f * cols + c];
    }
  }
  return tracks;
}

ParamTracks TrackFileReader::ReadParams(const std::string& item_id) const {
  hdf5::Group item = Item(item_id);
  if (!item.HasDataset("params")) {
    throw DataError(path_, ItemPlace(item_id), "has no parameter tracks ('params')");
  }
  ParamTracks params;
  hdf5::Dataset dataset = item.OpenDataset("params");
  ReadTiming(path_, item_id, dataset, "params", true, &params.rate_hz, &params.start_s);
  params.values = item.ReadMatrix("params");
  if (params.values.cols() != kNumLabialParams || dataset.Shape().size() != 2) {
    throw DataError(path_, ItemPlace(item_id), "params: expected shape (frames, 4)");
  }
  if (dataset.HasAttribute("names")) {
    const std::vector<std::string> names = dataset.ReadStringVectorAttribute("names");
    for (LabialParam p : kAllLabialParams) {
      const std::size_t c = static_cast<std::size_t>(p);
      if (names.size() != 4 || names[c] != LabialParamName(p)) {
        throw DataError(path_, ItemPlace(item_id),
                        "params: names must be [LA, PR, ST, JA] in this order");
      }
    }
  }
  if (dataset.HasAttribute("available")) {
    const std::vector<std::int64_t> available = dataset.ReadIntVectorAttribute("available");
    if (available.size() != 4) {
      throw DataError(path_, ItemPlace(item_id), "params: 'available' must have 4 values");
    }
    for (int c = 0; c < kNumLabialParams; ++c) params.available[c] = available[c] != 0;
  }
  return params;
}

ExtraTrack TrackFileReader::ReadExtra(const std::string& item_id, const std::string& name) const {
  hdf5::Group item = Item(item_id);
  if (IsReservedName(name) || !item.HasDataset(name)) {
    throw DataError(path_, ItemPlace(item_id), "has no extra table '" + name + "'");
  }
  ExtraTrack extra;
  hdf5::Dataset dataset = item.OpenDataset(name);
  if (dataset.HasAttribute("rate_hz")) extra.rate_hz = dataset.ReadDoubleAttribute("rate_hz");
  if (dataset.HasAttribute("start_s")) extra.start_s = dataset.ReadDoubleAttribute("start_s");
  if (dataset.HasAttribute("unit")) extra.unit = dataset.ReadStringAttribute("unit");
  if (dataset.HasAttribute("columns")) {
    extra.columns = dataset.ReadStringVectorAttribute("columns");
  }
  extra.values = item.ReadMatrix(name);
  return extra;
}

std::string TrackFileReader::RootAttribute(const std::string& name) const {
  return file_.HasAttribute(name) ? file_.ReadStringAttribute(name) : std::string();
}

}  // namespace labial
