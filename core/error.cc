#include "core/error.h"

#include <utility>

namespace labial {
namespace {

std::string Compose(const std::filesystem::path& file, const std::string& place,
                    const std::string& message) {
  std::string out;
  if (!file.empty()) out += file.string() + ": ";
  if (!place.empty()) out += place + ": ";
  out += message;
  return out;
}

}  // namespace

DataError::DataError(std::filesystem::path file, std::string place, std::string message)
    : std::runtime_error(Compose(file, place, message)),
      file_(std::move(file)),
      place_(std::move(place)),
      message_(std::move(message)) {}

DataError::DataError(std::string message)
    : std::runtime_error(message), message_(std::move(message)) {}

std::string LinePlace(std::size_t line_number) { return "line " + std::to_string(line_number); }

}  // namespace labial
