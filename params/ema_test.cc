#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/testing/testing.h"
#include "params/ema_import.h"
#include "params/ema_sensor_sets.h"
#include "params/item_params.h"

namespace labial {
namespace {

std::filesystem::path Shared(const std::string& rel) { return testing::SharedDataDir() / rel; }

// Min of column p over the frames inside [start, end).
double MinIn(const ParamTracks& t, int p, double start, double end) {
  double m = INFINITY;
  for (std::size_t f = 0; f < t.num_frames(); ++f) {
    if (t.time(f) >= start && t.time(f) < end && std::isfinite(t.values(f, p))) {
      m = std::min(m, t.values(f, p));
    }
  }
  return m;
}

bool IsArpabetVowel(const std::string& label) {
  return !label.empty() && std::isdigit(static_cast<unsigned char>(label.back()));
}

TEST(HaskinsMat, ReadsSensorsPhonesAndSentence) {
  LABIAL_REQUIRE_SHARED_DATA("ema/haskins_F01_B01_S01_R01_N.mat");
  const EmaRecording r = ReadHaskinsMat(Shared("ema/haskins_F01_B01_S01_R01_N.mat"));
  EXPECT_EQ(r.name, "F01_B01_S01_R01_N");
  EXPECT_EQ(r.sentence, "The birch canoe slid on the smooth planks.");
  EXPECT_EQ(r.sensors.rate_hz, 100.0);
  EXPECT_EQ(r.sensors.num_frames(), 262u);
  EXPECT_EQ(r.sensors.names,
            (std::vector<std::string>{"TR", "TB", "TT", "UL", "LL", "ML", "JAW", "JAWL"}));
  ASSERT_EQ(r.phones.intervals.size(), 29u);
  EXPECT_EQ(r.phones.intervals[3].label, "B");
  EXPECT_NEAR(r.phones.intervals[3].start_s, 0.26984127, 1e-7);
  EXPECT_EQ(r.phones.intervals.back().label, "sp");
  // UL x, y, z of frame 0 as scipy.io.loadmat reads it.
  const Eigen::Vector3d ul = r.sensors.Position(0, 3);
  EXPECT_TRUE(ul.allFinite());
  EXPECT_NEAR(ul.x(), 9.0, 3.5);
}

// Haskins F01: the four parameters; LA at each bilabial (/b/ birch, /m/ smooth, /p/ planks)
// below LA at the nearest vowel on either side.
TEST(HaskinsMat, LipApertureAtBilabialsIsBelowTheNeighbouringVowels) {
  LABIAL_REQUIRE_SHARED_DATA("ema/haskins_F01_B01_S01_R01_N.mat");
  const ItemParams ip =
      ParamsFromEma(Shared("ema/haskins_F01_B01_S01_R01_N.mat"), ItemParamsOptions());
  EXPECT_EQ(ip.definitions_source, "EMA sensor set haskins_ieee");
  for (bool a : ip.params.available) EXPECT_TRUE(a);  // ML gives ST
  ASSERT_TRUE(ip.phones.has_value());
  EXPECT_EQ(ip.phone_set, "arpabet");
  const std::vector<Interval>& ph = ip.phones->intervals;
  int checked = 0;
  for (std::size_t i = 0; i < ph.size(); ++i) {
    if (ph[i].label != "B" && ph[i].label != "M" && ph[i].label != "P") continue;
    std::size_t before = i, after = i;
    while (before > 0 && !IsArpabetVowel(ph[--before].label)) {
    }
    while (after + 1 < ph.size() && !IsArpabetVowel(ph[++after].label)) {
    }
    ASSERT_TRUE(IsArpabetVowel(ph[before].label) && IsArpabetVowel(ph[after].label));
    const double la_c = MinIn(ip.params, 0, ph[i].start_s, ph[i].end_s);
    const double la_v1 = MinIn(ip.params, 0, ph[before].start_s, ph[before].end_s);
    const double la_v2 = MinIn(ip.params, 0, ph[after].start_s, ph[after].end_s);
    std::printf("Haskins F01 LA min: /%s/ %.2f mm, /%s/ %.2f mm, /%s/ %.2f mm\n",
                ph[before].label.c_str(), la_v1, ph[i].label.c_str(), la_c, ph[after].label.c_str(),
                la_v2);
    EXPECT_LT(la_c, la_v1) << ph[i].label << " at " << ph[i].start_s;
    EXPECT_LT(la_c, la_v2) << ph[i].label << " at " << ph[i].start_s;
    ++checked;
  }
  EXPECT_EQ(checked, 3);  // b of birch, m of smooth, p of planks
  // The smoothing kept the signal: smoothed and raw LA agree to well under a millimetre RMS.
  const Eigen::ArrayXd d = (ip.params.values.col(0) - ip.raw.values.col(0)).array();
  EXPECT_LT(std::sqrt(d.square().mean()), 0.5);
  EXPECT_GT(ip.smoothing[0].lam, 0.0);
  // The sample is smooth already (filtered by its lab): GCV falls to the interpolating end of its
  // search on every parameter, and says so (the criterion computed with scipy's splines agrees,
  // python/tests/test_smooth.py; scipy's own search stops at lam 4.5e-6, its resolution).
  for (LabialParam p : kAllLabialParams) {
    EXPECT_TRUE(ip.smoothing[static_cast<int>(p)].gcv_interpolates) << LabialParamName(p);
  }
}

TEST(EmuBundle, ReadsLipAndJawSensorsWithDropoutsAsGapsAndSegments) {
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  const EmaRecording r = ReadEmuBundle(Shared("ema/emu_dfgspp_mo1_prosody_0020_bndl.json"));
  EXPECT_EQ(r.name, "dfgspp_mo1_prosody_0020");
  EXPECT_EQ(r.sensors.rate_hz, 200.0);
  EXPECT_EQ(r.sensors.num_frames(), 800u);
  for (const char* s : {"upper_lip", "lower_lip", "jaw", "t_tip"})
    EXPECT_GE(r.sensors.MarkerIndex(s), 0) << s;
  EXPECT_LT(r.sensors.MarkerIndex("fms"), 0);  // formants are not a sensor
  // Frames 760..799 are all-zero records in every sensor track: gaps, never positions at 0.
  const int ul = r.sensors.MarkerIndex("upper_lip");
  for (int f = 760; f < 800; ++f) EXPECT_TRUE(std::isnan(r.sensors.positions(f, 3 * ul))) << f;
  EXPECT_TRUE(std::isfinite(r.sensors.positions(759, 3 * ul)));
  EXPECT_EQ(r.dropout_frames, 40u * r.sensors.num_markers());
  ASSERT_EQ(r.phones.intervals.size(), 32u);
  EXPECT_EQ(r.phones.name, "Segment");
  EXPECT_EQ(r.phones.intervals[6].label, "aI");
  EXPECT_NEAR(r.phones.intervals[6].start_s, 16320.0 / 24000.0, 1e-12);
  EXPECT_NEAR(r.phones.intervals[6].end_s, 18240.0 / 24000.0, 1e-12);
}

TEST(EmuBundle, GivesLaPrJaAndStUnavailable) {
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  const ItemParams ip =
      ParamsFromEma(Shared("ema/emu_dfgspp_mo1_prosody_0020_bndl.json"), ItemParamsOptions());
  EXPECT_EQ(ip.definitions_source, "EMA sensor set emu_ema");
  const int st = static_cast<int>(LabialParam::kST);
  EXPECT_FALSE(ip.params.available[st]);
  EXPECT_TRUE(ip.params.values.col(st).array().isNaN().all());
  ASSERT_EQ(ip.unavailable.size(), 1u);
  EXPECT_EQ(ip.unavailable[0], "ST: no definition");
  for (LabialParam p : {LabialParam::kLA, LabialParam::kPR, LabialParam::kJA}) {
    const int c = static_cast<int>(p);
    EXPECT_TRUE(ip.params.available[c]);
    // The dropout at the end stays a gap (nothing to bridge it to); the rest is data.
    for (int f = 0; f < 760; ++f) ASSERT_TRUE(std::isfinite(ip.params.values(f, c))) << f;
    for (int f = 760; f < 800; ++f) EXPECT_TRUE(std::isnan(ip.params.values(f, c))) << f;
  }
  // LA is the lip distance, 10..30 mm for this speaker; it never reads 0 from a dropout.
  const Eigen::VectorXd la = ip.params.values.col(0).head(760);
  EXPECT_GT(la.minCoeff(), 5.0);
  EXPECT_LT(la.maxCoeff(), 40.0);
  ASSERT_TRUE(ip.phones.has_value());
  EXPECT_EQ(ip.phone_set, "sampa");
  // /b/ of "Kneipe"-context segment 5: lips closer than at the /a:/ before it.
  const auto& ph = ip.phones->intervals;
  EXPECT_EQ(ph[5].label, "b");
  EXPECT_LT(MinIn(ip.params, 0, ph[5].start_s, ph[5].end_s),
            MinIn(ip.params, 0, ph[3].start_s, ph[3].end_s));
}

TEST(EmaImport, ReportsBadFilesWithTheirName) {
  testing::TempDir dir;
  const auto bad = dir / "bad.json";
  std::ofstream(bad) << "{\"ssffFiles\": [{\"fileExtension\": \"jaw\", \"encoding\": \"BASE64\", "
                        "\"data\": \"U1NGRiAtLQ==\"}]}";
  try {
    ReadEmuBundle(bad);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), bad);
    EXPECT_EQ(e.place(), "ssffFiles[0] (jaw)");
  }
  const auto notmat = dir / "x.mat";
  std::ofstream(notmat) << "not a mat file";
  EXPECT_THROW(ReadHaskinsMat(notmat), DataError);
  EXPECT_THROW(ReadEmaFile(dir / "x.txt"), DataError);
}

// The real bundle with one part of another JSON type than the format's: each is a DataError
// naming the file and the part, never a JSON library exception nor a read past the document.
TEST(EmuBundle, PartsOfTheWrongJsonTypeNameTheFileAndThePart) {
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  const nlohmann::json real =
      nlohmann::json::parse(std::ifstream(Shared("ema/emu_dfgspp_mo1_prosody_0020_bndl.json")));
  const auto segment = [](nlohmann::json& b) -> nlohmann::json& {
    for (auto& level : b["annotation"]["levels"]) {
      if (level["name"] == "Segment") return level;
    }
    throw std::logic_error("no Segment level");
  };
  const std::vector<std::tuple<std::string, std::function<void(nlohmann::json&)>, std::string>>
      cases = {
          {"no items", [&](nlohmann::json& b) { segment(b).erase("items"); },
           "annotation level Segment"},
          {"items a number", [&](nlohmann::json& b) { segment(b)["items"] = 5; },
           "annotation level Segment"},
          {"label a number", [&](nlohmann::json& b) { segment(b)["items"][0]["labels"] = {7}; },
           "annotation"},
          {"level a number",
           [](nlohmann::json& b) {
             b["annotation"]["levels"].insert(b["annotation"]["levels"].begin(), 3);
           },
           "annotation"},
          {"name a number", [](nlohmann::json& b) { b["annotation"]["name"] = 5; }, "annotation"},
          {"track a number",
           [](nlohmann::json& b) { b["ssffFiles"].insert(b["ssffFiles"].begin(), 3); },
           "ssffFiles"},
      };
  testing::TempDir dir;
  const auto file = dir / "bundle.json";
  for (const auto& [what, edit, place] : cases) {
    nlohmann::json bundle = real;
    edit(bundle);
    std::ofstream(file) << bundle.dump();
    try {
      ReadEmuBundle(file);
      ADD_FAILURE() << what << ": read";
    } catch (const DataError& e) {
      EXPECT_EQ(e.file(), file) << what;
      EXPECT_EQ(e.place(), place) << what << ": " << e.what();
    }
  }
}

TEST(EmaSensorSets, DefaultFileLoadsAndBadKeysNameTheLine) {
  const std::vector<EmaSensorSet> sets = DefaultEmaSensorSets();
  ASSERT_GE(sets.size(), 2u);
  EXPECT_EQ(sets[0].name, "haskins_ieee");
  ASSERT_TRUE(sets[0].params[2].has_value());
  EXPECT_EQ(sets[0].params[2]->ToString(), "mean_of(ML) along y, deviation, x2");
  testing::TempDir dir;
  const auto f = dir / "sets.yaml";
  std::ofstream(f) << "labial_ema_sensor_sets: 1\nsets:\n  - name: a\n    params:\n"
                      "      LA: {distance: [A, B], axes: z}\n";
  try {
    LoadEmaSensorSets(f);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.place(), "line 5");
    EXPECT_NE(std::string(e.what()).find("unknown key 'axes'"), std::string::npos);
  }
}

}  // namespace
}  // namespace labial
