// libFuzzer target for the corpus manifest parser: any input must either parse or throw
// ManifestError (never crash, hang or trip a sanitizer), and a manifest that parses must survive
// ManifestToYaml -> ParseManifest unchanged in its item ids.
//
//   cmake --preset fuzz -B build/io-fuzz && cmake --build build/io-fuzz --target fuzz_manifest
//   build/io-fuzz/core/io/fuzz_manifest -max_total_time=60 corpus_manifest/
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/io/manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  labial::ManifestLoadOptions options;
  options.check_files = false;  // no disk access: the parser and validator only
  const std::filesystem::path path = "/fuzz/manifest.yaml";
  labial::Manifest manifest;
  try {
    manifest = labial::ParseManifest(text, path, options);
  } catch (const labial::ManifestError&) {
    return 0;
  }
  const std::string written = labial::ManifestToYaml(manifest, path.parent_path());
  labial::Manifest again;
  try {
    again = labial::ParseManifest(written, path, options);
  } catch (const labial::ManifestError&) {
    // A manifest we accepted must be written so that we accept it again.
    __builtin_trap();
  }
  if (again.items.size() != manifest.items.size()) __builtin_trap();
  for (std::size_t i = 0; i < again.items.size(); ++i) {
    if (again.items[i].id != manifest.items[i].id) __builtin_trap();
  }
  return 0;
}
