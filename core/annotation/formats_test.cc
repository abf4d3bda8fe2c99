#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/annotation/annotation.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::HasSubstr;

TEST(Lab, ReadsHtkUnitsOf100Nanoseconds) {
  const Annotation lab =
      ParseLab("0 1200000 y\n1200000 1800000 n  -12.5\n\n1800000 3100000 k\n", "a.lab");
  ASSERT_EQ(lab.tiers.size(), 1u);
  const auto& iv = lab.tiers[0].intervals;
  ASSERT_EQ(iv.size(), 3u);
  EXPECT_DOUBLE_EQ(iv[0].end_s, 0.12);
  EXPECT_EQ(iv[1].label, "n");  // the score column is ignored
  EXPECT_DOUBLE_EQ(iv[2].start_s, 0.18);
  EXPECT_EQ(iv[2].line, 4u);
  EXPECT_DOUBLE_EQ(lab.xmax, 0.31);
}

TEST(Lab, WritesPausesAsGaps) {
  Annotation a;
  a.xmax = 1.0;
  a.tiers.push_back({"phones", {}, false, {{0.0, 0.5, "", {}, 0}, {0.5, 1.0, "a", {}, 0}}});
  EXPECT_EQ(LabToText(a), "5000000 10000000 a\n");
}

TEST(Pho, ReadsDurationsAndPitchPairs) {
  const Annotation pho =
      ParsePho("; comment\n_ 50\nb 62 0 120 50 130\na 121.5 100 110 ; trailing comment\n", "x.pho");
  const auto& iv = pho.tiers[0].intervals;
  ASSERT_EQ(iv.size(), 3u);
  EXPECT_TRUE(iv[0].is_pause());
  EXPECT_DOUBLE_EQ(iv[1].start_s, 0.05);
  EXPECT_DOUBLE_EQ(iv[1].end_s, 0.112);
  ASSERT_EQ(iv[1].pitch.size(), 2u);
  EXPECT_DOUBLE_EQ(iv[1].pitch[1].first, 50.0);
  EXPECT_DOUBLE_EQ(iv[1].pitch[1].second, 130.0);
  EXPECT_DOUBLE_EQ(iv[2].end_s, 0.2335);
}

TEST(Pho, RejectsAnOddPitchList) {
  try {
    ParsePho("a 100 50\n", "odd.pho");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("odd.pho: line 1:"));
    EXPECT_THAT(e.what(), HasSubstr("expected pairs"));
  }
}

TEST(Json, ReadsAndWritesTiersWithPitch) {
  Annotation a;
  a.xmin = 0.0;
  a.xmax = 0.4;
  Tier tier{"phones", {}, false, {{0.0, 0.2, "a", {{50.0, 120.0}}, 0}, {0.2, 0.4, "", {}, 0}}};
  a.tiers.push_back(tier);
  const Annotation back = ParseJson(JsonToText(a), "a.json");
  ASSERT_EQ(back.tiers.size(), 1u);
  EXPECT_EQ(back.tiers[0].intervals[0].label, "a");
  ASSERT_EQ(back.tiers[0].intervals[0].pitch.size(), 1u);
  EXPECT_DOUBLE_EQ(back.tiers[0].intervals[0].pitch[0].second, 120.0);
  EXPECT_DOUBLE_EQ(back.xmax, 0.4);
}

TEST(Json, SyntaxErrorNamesTheLine) {
  try {
    ParseJson("{\"tiers\": [\n  {\"name\": \"x\",\n   \"intervals\": [}\n]}", "bad.json");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.json: line 3:"));
    EXPECT_THAT(e.what(), HasSubstr("expected valid JSON"));
  }
}

// Found by fuzz_json: valid syntax whose number no double can hold threw nlohmann's out_of_range.
TEST(Json, NumberBeyondADoubleIsADataError) {
  try {
    ParseJson("5586890.05191E480509110", "huge.json");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("huge.json: "));
    EXPECT_THAT(e.what(), HasSubstr("expected valid JSON"));
  }
}

TEST(Json, MissingFieldNamesTheInterval) {
  try {
    ParseJson(R"({"tiers": [{"name": "x", "intervals": [{"start": 0, "label": "a"}]}]})", "m.json");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tiers[0].intervals[0]"));
    EXPECT_THAT(e.what(), HasSubstr("\"end\""));
  }
}

// TextGrid -> lab -> pho -> JSON -> TextGrid keeps labels and times to 1 microsecond, on every
// real SPPAS alignment.
TEST(Conversions, ChainKeepsLabelsAndTimesToAMicrosecond) {
  LABIAL_REQUIRE_SHARED_DATA("french/sppas");
  labial::testing::TempDir dir;
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(labial::testing::SharedDataDir() / "french/sppas")) {
    if (entry.path().extension() != ".TextGrid") continue;
    ++files;
    const Tier original = ReadPhoneTier(entry.path(), "PhonAlign");
    Annotation start;
    start.xmax = original.intervals.back().end_s;
    start.tiers.push_back(original);
    const auto stem = entry.path().stem().string();
    WriteAnnotation(start, dir / (stem + ".TextGrid"));
    WriteAnnotation(ReadAnnotation(dir / (stem + ".TextGrid")), dir / (stem + ".lab"));
    WriteAnnotation(ReadAnnotation(dir / (stem + ".lab")), dir / (stem + ".pho"));
    WriteAnnotation(ReadAnnotation(dir / (stem + ".pho")), dir / (stem + ".json"));
    WriteAnnotation(ReadAnnotation(dir / (stem + ".json")), dir / (stem + "_back.TextGrid"));
    const Tier back = ReadPhoneTier(dir / (stem + "_back.TextGrid"));
    // Pauses may merge or split (lab stores none, pho fills gaps): compare the labelled ones.
    std::vector<Interval> a;
    std::vector<Interval> b;
    for (const auto& iv : original.intervals) {
      if (!iv.label.empty()) a.push_back(iv);
    }
    for (const auto& iv : back.intervals) {
      if (!iv.label.empty()) b.push_back(iv);
    }
    ASSERT_EQ(a.size(), b.size()) << stem;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].label, b[i].label) << stem << " interval " << i;
      EXPECT_NEAR(a[i].start_s, b[i].start_s, 1e-6) << stem << " interval " << i;
      EXPECT_NEAR(a[i].end_s, b[i].end_s, 1e-6) << stem << " interval " << i;
    }
    EXPECT_NEAR(back.intervals.back().end_s, original.intervals.back().end_s, 1e-6);
  }
  EXPECT_EQ(files, 13);
}

TEST(Formats, ExtensionChoosesTheFormat) {
  EXPECT_EQ(FormatFromPath("a/b.TextGrid"), AnnotationFormat::kTextGrid);
  EXPECT_EQ(FormatFromPath("b.textgrid"), AnnotationFormat::kTextGrid);
  EXPECT_EQ(FormatFromPath("b.LAB"), AnnotationFormat::kLab);
  EXPECT_EQ(FormatFromPath("b.pho"), AnnotationFormat::kPho);
  EXPECT_EQ(FormatFromPath("b.json"), AnnotationFormat::kJson);
  EXPECT_THROW(FormatFromPath("b.txt"), DataError);
}

TEST(Formats, ReadPhoneTierDefaultsToTheFirstIntervalTier) {
  labial::testing::TempDir dir;
  Annotation a;
  a.xmax = 1.0;
  a.tiers.push_back({"points", {}, true, {{0.5, 0.5, "x", {}, 0}}});
  a.tiers.push_back({"phones", {}, false, {{0.0, 1.0, "a", {}, 0}}});
  WriteAnnotation(a, dir / "t.TextGrid");
  EXPECT_EQ(ReadPhoneTier(dir / "t.TextGrid").name, "phones");
  try {
    ReadPhoneTier(dir / "t.TextGrid", "words");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no tier named \"words\""));
    EXPECT_THAT(e.what(), HasSubstr("\"phones\""));
  }
}

}  // namespace
}  // namespace labial
