#ifndef LABIAL_CORE_IO_FINGERPRINT_H_
#define LABIAL_CORE_IO_FINGERPRINT_H_

// The one fingerprint of every stored result (a captured item's tracks, an item's parameters,
// the reference set, the evaluation, the demo's corpus): what produced it (inputs, options, tool
// version), accumulated in order into a SHA-256. A stored result is reused only while its stored
// fingerprint equals the current run's (pipeline/stamp.h keeps it beside the result; `labial
// capture` keeps it in the track file). Options come in through their ToMap(), so that an option
// added to a struct joins the fingerprint where it is declared; each options struct has a test
// that every option that changes results changes its map.

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>

namespace labial {

class Fingerprint {
 public:
  // A named value (an option, a manifest field, the tool version).
  Fingerprint& Add(std::string_view key, std::string_view value);
  // Numbers with every bit that matters (17 significant digits).
  Fingerprint& Add(std::string_view key, double value);
  Fingerprint& Add(std::string_view key, std::span<const double> values);
  // An options struct's ToMap(), each entry as "prefix.name".
  Fingerprint& AddOptions(std::string_view prefix, const std::map<std::string, std::string>& map);
  // A file by path, size and modification time: cheap, for large recordings. Throws DataError
  // naming the file when it is missing.
  Fingerprint& AddFileMetadata(const std::filesystem::path& path);
  // A file by content (SHA-256): for small inputs such as annotations and manifests, and videos.
  Fingerprint& AddFileContent(const std::filesystem::path& path);
  // Another fingerprint (a result that this one builds on).
  Fingerprint& AddFingerprint(std::string_view key, std::string_view hex);

  // 64 hex digits.
  std::string Hex() const;

 private:
  std::string text_;  // the canonical serialisation that is hashed
};

// How options' ToMap() spell values: numbers with every bit that matters, booleans as
// "true"/"false".
std::string OptionValue(double value);
std::string OptionValue(int value);
std::string OptionValue(long value);
std::string OptionValue(bool value);

}  // namespace labial

#endif  // LABIAL_CORE_IO_FINGERPRINT_H_
