#ifndef LABIAL_CORE_TESTING_TESTING_H_
#define LABIAL_CORE_TESTING_TESTING_H_

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace labial::testing {

// A fresh directory for one test's outputs, removed when the object dies (kept when the
// environment variable LABIAL_KEEP_TEST_DIRS is set). Never the working directory.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// ../shared/data (LABIAL_SHARED_DATA_DIR at configure time), or empty when absent.
std::filesystem::path SharedDataDir();

// The project's source root (for its data/ and corpus_manifest/ folders).
std::filesystem::path SourceDir();

// The path of the built `labial` program, for end-to-end tests.
std::filesystem::path LabialProgram();

// Runs a shell command, returns its exit status and captures stdout+stderr into *output.
int RunCommand(const std::string& command, std::string* output);

}  // namespace labial::testing

// Skips the test with a clear message when the shared real data is not there.
#define LABIAL_REQUIRE_SHARED_DATA(relative)                                         \
  do {                                                                               \
    if (::labial::testing::SharedDataDir().empty() ||                                \
        !std::filesystem::exists(::labial::testing::SharedDataDir() / (relative))) { \
      GTEST_SKIP() << "shared data " << (relative) << " is absent (../shared/data)"; \
    }                                                                                \
  } while (0)

// Skips the test when the `labial` program has not been built.
#define LABIAL_REQUIRE_PROGRAM()                                                          \
  do {                                                                                    \
    if (!std::filesystem::exists(::labial::testing::LabialProgram())) {                   \
      GTEST_SKIP() << "labial program not built: " << ::labial::testing::LabialProgram(); \
    }                                                                                     \
  } while (0)

#endif  // LABIAL_CORE_TESTING_TESTING_H_
