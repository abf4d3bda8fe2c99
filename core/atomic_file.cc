#include "core/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include "core/error.h"

namespace labial {
namespace {

std::filesystem::path MakeTempPath(const std::filesystem::path& final_path) {
  std::random_device device;
  std::ostringstream suffix;
  suffix << ".tmp." << ::getpid() << "." << std::hex << device();
  std::filesystem::path temp = final_path;
  temp += suffix.str();
  return temp;
}

// fsync so that the rename publishes complete data; errors such as ENOSPC surface here.
void SyncFile(const std::filesystem::path& path, const std::filesystem::path& shown) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) {
    throw DataError(shown, "",
                    std::string("cannot open the written file: ") + std::strerror(errno));
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0)
    throw DataError(shown, "", std::string("cannot sync to disk: ") + std::strerror(err));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), temp_path_(MakeTempPath(final_path_)) {
  if (final_path_.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(final_path_.parent_path(), ec);
    if (ec) throw DataError(final_path_, "", "cannot create its directory: " + ec.message());
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

void AtomicFile::Commit() {
  if (!std::filesystem::exists(temp_path_)) {
    throw DataError(final_path_, "", "nothing was written to " + temp_path_.string());
  }
  SyncFile(temp_path_, final_path_);
  std::error_code ec;
  std::filesystem::rename(temp_path_, final_path_, ec);
  if (ec) throw DataError(final_path_, "", "cannot rename the temporary file: " + ec.message());
  committed_ = true;
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFile out(path);
  {
    std::ofstream stream(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!stream) throw DataError(path, "", "cannot open for writing");
    errno = 0;
    stream.write(content.data(), static_cast<std::streamsize>(content.size()));
    stream.flush();
    if (!stream) {
      const int err = errno;
      throw DataError(path, "",
                      std::string("write failed: ") +
                          (err != 0 ? std::strerror(err) : "the stream reported an error"));
    }
  }
  out.Commit();
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    throw DataError(path, "", std::filesystem::exists(path) ? "cannot be read" : "no such file");
  }
  std::ostringstream buffer;
  buffer << stream.rdbuf();
  if (stream.bad()) throw DataError(path, "", "read failed");
  return buffer.str();
}

}  // namespace labial
