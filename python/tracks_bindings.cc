// labial.read_tracks: an item of a track file (core/io/track_file.h) as numpy arrays, not copied.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/error.h"
#include "core/io/track_file.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/logging_bridge.h"

namespace labial::python {
namespace {

py::array_t<double> TimeArray(std::size_t frames, double start_s, double rate_hz) {
  std::vector<double> t(frames);
  for (std::size_t f = 0; f < frames; ++f) t[f] = start_s + static_cast<double>(f) / rate_hz;
  return VectorArray(std::move(t));
}

// positions (frames, markers, 3): a view on the column-major frames x (3 markers) matrix.
py::dict MarkersDict(MarkerTracks&& tracks) {
  const auto frames = static_cast<py::ssize_t>(tracks.num_frames());
  const auto markers = static_cast<py::ssize_t>(tracks.num_markers());
  py::dict d;
  d["names"] = tracks.names;
  d["rate_hz"] = tracks.rate_hz;
  d["start_s"] = tracks.start_s;
  d["frame"] = tracks.frame == MarkerFrame::kHead ? "head" : "world";
  d["time_s"] = TimeArray(tracks.num_frames(), tracks.start_s, tracks.rate_hz);
  Eigen::MatrixXd* data = nullptr;
  const py::capsule owner = OwnMatrix(std::move(tracks.positions), &data);
  constexpr auto kDouble = static_cast<py::ssize_t>(sizeof(double));
  d["positions"] =
      py::array_t<double>({frames, markers, py::ssize_t{3}},
                          {kDouble, 3 * frames * kDouble, frames * kDouble}, data->data(), owner);
  return d;
}

py::dict ParamsDict(ParamTracks&& tracks) {
  py::dict d;
  d["rate_hz"] = tracks.rate_hz;
  d["start_s"] = tracks.start_s;
  d["time_s"] = TimeArray(tracks.num_frames(), tracks.start_s, tracks.rate_hz);
  py::dict available;
  for (LabialParam p : kAllLabialParams) {
    available[LabialParamName(p)] = tracks.available[static_cast<int>(p)];
  }
  d["available"] = available;
  Eigen::MatrixXd* data = nullptr;
  const py::capsule owner = OwnMatrix(std::move(tracks.values), &data);
  d["values"] = MatrixView(data, owner);
  for (LabialParam p : kAllLabialParams) {
    d[LabialParamName(p)] = ColumnView(data, static_cast<Eigen::Index>(p), owner);
  }
  return d;
}

py::dict ExtraDict(ExtraTrack&& extra) {
  py::dict d;
  d["columns"] = extra.columns;
  d["unit"] = extra.unit;
  d["rate_hz"] = extra.rate_hz;
  d["start_s"] = extra.start_s;
  Eigen::MatrixXd* data = nullptr;
  const py::capsule owner = OwnMatrix(std::move(extra.values), &data);
  d["values"] = MatrixView(data, owner);
  return d;
}

py::dict ReadTracks(const std::filesystem::path& path, const std::string& item) {
  SyncLogLevel();
  std::optional<MarkerTracks> markers;
  std::optional<ParamTracks> params;
  std::vector<std::pair<std::string, ExtraTrack>> extras;
  {
    py::gil_scoped_release release;
    const TrackFileReader reader(path);
    if (!reader.HasItem(item)) {
      throw DataError(path, "item " + item, "no such item in the track file");
    }
    if (reader.HasMarkers(item)) markers = reader.ReadMarkers(item);
    if (reader.HasParams(item)) params = reader.ReadParams(item);
    for (const std::string& name : reader.ExtraNames(item)) {
      extras.emplace_back(name, reader.ReadExtra(item, name));
    }
  }
  py::dict d;
  d["item"] = item;
  d["markers"] = markers ? py::object(MarkersDict(std::move(*markers))) : py::object(py::none());
  d["params"] = params ? py::object(ParamsDict(std::move(*params))) : py::object(py::none());
  py::dict extra;
  for (auto& [name, table] : extras) extra[py::str(name)] = ExtraDict(std::move(table));
  d["extras"] = extra;
  return d;
}

}  // namespace

void BindTracks(py::module_& m) {
  m.def("read_tracks", &ReadTracks, py::arg("path"), py::arg("item"),
        R"doc(One item of a track file (`labial capture`, `labial params`, the main job's
items/<id>.h5): {"item", "markers", "params"}. markers (None when absent): positions
(frames, markers, 3) mm, names, rate_hz, start_s, time_s, frame ("world" or "head").
params (None when absent): values (frames, 4) mm, LA/PR/ST/JA (columns of values), time_s,
rate_hz, start_s, available. extras: name -> values (rows, columns), columns, unit,
rate_hz, start_s. The arrays are views on the data read, not copies.)doc");
  m.def(
      "track_items",
      [](const std::filesystem::path& path) {
        py::gil_scoped_release release;
        return TrackFileReader(path).ItemIds();
      },
      py::arg("path"), "The item ids of a track file, sorted.");
}

}  // namespace labial::python
