#include "core/data_dir.h"

#include <cstdlib>
#include <system_error>

#include "core/error.h"

namespace labial {
namespace {

std::filesystem::path ExecutableDir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

}  // namespace

std::filesystem::path DataDir() {
  if (const char* env = std::getenv("LABIAL_DATA_DIR"); env != nullptr && *env != '\0') {
    if (std::filesystem::is_directory(env)) return env;
    throw DataError(env, "", "LABIAL_DATA_DIR names no directory");
  }
  const auto exe_dir = ExecutableDir();
  if (!exe_dir.empty()) {
    const auto installed = exe_dir.parent_path() / "share" / "labial";
    if (std::filesystem::is_directory(installed)) return installed;
  }
  const std::filesystem::path source = LABIAL_SOURCE_DATA_DIR;
  if (std::filesystem::is_directory(source)) return source;
  throw DataError("labial's data folder was not found (set LABIAL_DATA_DIR)");
}

std::filesystem::path DataFile(const std::filesystem::path& relative) {
  const auto path = DataDir() / relative;
  if (!std::filesystem::exists(path)) throw DataError(path, "", "labial data file missing");
  return path;
}

const char* Version() { return LABIAL_VERSION; }

}  // namespace labial
