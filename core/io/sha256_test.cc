#include "core/io/sha256.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

TEST(Sha256, StringMatchesKnownDigests) {
  EXPECT_EQ(Sha256OfString(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256OfString("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, FileMatchesStringAndSha256sum) {
  testing::TempDir dir;
  std::string content(200000, '\0');
  for (std::size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>(i * 31 % 251);
  WriteFileAtomically(dir / "blob.bin", content);
  const std::string digest = Sha256OfFile(dir / "blob.bin");
  EXPECT_EQ(digest, Sha256OfString(content));
  std::string out;
  if (testing::RunCommand("sha256sum '" + (dir / "blob.bin").string() + "'", &out) == 0) {
    EXPECT_EQ(out.substr(0, 64), digest);
  }
}

TEST(Sha256, MissingFileThrowsNamingIt) {
  try {
    Sha256OfFile("/nonexistent/file.bin");
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/file.bin"), std::string::npos);
  }
}

TEST(Sha256, RecognisesHexDigests) {
  EXPECT_TRUE(IsSha256Hex(Sha256OfString("x")));
  EXPECT_TRUE(IsSha256Hex("E3B0C44298FC1C149AFBF4C8996FB92427AE41E4649B934CA495991B7852B855"));
  EXPECT_FALSE(IsSha256Hex("e3b0"));
  EXPECT_FALSE(IsSha256Hex(std::string(64, 'g')));
}

}  // namespace
}  // namespace labial
