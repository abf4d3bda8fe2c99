// libFuzzer target for the TRC reader: any text either parses into tracks whose shape and values
// are consistent (capture/fuzz_check.h) or throws DataError. Nothing else (no crash, no other
// exception such as std::out_of_range from a number conversion, no sanitizer report).
#include <cstddef>
#include <cstdint>
#include <string>

#include "capture/fuzz_check.h"
#include "capture/trc.h"
#include "core/error.h"
#include "core/log.h"

// The readers log their recoveries (warnings); at thousands of inputs a second that is noise.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  labial::Log().set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  labial::capture::TrcFile file;
  try {
    file = labial::capture::ParseTrc(text, "fuzz.trc");
  } catch (const labial::DataError&) {
    return 0;
  }
  labial::capture::fuzz::CheckTracks(file.tracks);
  return 0;
}
