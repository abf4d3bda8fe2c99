#ifndef LABIAL_CORE_ERROR_H_
#define LABIAL_CORE_ERROR_H_

#include <filesystem>
#include <stdexcept>
#include <string>

namespace labial {

// Bad user data: a truncated file, a symbol not in the inventory, a manifest that names a missing
// recording. Thrown by library code, caught by the command line, which prints what() on one line
// and exits with code 1. Library code never aborts on user data; programmer errors use CHECK-style
// assertions instead.
//
// what() reads "FILE: PLACE: MESSAGE" (PLACE omitted when empty), for example
//   ann/vcv_apa.TextGrid: line 14: expected 'xmax = <number>', found 'xmax ='
class DataError : public std::runtime_error {
 public:
  // `place` says where in the file: "line 14", "frame 302", "item vcv_apa", "byte 512".
  DataError(std::filesystem::path file, std::string place, std::string message);
  // For data that has no file (text given on the command line, an in-memory buffer).
  explicit DataError(std::string message);

  const std::filesystem::path& file() const { return file_; }
  const std::string& place() const { return place_; }
  const std::string& message() const { return message_; }

 private:
  std::filesystem::path file_;
  std::string place_;
  std::string message_;
};

// A request the command line can reject as a usage error (exit code 2): options that contradict
// each other, a value outside its range that a flag check could not see.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "line N", the usual place for text formats.
std::string LinePlace(std::size_t line_number);

}  // namespace labial

#endif  // LABIAL_CORE_ERROR_H_
