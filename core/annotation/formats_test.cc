#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/annotation/annotation.h"
#include "core/error.h"
#include "core/io/manifest.h"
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

// Issue 16: "0 0.1 a" (WaveSurfer, Audacity exports, many scripts) is in seconds.
TEST(Lab, AFractionMeansSeconds) {
  const Annotation lab = ParseLab("0 0.1 a\n0.1 0.25 b\n0.25 0.3 c\n", "s.lab");
  const auto& iv = lab.tiers[0].intervals;
  ASSERT_EQ(iv.size(), 3u);
  EXPECT_DOUBLE_EQ(iv[0].end_s, 0.1);
  EXPECT_DOUBLE_EQ(iv[2].end_s, 0.3);
  EXPECT_DOUBLE_EQ(lab.xmax, 0.3);
  // Imposed HTK units read the same numbers as 100 ns units.
  EXPECT_DOUBLE_EQ(ParseLab("0 0.1 a\n", "s.lab", LabUnits::kHtk).tiers[0].intervals[0].end_s,
                   1e-8);
}

TEST(Lab, SmallIntegersAreSecondsLargeOnesHtkUnits) {
  // "0 1 a": 1 s, not 100 ns (the whole file would last under 1 ms in 100 ns units).
  EXPECT_DOUBLE_EQ(ParseLab("0 1 a\n1 3 b\n", "i.lab").tiers[0].intervals[1].end_s, 3.0);
  EXPECT_DOUBLE_EQ(ParseLab("0 9999 a\n", "i.lab").tiers[0].intervals[0].end_s, 9999.0);
  EXPECT_DOUBLE_EQ(ParseLab("0 10000 a\n", "i.lab").tiers[0].intervals[0].end_s, 0.001);
  EXPECT_DOUBLE_EQ(ParseLab("0 1 a\n", "i.lab", LabUnits::kHtk).tiers[0].intervals[0].end_s, 1e-7);
  EXPECT_DOUBLE_EQ(
      ParseLab("0 1200000 a\n", "i.lab", LabUnits::kSeconds).tiers[0].intervals[0].end_s,
      1200000.0);
  std::string reason;
  EXPECT_EQ(DecideLabUnits({"0", "1200000"}, &reason), LabUnits::kHtk);
  EXPECT_EQ(DecideLabUnits({"0", "12", "0.5"}, &reason), LabUnits::kSeconds);
  EXPECT_THAT(reason, HasSubstr("fraction ('0.5')"));
  LabUnits units = LabUnits::kAuto;
  EXPECT_TRUE(ParseLabUnits("htk", &units));
  EXPECT_EQ(units, LabUnits::kHtk);
  EXPECT_FALSE(ParseLabUnits("ms", &units));
}

// The manifest's annotation entry imposes the units with `units:`, kept when written back.
TEST(Lab, ManifestAnnotationUnits) {
  const std::string yaml = R"(labial_manifest: 1
speaker: {id: spk01, language: fr}
items:
  - id: a
    category: sentence
    split: train
    recording: {tracks: a.h5}
    annotation: {file: a.lab, units: seconds}
  - id: b
    category: sentence
    split: train
    recording: {tracks: b.h5}
    annotation: b.lab
)";
  ManifestLoadOptions options;
  options.check_files = false;
  const Manifest m = ParseManifest(yaml, "/tmp/m.yaml", options);
  ASSERT_EQ(m.items.size(), 2u);
  EXPECT_EQ(m.items[0].annotation->read.lab_units, LabUnits::kSeconds);
  EXPECT_EQ(m.items[1].annotation->read.lab_units, LabUnits::kAuto);
  EXPECT_THAT(ManifestToYaml(m, "/tmp"), HasSubstr("units: seconds"));
  try {
    ParseManifest(std::string(yaml).replace(yaml.find("seconds"), 7, "ms"), "/tmp/m.yaml", options);
    FAIL();
  } catch (const ManifestError& e) {
    EXPECT_THAT(e.what(), HasSubstr("m.yaml: line 8: item 'a' annotation units"));
    EXPECT_THAT(e.what(), HasSubstr("units must be seconds, htk or auto"));
  }
}

// Zero-length and reversed intervals are errors naming the file and the line, in every format.
TEST(Formats, ZeroLengthAndReversedIntervalsNameTheLine) {
  const auto expect_error = [](auto parse, const std::string& text, const char* file,
                               const std::string& place, const char* what) {
    try {
      parse(text, file);
      ADD_FAILURE() << file << ": no error for\n" << text;
    } catch (const DataError& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string(file) + ": " + place + ":")) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
    }
  };
  const auto lab = [](const std::string& t, const char* f) { return ParseLab(t, f); };
  const auto pho = [](const std::string& t, const char* f) { return ParsePho(t, f); };
  const auto json = [](const std::string& t, const char* f) { return ParseJson(t, f); };
  const auto textgrid = [](const std::string& t, const char* f) { return ParseTextGrid(t, f); };
  expect_error(lab, "0 1200000 a\n1200000 1200000 b\n", "zero.lab", "line 2", "zero length");
  expect_error(lab, "0 0.1 a\n0.1 0.05 b\n", "reversed.lab", "line 2", "reversed");
  expect_error(pho, "a 50\nb 0\n", "zero.pho", "line 2", "ms > 0");
  expect_error(json,
               R"({"tiers": [{"name": "p", "intervals": [{"start": 0, "end": 0.1, "label": "a"},
                  {"start": 0.1, "end": 0.1, "label": "b"}]}]})",
               "zero.json", "interval 2 of tier \"p\"", "zero length");
  expect_error(
      json,
      R"({"tiers": [{"name": "p", "intervals": [{"start": 0.2, "end": 0.1, "label": "a"}]}]})",
      "reversed.json", "interval 1 of tier \"p\"", "reversed");
  expect_error(textgrid,
               "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = 0.3\n"
               "tiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = "
               "\"IntervalTier\"\n        name = \"p\"\n        xmin = 0\n        xmax = 0.3\n"
               "        intervals: size = 2\n        intervals [1]:\n            xmin = 0\n"
               "            xmax = 0.3\n            text = \"a\"\n        intervals [2]:\n"
               "            xmin = 0.3\n            xmax = 0.3\n            text = \"b\"\n",
               "zero.TextGrid", "line 22", "zero length");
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
