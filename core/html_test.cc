#include "core/html.h"

#include <gtest/gtest.h>

namespace labial {
namespace {

TEST(Base64, MatchesRfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
}

TEST(Base64, EncodesEveryByteValue) {
  // Bytes 0xfb 0xff 0xbf use the last two letters of the alphabet, and a NUL is data, not an end.
  EXPECT_EQ(Base64(std::string_view("\xfb\xff\xbf", 3)), "+/+/");
  EXPECT_EQ(Base64(std::string_view("\0\0\0", 3)), "AAAA");
}

TEST(EscapeHtml, EscapesMarkupCharactersAndKeepsTheRest) {
  EXPECT_EQ(EscapeHtml(R"(a <b> & "c" é)"), "a &lt;b&gt; &amp; &quot;c&quot; é");
  EXPECT_EQ(EscapeHtml(""), "");
}

}  // namespace
}  // namespace labial
