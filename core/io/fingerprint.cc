#include "core/io/fingerprint.h"

#include <chrono>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/sha256.h"

namespace labial {

Fingerprint& Fingerprint::Add(std::string_view key, std::string_view value) {
  // Length-prefixed, so that no two different sequences serialise alike.
  text_ += fmt::format("{}:{}={}:{}\n", key.size(), key, value.size(), value);
  return *this;
}

Fingerprint& Fingerprint::Add(std::string_view key, double value) {
  return Add(key, OptionValue(value));
}

Fingerprint& Fingerprint::Add(std::string_view key, std::span<const double> values) {
  std::string text;
  for (const double v : values) text += OptionValue(v) + ",";
  return Add(key, text);
}

Fingerprint& Fingerprint::AddOptions(std::string_view prefix,
                                     const std::map<std::string, std::string>& map) {
  for (const auto& [name, value] : map) Add(fmt::format("{}.{}", prefix, name), value);
  return *this;
}

Fingerprint& Fingerprint::AddFileMetadata(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw DataError(path, "", "input file missing: " + ec.message());
  const auto mtime = std::filesystem::last_write_time(path, ec);
  if (ec) throw DataError(path, "", "cannot read its modification time: " + ec.message());
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(mtime.time_since_epoch()).count();
  return Add("file", fmt::format("{}|{}|{}", path.string(), size, ns));
}

Fingerprint& Fingerprint::AddFileContent(const std::filesystem::path& path) {
  return Add("content", path.string() + "|" + Sha256OfFile(path));
}

Fingerprint& Fingerprint::AddFingerprint(std::string_view key, std::string_view hex) {
  return Add(fmt::format("fingerprint:{}", key), hex);
}

std::string Fingerprint::Hex() const { return Sha256OfString(text_); }

std::string OptionValue(double value) { return fmt::format("{:.17g}", value); }
std::string OptionValue(int value) { return std::to_string(value); }
std::string OptionValue(long value) { return std::to_string(value); }
std::string OptionValue(bool value) { return value ? "true" : "false"; }

}  // namespace labial
