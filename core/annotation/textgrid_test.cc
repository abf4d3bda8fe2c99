#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::HasSubstr;

constexpr char kLongForm[] = R"(File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 1.5
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "phones"
        xmin = 0
        xmax = 1.5
        intervals: size = 3
        intervals [1]:
            xmin = 0
            xmax = 0.25
            text = ""
        intervals [2]:
            xmin = 0.25
            xmax = 0.75
            text = "a""b"
        intervals [3]:
            xmin = 0.75
            xmax = 1.5
            text = "ʒu"
    item [2]:
        class = "TextTier"
        name = "events"
        xmin = 0
        xmax = 1.5
        points: size = 1
        points [1]:
            number = 0.5
            mark = "burst"
)";

// The same TextGrid in Praat's short text form.
constexpr char kShortForm[] = R"(File type = "ooTextFile"
Object class = "TextGrid"

0
1.5
<exists>
2
"IntervalTier"
"phones"
0
1.5
3
0
0.25
""
0.25
0.75
"a""b"
0.75
1.5
"ʒu"
"TextTier"
"events"
0
1.5
1
0.5
"burst"
)";

void ExpectSampleGrid(const Annotation& grid) {
  ASSERT_EQ(grid.tiers.size(), 2u);
  EXPECT_DOUBLE_EQ(grid.xmax, 1.5);
  const Tier& phones = grid.tiers[0];
  EXPECT_EQ(phones.name, "phones");
  EXPECT_FALSE(phones.is_point_tier);
  ASSERT_EQ(phones.intervals.size(), 3u);
  EXPECT_TRUE(phones.intervals[0].is_pause());
  EXPECT_EQ(phones.intervals[1].label, "a\"b");
  EXPECT_DOUBLE_EQ(phones.intervals[1].start_s, 0.25);
  EXPECT_DOUBLE_EQ(phones.intervals[1].end_s, 0.75);
  EXPECT_EQ(phones.intervals[2].label, "ʒu");
  const Tier& events = grid.tiers[1];
  EXPECT_TRUE(events.is_point_tier);
  ASSERT_EQ(events.intervals.size(), 1u);
  EXPECT_DOUBLE_EQ(events.intervals[0].start_s, 0.5);
  EXPECT_EQ(events.intervals[0].label, "burst");
}

std::string Utf16(const std::string& utf8, bool big_endian) {
  // Test helper for BMP text (what the samples hold).
  std::string out = big_endian ? "\xFE\xFF" : "\xFF\xFE";
  for (std::size_t i = 0; i < utf8.size();) {
    const auto c = static_cast<unsigned char>(utf8[i]);
    unsigned cp = 0;
    int n = 0;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xE0) == 0xC0) {
      cp = c & 0x1F;
      n = 1;
    } else {
      cp = c & 0x0F;
      n = 2;
    }
    for (int k = 1; k <= n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(utf8[i + k]) & 0x3F);
    i += static_cast<std::size_t>(n) + 1;
    const char hi = static_cast<char>(cp >> 8);
    const char lo = static_cast<char>(cp & 0xFF);
    if (big_endian) {
      out += hi;
      out += lo;
    } else {
      out += lo;
      out += hi;
    }
  }
  return out;
}

TEST(TextGrid, ReadsLongForm) { ExpectSampleGrid(ParseTextGrid(kLongForm, "long.TextGrid")); }

TEST(TextGrid, ReadsShortForm) { ExpectSampleGrid(ParseTextGrid(kShortForm, "short.TextGrid")); }

TEST(TextGrid, ReadsUtf8WithBom) {
  ExpectSampleGrid(ParseTextGrid(std::string("\xEF\xBB\xBF") + kLongForm, "bom.TextGrid"));
}

TEST(TextGrid, ReadsUtf16LittleAndBigEndianWithBom) {
  ExpectSampleGrid(ParseTextGrid(Utf16(kLongForm, false), "le.TextGrid"));
  ExpectSampleGrid(ParseTextGrid(Utf16(kShortForm, true), "be.TextGrid"));
}

TEST(TextGrid, WritesUtf16BigEndianThatReadsBack) {
  const Annotation grid = ParseTextGrid(kLongForm, "long.TextGrid");
  const std::string bytes = TextGridToBytes(grid, TextEncoding::kUtf16BigEndian);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(bytes.substr(0, 2), "\xFE\xFF");
  ExpectSampleGrid(ParseTextGrid(bytes, "written.TextGrid"));
}

TEST(TextGrid, RoundTripKeepsTimesExactlyAndFillsGaps) {
  Annotation grid;
  grid.xmin = 0.0;
  grid.xmax = 2.0;
  Tier tier;
  tier.name = "phones";
  tier.intervals = {{0.1, 0.123456789012345, "p", {}, 0}, {0.5, 1.0 / 3.0, "a", {}, 0}};
  tier.intervals[1].end_s = 0.9;  // keep order valid
  grid.tiers.push_back(tier);
  const Annotation back = ParseTextGrid(TextGridToBytes(grid), "rt.TextGrid");
  ASSERT_EQ(back.tiers.size(), 1u);
  const auto& iv = back.tiers[0].intervals;
  // Gaps [0, 0.1], [0.123..., 0.5] and [0.9, 2] become empty intervals.
  ASSERT_EQ(iv.size(), 5u);
  EXPECT_TRUE(iv[0].is_pause());
  EXPECT_EQ(iv[1].label, "p");
  EXPECT_EQ(iv[1].start_s, 0.1);
  EXPECT_EQ(iv[1].end_s, 0.123456789012345);
  EXPECT_TRUE(iv[2].is_pause());
  EXPECT_EQ(iv[3].label, "a");
  EXPECT_EQ(iv[4].end_s, 2.0);
}

TEST(TextGrid, IntervalsRememberTheirLine) {
  const Annotation grid = ParseTextGrid(kLongForm, "long.TextGrid");
  EXPECT_EQ(grid.tiers[0].intervals[1].line, 22u);  // the text = "a""b" line
}

TEST(TextGrid, ReadsEverySppasSample) {
  LABIAL_REQUIRE_SHARED_DATA("french/sppas");
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(labial::testing::SharedDataDir() / "french/sppas")) {
    if (entry.path().extension() != ".TextGrid") continue;
    const Annotation grid = ReadAnnotation(entry.path());
    ASSERT_NE(grid.FindTier("PhonAlign"), nullptr) << entry.path();
    EXPECT_GT(grid.FindTier("PhonAlign")->intervals.size(), 10u) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 13);
}

// Praat reads what labial writes, with the same intervals and labels (UTF-8 and UTF-16).
class TextGridPraat : public ::testing::TestWithParam<TextEncoding> {};

TEST_P(TextGridPraat, PraatReadsWhatLabialWrites) {
  if (std::system("command -v praat > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "praat is not installed";
  }
  labial::testing::TempDir dir;
  Annotation grid;
  grid.xmin = 0.0;
  grid.xmax = 1.0;
  Tier phones;
  phones.name = "phones";
  phones.intervals = {{0.0, 0.1, "", {}, 0},           {0.1, 0.2345, "ʒ", {}, 0},
                      {0.2345, 0.4, "u", {}, 0},       {0.4, 0.55, "a~", {}, 0},
                      {0.6, 0.7, "say \"hi\"", {}, 0}, {0.7, 1.0, "lièvre", {}, 0}};
  grid.tiers.push_back(phones);
  Tier words;
  words.name = "mots";
  words.intervals = {{0.1, 0.4, "joue", {}, 0}};
  grid.tiers.push_back(words);
  const auto path = dir / "written.TextGrid";
  WriteAnnotation(grid, path, GetParam());

  std::string output;
  const auto script = labial::testing::SourceDir() / "core/annotation/testdata/dump_textgrid.praat";
  const int status = labial::testing::RunCommand(
      "praat --run '" + script.string() + "' '" + path.string() + "'", &output);
  ASSERT_EQ(status, 0) << output;
  // Expected: Praat's intervals = ours with gaps filled ([0.55, 0.6] and [0.4, 1.0] in "mots").
  const Annotation ours = ReadAnnotation(path);
  std::istringstream lines(output);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "tiers\t2");
  for (const Tier& tier : ours.tiers) {
    std::getline(lines, line);
    EXPECT_EQ(line, "tier\t" + tier.name + "\t" + std::to_string(tier.intervals.size()));
    for (const Interval& interval : tier.intervals) {
      ASSERT_TRUE(std::getline(lines, line)) << "Praat printed fewer intervals";
      std::istringstream fields(line);
      std::string t0;
      std::string t1;
      std::getline(fields, t0, '\t');
      std::getline(fields, t1, '\t');
      std::string label;
      std::getline(fields, label);
      EXPECT_NEAR(std::stod(t0), interval.start_s, 1e-9) << line;
      EXPECT_NEAR(std::stod(t1), interval.end_s, 1e-9) << line;
      EXPECT_EQ(label, interval.label) << line;
    }
  }
  // The original intervals are all there, in order.
  const Tier& read_phones = ours.tiers[0];
  EXPECT_EQ(read_phones.intervals.size(), phones.intervals.size() + 1);  // + the gap [0.55, 0.6]
  EXPECT_EQ(read_phones.intervals[5].label, "say \"hi\"");
}

INSTANTIATE_TEST_SUITE_P(Encodings, TextGridPraat,
                         ::testing::Values(TextEncoding::kUtf8, TextEncoding::kUtf16BigEndian),
                         [](const ::testing::TestParamInfo<TextEncoding>& info) {
                           return info.param == TextEncoding::kUtf8 ? std::string("Utf8")
                                                                    : std::string("Utf16BigEndian");
                         });

// Found by fuzz_textgrid: a TextGrid without tiers skipped the validation of its time domain, so
// a backwards domain was accepted and only failed later.
TEST(TextGrid, BackwardsTimeDomainWithoutTiersIsADataError) {
  const std::string grid =
      "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 5\nxmax = 4.5\n"
      "tiers? <absent>\n";
  try {
    ParseTextGrid(grid, "backwards.TextGrid");
    FAIL() << "accepted a time domain [5, 4.5]";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("backwards.TextGrid"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("xmin <= xmax"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(
      ParseTextGrid("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\nxmin = 0\nxmax = 1\n"
                    "tiers? <absent>\n",
                    "empty.TextGrid"));
}

// Found by fuzz_textgrid: a time domain from -1 s was accepted, and the TextGrid written back
// filled -1 s .. the first interval with an interval that the reader then refused.
TEST(TextGrid, NegativeTimeDomainIsADataErrorAndWhatIsReadWritesBack) {
  const std::string grid =
      "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = -1\nxmax = 1.4\n"
      "tiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n"
      "        name = \"phones\"\n        xmin = 0\n        xmax = 1.4\n"
      "        intervals: size = 1\n        intervals [1]:\n            xmin = 0\n"
      "            xmax = 1.4\n            text = \"a\"\n";
  try {
    ParseTextGrid(grid, "negative.TextGrid");
    FAIL() << "accepted a time domain from -1 s";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("negative.TextGrid"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0 <= xmin <= xmax"), std::string::npos) << e.what();
  }
  std::string from_zero = grid;
  from_zero.replace(from_zero.find("xmin = -1"), 9, "xmin = 0");
  const Annotation read = ParseTextGrid(from_zero, "zero.TextGrid");
  EXPECT_EQ(ParseTextGrid(TextGridToBytes(read), "again.TextGrid").tiers.size(), 1u);
}

}  // namespace
}  // namespace labial
