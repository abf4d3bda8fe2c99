#ifndef LABIAL_CORE_IO_SHA256_H_
#define LABIAL_CORE_IO_SHA256_H_

// SHA-256 checksums (OpenSSL EVP) of files and strings, as 64 lowercase hex digits: the form
// `sha256sum` prints and the corpus manifest stores.

#include <filesystem>
#include <string>
#include <string_view>

namespace labial {

// Reads the file in blocks. Throws DataError naming the file when it cannot be read.
std::string Sha256OfFile(const std::filesystem::path& path);

std::string Sha256OfString(std::string_view data);

// Whether `text` is 64 hex digits (either case).
bool IsSha256Hex(std::string_view text);

}  // namespace labial

#endif  // LABIAL_CORE_IO_SHA256_H_
