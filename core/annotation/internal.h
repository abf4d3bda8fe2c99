#ifndef LABIAL_CORE_ANNOTATION_INTERNAL_H_
#define LABIAL_CORE_ANNOTATION_INTERNAL_H_

// Helpers shared by the annotation readers and writers; not part of the public API.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace labial::internal {

// Appends the UTF-8 encoding of code point `cp`.
void AppendUtf8(std::uint32_t cp, std::string* out);
// Offset of the first byte that does not start a valid UTF-8 sequence (NUL included), or npos.
std::size_t FirstInvalidUtf8(std::string_view s);
// Valid UTF-8 -> UTF-16 BE with a BOM.
std::string Utf8ToUtf16BigEndianWithBom(std::string_view utf8);
// Shortest text that reads back as exactly `value` ("0.12", "2.328813", "1e-07").
std::string FormatDouble(double value);
// Parses a whole token as a finite double (no trailing characters); false otherwise.
bool ParseDouble(std::string_view token, double* value);
// Splits on spaces, tabs and '\r'.
std::vector<std::string_view> SplitFields(std::string_view line);
// Lines of a text, without their '\n' (and '\r'); line i of the result is line i + 1 of the file.
std::vector<std::string_view> SplitLines(std::string_view text);

}  // namespace labial::internal

#endif  // LABIAL_CORE_ANNOTATION_INTERNAL_H_
