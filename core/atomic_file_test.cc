#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

TEST(AtomicFile, CommitReplacesThePreviousVersion) {
  testing::TempDir dir;
  const auto path = dir / "sub" / "out.txt";
  WriteFileAtomically(path, "first");
  WriteFileAtomically(path, "second");
  EXPECT_EQ(ReadFile(path), "second");
  // No temporary is left beside it.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(path.parent_path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, WithoutCommitThePreviousVersionStaysIntact) {
  testing::TempDir dir;
  const auto path = dir / "out.txt";
  WriteFileAtomically(path, "kept");
  {
    AtomicFile out(path);
    WriteFileAtomically(out.temp_path(), "half");  // written, never committed
  }
  EXPECT_EQ(ReadFile(path), "kept");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

TEST(AtomicFile, ReadingAMissingFileNamesIt) {
  testing::TempDir dir;
  try {
    ReadFile(dir / "absent.txt");
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.txt: no such file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace labial
