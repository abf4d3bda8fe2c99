// libFuzzer target for the BTS TDF reader: any bytes either parse (calibration, 2D centroids, 3D
// tracks, each consistent) or throw DataError. Nothing else: no crash, no other exception, no
// sanitizer report, no runaway allocation from a damaged block table.
#include <cstddef>
#include <cstdint>
#include <string>

#include "capture/fuzz_check.h"
#include "capture/tdf.h"
#include "core/error.h"
#include "core/log.h"

// The readers log their recoveries (warnings); at thousands of inputs a second that is noise.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  labial::Log().set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = labial::capture::fuzz;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  labial::capture::TdfFile file;
  try {
    file = labial::capture::ParseTdf(bytes, "fuzz.tdf");
  } catch (const labial::DataError&) {
    return 0;
  }
  if (file.tracks.has_value()) fz::CheckTracks(*file.tracks);
  if (file.centroids.has_value()) {
    const labial::capture::TdfCentroids& c = *file.centroids;
    for (const auto& frame : c.points) {
      fz::Require(frame.size() == c.num_cameras(), "centroids: one list per camera per frame");
    }
    for (std::size_t v = 0; v < c.num_cameras(); ++v) {
      const int k = file.CalibrationCameraFor(v);
      fz::Require(k < 0 || (file.calibration.has_value() &&
                            static_cast<std::size_t>(k) < file.calibration->cameras.size()),
                  "centroid camera maps to a calibration camera or to none");
    }
  }
  return 0;
}
