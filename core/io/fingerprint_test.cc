#include "core/io/fingerprint.h"

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

TEST(Fingerprint, ChangesWithAnyInput) {
  const std::string base = Fingerprint().Add("lam", 1.0).Add("item", "a").Hex();
  EXPECT_EQ(base, Fingerprint().Add("lam", 1.0).Add("item", "a").Hex());
  EXPECT_NE(base, Fingerprint().Add("lam", 2.0).Add("item", "a").Hex());
  EXPECT_NE(base, Fingerprint().Add("item", "a").Add("lam", 1.0).Hex());
  // Length prefixes keep "ab"+"c" apart from "a"+"bc".
  EXPECT_NE(Fingerprint().Add("k", "ab").Add("k", "c").Hex(),
            Fingerprint().Add("k", "a").Add("k", "bc").Hex());
}

TEST(Fingerprint, SeesAnEditedInputFile) {
  testing::TempDir dir;
  const auto file = dir / "ann.TextGrid";
  WriteFileAtomically(file, "one");
  const std::string before = Fingerprint().AddFileContent(file).Hex();
  WriteFileAtomically(file, "two");
  EXPECT_NE(before, Fingerprint().AddFileContent(file).Hex());
  EXPECT_THROW(Fingerprint().AddFileMetadata(dir / "absent.mp4"), DataError);
}

TEST(Fingerprint, SeesEveryOptionOfAMapAndEveryNumber) {
  const std::map<std::string, std::string> options = {{"gate_mm", "5"}, {"enabled", "true"}};
  const std::string base = Fingerprint().AddOptions("tracker", options).Hex();
  EXPECT_EQ(base, Fingerprint().Add("tracker.enabled", "true").Add("tracker.gate_mm", "5").Hex());
  std::map<std::string, std::string> changed = options;
  changed["gate_mm"] = "6";
  EXPECT_NE(base, Fingerprint().AddOptions("tracker", changed).Hex());
  EXPECT_NE(base, Fingerprint().AddOptions("detection", options).Hex());
  const std::vector<double> k = {1.0, 0.1};
  const std::vector<double> k_next = {1.0, std::nextafter(0.1, 1.0)};  // the last bit
  EXPECT_NE(Fingerprint().Add("K", k).Hex(), Fingerprint().Add("K", k_next).Hex());
  EXPECT_EQ(OptionValue(0.1), "0.10000000000000001");
  EXPECT_EQ(OptionValue(true), "true");
}

}  // namespace
}  // namespace labial
