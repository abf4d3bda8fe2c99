// libFuzzer target for the C3D reader: any bytes either parse into tracks whose shape and values
// are consistent (capture/fuzz_check.h) or throw DataError. Nothing else: no crash, no other
// exception, no sanitizer report, no runaway allocation from a damaged header.
#include <cstddef>
#include <cstdint>
#include <string>

#include "capture/c3d.h"
#include "capture/fuzz_check.h"
#include "core/error.h"
#include "core/log.h"

// The readers log their recoveries (warnings); at thousands of inputs a second that is noise.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  labial::Log().set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  labial::capture::C3dFile file;
  try {
    file = labial::capture::ParseC3d(bytes, "fuzz.c3d");
  } catch (const labial::DataError&) {
    return 0;  // rejected input: the expected outcome for most bytes
  }
  labial::capture::fuzz::CheckTracks(file.tracks);
  labial::capture::fuzz::Require(
      file.residuals.rows() == file.tracks.positions.rows() &&
          file.residuals.cols() == static_cast<Eigen::Index>(file.tracks.names.size()),
      "one residual per marker-frame");
  return 0;
}
