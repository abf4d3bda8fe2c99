// libFuzzer target for the pho reader: any bytes either parse into a valid annotation, which then
// survives being written and read again, or throw DataError. Nothing else (no crash, no other
// exception, no sanitizer report).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/annotation/annotation.h"
#include "core/annotation/fuzz/fuzz_check.h"
#include "core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  labial::Annotation annotation;
  try {
    annotation = labial::ParsePho(bytes, "fuzz.pho");
  } catch (const labial::DataError&) {
    return 0;  // rejected input: the expected outcome for most bytes
  }
  labial::fuzz::CheckRoundTrip(annotation);
  return 0;
}
