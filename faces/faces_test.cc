// The four exports of one synthesised sentence, parsed back with the readers written from each
// format's documentation (faces/testing/format_readers.h), and the glTF opened in Blender.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"
#include "faces/arkit.h"
#include "faces/export.h"
#include "faces/face_map.h"
#include "faces/fap.h"
#include "faces/gltf.h"
#include "faces/lip_mesh.h"
#include "faces/mesh_stills.h"
#include "faces/rhubarb.h"
#include "faces/testing/format_readers.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial::faces {
namespace {

namespace fs = std::filesystem;

double Pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const auto n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// One speaker (the synthetic speaker of the synthesis tests, trained with the real training
// stage) and one sentence with bilabials, labiodentals, an /l/, rounded vowels and pauses.
class FacesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    inventory_ = std::make_unique<Inventory>(Inventory::Load("fr"));
    const labial::testing::SyntheticSpeaker speaker(*inventory_);
    std::mt19937 rng(17);
    refset_ = std::make_unique<ReferenceSet>(speaker.Train(speaker.Corpus(4, 0, &rng)));
    phones_ = std::make_unique<PhoneSequence>(speaker.Phones(
        {"_", "p", "a", "m", "i", "f", "u", "l", "a", "b", "y", "v", "o", "_", "m", "a", "_"}));
    const Synthesizer synthesizer(*refset_, *inventory_);
    tracks_ = std::make_unique<ParamTracks>(synthesizer.Synthesize(*phones_).tracks);
  }
  static void TearDownTestSuite() {
    inventory_.reset();
    refset_.reset();
    phones_.reset();
    tracks_.reset();
  }
  static std::vector<double> Column(LabialParam p) {
    const Eigen::VectorXd c = tracks_->Column(p);
    return std::vector<double>(c.data(), c.data() + c.size());
  }
  static SpeakerValues Speaker() { return SpeakerValuesFromReferenceSet(*refset_, *inventory_); }
  static FaceExportSummary Export(const fs::path& path, FaceFormat format,
                                  const fs::path& map_file = {}) {
    FaceExportOptions options;
    options.format = format;
    options.map_file = map_file;
    if (format == FaceFormat::kFap) {
      options.template_markers = {{"LC", {26.0, 0.0, -5.0}},
                                  {"RC", {-26.0, 0.0, -5.0}},
                                  {"UL", {0.0, 5.0, 0.0}},
                                  {"SN", {0.0, 27.0, 4.0}}};
      options.template_source = "test template";
    }
    return WriteFaceExport(path, *tracks_, *phones_, *refset_, *inventory_, options);
  }

  static std::unique_ptr<Inventory> inventory_;
  static std::unique_ptr<ReferenceSet> refset_;
  static std::unique_ptr<PhoneSequence> phones_;
  static std::unique_ptr<ParamTracks> tracks_;
  labial::testing::TempDir dir_;
};
std::unique_ptr<Inventory> FacesTest::inventory_;
std::unique_ptr<ReferenceSet> FacesTest::refset_;
std::unique_ptr<PhoneSequence> FacesTest::phones_;
std::unique_ptr<ParamTracks> FacesTest::tracks_;

TEST(FaceMaps, BuiltInMappingsLoad) {
  EXPECT_FALSE(LoadArkitMap().blendshapes.empty());
  const FapMap fap = LoadFapMap();
  std::set<int> numbers;
  for (const auto& f : fap.faps) numbers.insert(f.number);
  EXPECT_EQ(numbers,
            (std::set<int>{3, 4, 5, 6, 7, 16, 17, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60}));
  EXPECT_FALSE(LoadRhubarbMap().phone_rules.empty());
  const GltfMap gltf = LoadGltfMap();
  ASSERT_EQ(gltf.targets.size(), 4u);
  EXPECT_EQ(gltf.targets[0].name, "LA");
  EXPECT_EQ(gltf.targets[3].name, "JA");
}

TEST_F(FacesTest, SpeakerValuesComeFromTheReferenceSet) {
  const SpeakerValues s = Speaker();
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_EQ(s.min_mm[p], refset_->ranges[p].min_mm);
    EXPECT_EQ(s.max_mm[p], refset_->ranges[p].max_mm);
  }
  // The closure: LA at the bilabials' centres, weighted by their occurrences.
  double sum = 0.0, count = 0.0;
  for (const char* bilabial : {"p", "b", "m"}) {
    const PhonemeStats* stats = refset_->FindStats(bilabial, LabialParam::kLA);
    ASSERT_NE(stats, nullptr) << bilabial;
    sum += stats->all.centre_mean_mm * static_cast<double>(stats->all.count);
    count += static_cast<double>(stats->all.count);
  }
  EXPECT_DOUBLE_EQ(s.closure_mm, sum / count);
  // The synthetic speaker closes its lips at 0 mm and rests at its rest values.
  EXPECT_NEAR(s.closure_mm, 0.0, 1.0);
  const labial::testing::SyntheticSpeaker speaker(*inventory_);
  EXPECT_NEAR(s.rest_mm[3], speaker.RestValue(LabialParam::kJA), 1.0);
}

TEST_F(FacesTest, ArkitCsvHasLiveLinkFaceLayoutAndJawOpenFollowsJa) {
  const fs::path path = dir_ / "take.csv";
  Export(path, FaceFormat::kArkit);
  const testing::LiveLinkTake take = testing::ReadLiveLinkCsv(path, 60.0);
  ASSERT_EQ(take.header.size(), 2u + 52u + 9u);
  for (std::size_t i = 0; i < 52; ++i) EXPECT_EQ(take.header[2 + i], kLiveLinkBlendshapes[i]);
  EXPECT_EQ(take.header[54], "HeadYaw");
  EXPECT_EQ(take.header.back(), "RightEyeRoll");
  ASSERT_EQ(take.times_s.size(), tracks_->num_frames());
  for (std::size_t f = 0; f < take.times_s.size(); ++f) {
    ASSERT_NEAR(take.times_s[f], static_cast<double>(f) / tracks_->rate_hz, 1e-3 / 60.0);
  }
  for (std::size_t i = 0; i < 52; ++i) {
    for (double w : take.columns.at(take.header[2 + i])) {
      ASSERT_GE(w, 0.0);
      ASSERT_LE(w, 1.0);
    }
  }
  for (double w : take.columns.at("HeadPitch")) EXPECT_EQ(w, 0.0);
  for (double w : take.columns.at("EyeBlinkLeft")) EXPECT_EQ(w, 0.0);
  const double r = Pearson(take.columns.at("JawOpen"), Column(LabialParam::kJA));
  EXPECT_GE(r, 0.99) << "jawOpen against JA";
  EXPECT_GE(Pearson(take.columns.at("MouthPucker"), Column(LabialParam::kPR)), 0.5);
}

TEST_F(FacesTest, ArkitMouthCloseMatchesJawOpenAtBilabialClosures) {
  const fs::path path = dir_ / "take.csv";
  Export(path, FaceFormat::kArkit);
  const testing::LiveLinkTake take = testing::ReadLiveLinkCsv(path, 60.0);
  const SpeakerValues s = Speaker();
  int checked = 0;
  for (const Phone& phone : phones_->phones) {
    if (phone.symbol != "p" && phone.symbol != "b" && phone.symbol != "m") continue;
    const auto f = static_cast<std::size_t>(
        std::lround((0.5 * (phone.start_s + phone.end_s) - tracks_->start_s) * tracks_->rate_hz));
    const double la = tracks_->values(static_cast<Eigen::Index>(f), 0);
    const double lip_open = (la - s.closure_mm) / (s.max_mm[0] - s.closure_mm);
    // Closed lips over the jaw: MouthClose takes up JawOpen less what the lips opened.
    EXPECT_NEAR(take.columns.at("MouthClose")[f],
                std::clamp(take.columns.at("JawOpen")[f] - lip_open, 0.0, 1.0), 2e-6);
    EXPECT_LT(lip_open, 0.1) << phone.symbol << " at " << phone.start_s;
    ++checked;
  }
  EXPECT_EQ(checked, 4);  // p m b m
}

TEST_F(FacesTest, FapFileReadsBackWithLipAndJawFapsInFapUnits) {
  const fs::path path = dir_ / "lips.fap";
  Export(path, FaceFormat::kFap);
  const testing::FapFile fap = testing::ReadFapFile(path);
  EXPECT_EQ(fap.version, "2.1");
  EXPECT_EQ(fap.name, "labial");
  EXPECT_EQ(fap.fps, tracks_->rate_hz);
  ASSERT_EQ(fap.num_frames, static_cast<int>(tracks_->num_frames()));
  const std::set<int> expected = {3, 4, 5, 6, 7, 16, 17, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60};
  for (const auto& mask : fap.masks) {
    for (int k = 1; k <= 68; ++k) ASSERT_EQ(mask[k - 1], expected.count(k) == 1) << "FAP " << k;
  }
  // open_jaw in MNS units: (JA - min) / (MNS / 1024), MNS = |SN - UL| of the template.
  const double mns = std::sqrt(22.0 * 22.0 + 4.0 * 4.0);
  const SpeakerValues s = Speaker();
  std::vector<double> open_jaw;
  for (std::size_t f = 0; f < fap.values.size(); ++f) {
    open_jaw.push_back(fap.values[f][2]);
    const double ja = tracks_->values(static_cast<Eigen::Index>(f), 3);
    ASSERT_EQ(fap.values[f][2],
              std::max(0.0, static_cast<double>(std::llround((ja - s.min_mm[3]) * 1024.0 / mns))));
  }
  EXPECT_GE(Pearson(open_jaw, Column(LabialParam::kJA)), 0.99) << "open_jaw against JA";
  // The upper lip goes up (lower_t_midlip < 0) when the lips open.
  std::vector<double> lower_t;
  for (const auto& v : fap.values) lower_t.push_back(v[3]);
  EXPECT_LE(Pearson(lower_t, Column(LabialParam::kLA)), -0.99);
}

TEST(FapUnits, FromTheTemplateOrTheMapping) {
  const FapMap map = LoadFapMap();
  const std::vector<TemplateMarker> with_nose = {{"LC", {25.0, 0.0, 0.0}},
                                                 {"RC", {-25.0, 0.0, 0.0}},
                                                 {"UL", {0, 4.0, 0}},
                                                 {"NS", {0, 24.0, 0}}};
  const FapUnits units = ResolveFapUnits(map, with_nose, "m.yaml");
  EXPECT_DOUBLE_EQ(units.mw_mm, 50.0);
  EXPECT_DOUBLE_EQ(units.mns_mm, 20.0);
  // No nose-base marker: the mapping's ratio.
  const std::vector<TemplateMarker> without_nose(with_nose.begin(), with_nose.begin() + 3);
  EXPECT_DOUBLE_EQ(ResolveFapUnits(map, without_nose, "m.yaml").mns_mm, 0.42 * 50.0);
  // No template and no units in the mapping: an error that says what to give.
  try {
    ResolveFapUnits(map, {}, "");
    FAIL() << "no FAP units without a template";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("--manifest"), std::string::npos) << e.what();
  }
  FapMap explicit_units = map;
  explicit_units.mns_mm = 30.0;
  explicit_units.mw_mm = 55.0;
  EXPECT_DOUBLE_EQ(ResolveFapUnits(explicit_units, {}, "").mw_mm, 55.0);
}

TEST_F(FacesTest, RhubarbCuesPutEveryBilabialOnA) {
  const fs::path json = dir_ / "cues.json", tsv = dir_ / "cues.tsv";
  Export(json, FaceFormat::kRhubarb);
  Export(tsv, FaceFormat::kRhubarb);
  const testing::RhubarbCues from_json = testing::ReadRhubarbJson(json);
  const testing::RhubarbCues from_tsv = testing::ReadRhubarbTsv(tsv);
  ASSERT_EQ(from_json.cues.size(), from_tsv.cues.size());
  for (std::size_t i = 0; i < from_json.cues.size(); ++i) {
    EXPECT_EQ(from_json.cues[i].value, from_tsv.cues[i].value);
    EXPECT_NEAR(from_json.cues[i].start_s, from_tsv.cues[i].start_s, 1e-9);
  }
  EXPECT_NEAR(from_json.duration_s, tracks_->start_s + tracks_->duration_s(), 0.006);
  const auto shape_at = [&](double t) {
    for (const auto& cue : from_json.cues) {
      if (t >= cue.start_s && t < cue.end_s) return cue.value;
    }
    return std::string("?");
  };
  std::map<std::string, std::string> expected = {{"p", "A"}, {"b", "A"}, {"m", "A"},
                                                 {"f", "G"}, {"v", "G"}, {"l", "H"}};
  int bilabials = 0;
  for (const Phone& phone : phones_->phones) {
    const double centre = 0.5 * (phone.start_s + phone.end_s);
    if (phone.pause) {
      EXPECT_EQ(shape_at(centre), "X") << "pause at " << phone.start_s;
      continue;
    }
    const auto shape = expected.find(phone.symbol);
    if (shape == expected.end()) continue;
    EXPECT_EQ(shape_at(centre), shape->second) << phone.symbol << " at " << phone.start_s;
    bilabials += shape->second == "A";
  }
  EXPECT_EQ(bilabials, 4);  // p m b m
  // The open vowel /a/ after /p/ is open (C or D), the rounded /u/ rounded (E or F).
  EXPECT_TRUE(shape_at(0.5 * (phones_->phones[2].start_s + phones_->phones[2].end_s)) == "C" ||
              shape_at(0.5 * (phones_->phones[2].start_s + phones_->phones[2].end_s)) == "D");
  const std::string u = shape_at(0.5 * (phones_->phones[6].start_s + phones_->phones[6].end_s));
  EXPECT_TRUE(u == "E" || u == "F") << u;
}

TEST_F(FacesTest, GltfReadsBackAndItsWeightsFollowTheParameters) {
  const fs::path path = dir_ / "lips.glb";
  Export(path, FaceFormat::kGltf);
  const testing::GlbMorphAnimation glb = testing::ReadGlb(path);
  EXPECT_EQ(glb.target_names, (std::vector<std::string>{"LA", "PR", "ST", "JA"}));
  EXPECT_EQ(glb.interpolation, "LINEAR");
  ASSERT_EQ(glb.times_s.size(), tracks_->num_frames());
  for (std::size_t f = 0; f < glb.times_s.size(); ++f) {
    ASSERT_NEAR(glb.times_s[f], static_cast<double>(f) / tracks_->rate_hz, 1e-6);
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    const std::vector<double> w(glb.weights[p].begin(), glb.weights[p].end());
    EXPECT_GE(Pearson(w, Column(static_cast<LabialParam>(p))), 0.9999) << glb.target_names[p];
  }
}

TEST_F(FacesTest, GltfMorphTargetsReproduceTheMeshGeometry) {
  const SpeakerValues s = Speaker();
  const GltfMap map = LoadGltfMap();
  const LipMesh mesh = BuildLipMesh(map, s);
  double worst = 0.0;
  for (std::size_t f = 0; f < tracks_->num_frames(); f += 7) {
    std::array<double, kNumLabialParams> params{};
    for (int p = 0; p < kNumLabialParams; ++p)
      params[p] = tracks_->values(static_cast<Eigen::Index>(f), p);
    const std::vector<Eigen::Vector3d> morphed = mesh.Pose(mesh.Weights(params.data()));
    const std::vector<Eigen::Vector3d> exact = LipMeshGeometry(map, s, params);
    for (std::size_t i = 0; i < exact.size(); ++i)
      worst = std::max(worst, (morphed[i] - exact[i]).norm());
  }
  EXPECT_LT(worst, 1e-9);
  // The inner aperture at the middle is LA above the closure.
  std::array<double, kNumLabialParams> open = {s.closure_mm + 10.0, s.rest_mm[1], s.rest_mm[2],
                                               s.rest_mm[3]};
  const std::vector<Eigen::Vector3d> v = LipMeshGeometry(map, s, open);
  const int n = map.contour_points;
  EXPECT_NEAR(v[n / 4].y() - v[3 * n / 4].y(), 10.0, 1e-9);
}

TEST_F(FacesTest, GltfOpensInBlenderWithTheTrajectoriesAsShapeKeyAction) {
  std::string version;
  if (labial::testing::RunCommand("blender --version", &version) != 0) {
    GTEST_SKIP() << "blender is not installed (Debian package blender): the glTF is checked by "
                    "the reader only";
  }
  const fs::path glb = dir_ / "lips.glb", out = dir_ / "blender.json";
  Export(glb, FaceFormat::kGltf);
  const fs::path script = labial::testing::SourceDir() / "faces" / "testing" / "blender_import.py";
  std::string log;
  const int status =
      labial::testing::RunCommand("blender --background --factory-startup --python " +
                                      script.string() + " -- " + glb.string() + " " + out.string(),
                                  &log);
  ASSERT_EQ(status, 0) << log;
  ASSERT_TRUE(fs::exists(out)) << log;
  const nlohmann::json result = nlohmann::json::parse(ReadFile(out));
  ASSERT_EQ(result["meshes"].size(), 1u) << result.dump();
  const auto& mesh = result["meshes"][0];
  EXPECT_EQ(mesh["vertices"].get<int>(), 3 * LoadGltfMap().contour_points);
  EXPECT_EQ(mesh["shape_keys"], (std::vector<std::string>{"Basis", "LA", "PR", "ST", "JA"}));
  const testing::GlbMorphAnimation glb_back = testing::ReadGlb(glb);
  const double fps = result["fps"].get<double>();
  for (int p = 0; p < kNumLabialParams; ++p) {
    const std::string name = glb_back.target_names[p];
    const std::string path = "key_blocks[\"" + name + "\"].value";
    ASSERT_TRUE(mesh["curves"].contains(path)) << mesh["curves"].dump().substr(0, 400);
    const auto& keys = mesh["curves"][path];
    ASSERT_EQ(keys.size(), tracks_->num_frames()) << name;
    std::vector<double> values;
    for (std::size_t f = 0; f < keys.size(); ++f) {
      // Blender keys the action in scene frames: the key times times the scene's rate.
      ASSERT_NEAR(keys[f][0].get<double>() - keys[0][0].get<double>(), glb_back.times_s[f] * fps,
                  1e-3)
          << name << " key " << f;
      ASSERT_NEAR(keys[f][1].get<double>(), glb_back.weights[p][f], 1e-6) << name << " key " << f;
      values.push_back(keys[f][1].get<double>());
    }
    EXPECT_GE(Pearson(values, Column(static_cast<LabialParam>(p))), 0.9999) << name;
  }
}

TEST_F(FacesTest, MeshStillsAreWritten) {
  const LipMesh mesh = BuildLipMesh(LoadGltfMap(), Speaker());
  const fs::path png = dir_ / "stills.png";
  WriteMeshStills(png, mesh, {{"rest", {0.2, 0.5, 0.5, 0.3}}, {"open", {1.0, 0.5, 0.5, 1.0}}});
  const std::string bytes = ReadFile(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

TEST_F(FacesTest, UserMapOverridesOnlyTheEntriesItNames) {
  const fs::path user = dir_ / "mine.yaml";
  WriteFileAtomically(
      user,
      "blendshapes:\n"
      "  JawOpen: {terms: [{param: JA, from: min, to: max, gain: 0.5}], min: 0, max: 1}\n"
      "speaker:\n"
      "  JA: {min: -1.0}\n");
  const ArkitMap map = LoadArkitMap(user);
  int jaw = 0, close = 0;
  for (const Channel& c : map.blendshapes) {
    if (c.name == "JawOpen") {
      ++jaw;
      EXPECT_EQ(c.terms[0].gain, 0.5);
      EXPECT_NE(c.where.find("mine.yaml"), std::string::npos);
    }
    close += c.name == "MouthClose";
  }
  EXPECT_EQ(jaw, 1);
  EXPECT_EQ(close, 1) << "the built-in MouthClose is kept";
  SpeakerValues s = Speaker();
  ApplySpeakerOverrides(user, &s);
  EXPECT_EQ(s.min_mm[3], -1.0);
}

TEST_F(FacesTest, BadMappingsAndPathsAreClearErrors) {
  const fs::path bad_param = dir_ / "bad.yaml";
  WriteFileAtomically(bad_param, "blendshapes:\n  JawOpen:\n    terms: [{param: XX, from: min}]\n");
  try {
    LoadArkitMap(bad_param);
    FAIL() << "param XX accepted";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("line 3"), std::string::npos) << what;
    EXPECT_NE(what.find("LA, PR, ST, JA"), std::string::npos) << what;
  }
  const fs::path bad_name = dir_ / "name.yaml";
  WriteFileAtomically(bad_name,
                      "blendshapes:\n  JawOpenn: {terms: [{param: JA, from: min, to: max}]}\n");
  EXPECT_THROW(Export(dir_ / "x.csv", FaceFormat::kArkit, bad_name), DataError);
  const fs::path bad_anchor = dir_ / "anchor.yaml";
  WriteFileAtomically(bad_anchor, "targets:\n  JA: {param: JA, from: lowest, to: max}\n");
  EXPECT_THROW(LoadGltfMap(bad_anchor), DataError);
  const fs::path bad_features = dir_ / "features.yaml";
  WriteFileAtomically(bad_features, "phones:\n  - {shape: A, features: \"place=bilabal\"}\n");
  try {
    LoadRhubarbMap(bad_features);
    FAIL() << "place=bilabal accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("features.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bilabal"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Export(dir_ / "lips.gltf", FaceFormat::kGltf), UsageError);
  EXPECT_THROW(Export(dir_ / "cues.xml", FaceFormat::kRhubarb), UsageError);
  EXPECT_FALSE(fs::exists(dir_ / "lips.gltf"));
}

TEST(LiveLinkTimecode, FramesAndSubframes) {
  EXPECT_EQ(LiveLinkTimecode(0.0, 60.0), "00:00:00:00.000");
  EXPECT_EQ(LiveLinkTimecode(1.0 / 120.0, 60.0), "00:00:00:00.500");
  EXPECT_EQ(LiveLinkTimecode(61.5, 60.0), "00:01:01:30.000");
  EXPECT_EQ(LiveLinkTimecode(3600.0 + 59.0 / 60.0, 60.0), "01:00:00:59.000");
}

}  // namespace
}  // namespace labial::faces
