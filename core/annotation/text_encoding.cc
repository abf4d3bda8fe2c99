// Text decoding for annotation files: UTF-8 (BOM optional) and UTF-16 LE/BE with a BOM.
#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/annotation/internal.h"
#include "core/error.h"

namespace labial {
namespace {

std::size_t LineAt(std::string_view bytes, std::size_t offset) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < offset && i < bytes.size(); ++i) {
    if (bytes[i] == '\n') ++line;
  }
  return line;
}

[[noreturn]] void EncodingError(std::string_view bytes, std::size_t offset,
                                const std::filesystem::path& file, const std::string& what) {
  throw DataError(
      file, LinePlace(LineAt(bytes, offset)),
      fmt::format("{} at byte {}: expected UTF-8 text, or UTF-16 with a byte-order mark", what,
                  offset));
}

std::string DecodeUtf16(std::string_view bytes, bool big_endian,
                        const std::filesystem::path& file) {
  std::string out;
  out.reserve(bytes.size() / 2);
  std::size_t line = 1;
  auto unit_at = [&](std::size_t i) -> std::uint32_t {
    const auto b0 = static_cast<unsigned char>(bytes[i]);
    const auto b1 = static_cast<unsigned char>(bytes[i + 1]);
    return big_endian ? (static_cast<std::uint32_t>(b0) << 8 | b1)
                      : (static_cast<std::uint32_t>(b1) << 8 | b0);
  };
  std::size_t i = 2;  // after the BOM
  if (bytes.size() % 2 != 0) {
    throw DataError(file, LinePlace(1),
                    fmt::format("UTF-16 file of odd length {} bytes: expected whole 16-bit code "
                                "units (truncated file?)",
                                bytes.size()));
  }
  while (i + 1 < bytes.size()) {
    std::uint32_t cp = unit_at(i);
    const std::size_t start = i;
    i += 2;
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (i + 1 >= bytes.size()) {
        throw DataError(
            file, LinePlace(line),
            fmt::format("unpaired UTF-16 surrogate at byte {}: expected a low surrogate", start));
      }
      const std::uint32_t low = unit_at(i);
      if (low < 0xDC00 || low > 0xDFFF) {
        throw DataError(
            file, LinePlace(line),
            fmt::format("unpaired UTF-16 surrogate at byte {}: expected a low surrogate", start));
      }
      i += 2;
      cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
    } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
      throw DataError(
          file, LinePlace(line),
          fmt::format("unpaired UTF-16 low surrogate at byte {}: expected a high surrogate first",
                      start));
    }
    if (cp == 0) {
      throw DataError(file, LinePlace(line),
                      fmt::format("NUL character at byte {}: expected text", start));
    }
    if (cp == '\n') ++line;
    internal::AppendUtf8(cp, &out);
  }
  return out;
}

}  // namespace

namespace internal {

void AppendUtf8(std::uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

std::size_t FirstInvalidUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == 0) return i;
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return i;
    }
    for (std::size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return i;
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (cc & 0x3F);
    }
    // Overlong forms, surrogates and values above U+10FFFF are invalid.
    if ((n == 1 && cp < 0x80) || (n == 2 && cp < 0x800) || (n == 3 && cp < 0x10000) ||
        cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      return i;
    }
    i += n + 1;
  }
  return std::string_view::npos;
}

std::string Utf8ToUtf16BigEndianWithBom(std::string_view utf8) {
  std::string out = "\xFE\xFF";
  auto put = [&out](std::uint32_t unit) {
    out.push_back(static_cast<char>((unit >> 8) & 0xFF));
    out.push_back(static_cast<char>(unit & 0xFF));
  };
  std::size_t i = 0;
  while (i < utf8.size()) {
    const auto c = static_cast<unsigned char>(utf8[i]);
    std::uint32_t cp = 0;
    std::size_t n = 0;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xE0) == 0xC0) {
      cp = c & 0x1F;
      n = 1;
    } else if ((c & 0xF0) == 0xE0) {
      cp = c & 0x0F;
      n = 2;
    } else {
      cp = c & 0x07;
      n = 3;
    }
    for (std::size_t k = 1; k <= n && i + k < utf8.size(); ++k) {
      cp = (cp << 6) | (static_cast<unsigned char>(utf8[i + k]) & 0x3F);
    }
    i += n + 1;
    if (cp >= 0x10000) {
      cp -= 0x10000;
      put(0xD800 + (cp >> 10));
      put(0xDC00 + (cp & 0x3FF));
    } else {
      put(cp);
    }
  }
  return out;
}

}  // namespace internal

std::string DecodeTextToUtf8(std::string_view bytes, const std::filesystem::path& file) {
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFE &&
      static_cast<unsigned char>(bytes[1]) == 0xFF) {
    return DecodeUtf16(bytes, /*big_endian=*/true, file);
  }
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
      static_cast<unsigned char>(bytes[1]) == 0xFE) {
    return DecodeUtf16(bytes, /*big_endian=*/false, file);
  }
  std::string_view body = bytes;
  if (body.size() >= 3 && body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);
  const std::size_t bad = internal::FirstInvalidUtf8(body);
  if (bad != std::string_view::npos) {
    const std::size_t offset = bad + (bytes.size() - body.size());
    const auto byte = static_cast<unsigned char>(bytes[offset]);
    if (byte == 0)
      EncodingError(bytes, offset, file, "NUL byte (UTF-16 without a byte-order mark?)");
    EncodingError(bytes, offset, file, fmt::format("invalid UTF-8 byte 0x{:02X}", byte));
  }
  return std::string(body);
}

}  // namespace labial
