#include "training/reference_set.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/hdf5.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

namespace fs = std::filesystem;

// Whether Debian's python3 with h5py is here (the tests that read or edit files with it).
bool HaveH5py() {
  std::string probe;
  return fs::exists("/usr/bin/python3") &&
         testing::RunCommand("/usr/bin/python3 -c 'import h5py'", &probe) == 0;
}

// Runs `code` on the HDF5 file at `path` opened with h5py as f (read-write): how the tests make
// files as older labials wrote them. Returns python's exit status; its output into *out.
int EditWithH5py(const fs::path& path, const std::string& code, std::string* out) {
  return testing::RunCommand(
      "/usr/bin/python3 -c \"import h5py,sys; f=h5py.File(sys.argv[1],'r+'); " + code + "\" " +
          path.string(),
      out);
}

// The error that reading `set` back from a file gives (a DataError's text; empty, and a failure,
// when it reads).
std::string ReadBackError(const ReferenceSet& set) {
  testing::TempDir dir;
  WriteReferenceSet(dir / "m.h5", set);
  try {
    ReadReferenceSet(dir / "m.h5");
  } catch (const DataError& e) {
    return e.what();
  }
  ADD_FAILURE() << "the set was read back";
  return "";
}

ReferenceSet SampleSet() {
  ReferenceSet set;
  set.metadata.speaker = "spk01";
  set.metadata.language = "fr";
  set.metadata.tool_version = "0.1.0";
  set.metadata.manifest_sha256 = std::string(64, 'a');
  set.metadata.created_utc = "2026-12-13T11:00:00Z";
  set.metadata.training_options = {{"fit.loss", "huber"}, {"adopt_spread_percent", "5"}};
  set.ranges[0] = ParamRange{true, 0.0, 16.0};
  set.ranges[1] = ParamRange{true, -2.0, 9.0};
  set.ranges[2] = ParamRange{false, 0.0, 0.0};  // e.g. EMA without a mouth-corner sensor
  set.ranges[3] = ParamRange{true, 1.0, 13.0};
  ReferenceSigmoid iky;
  iky.key = {LabialParam::kPR, {"i", "k", "y"}};
  iky.vi = 0.1;
  iky.vf = 8.9;
  iky.c = 41.5;
  iky.t0 = RelativeT0{0.42, 0.038, 0.09};
  iky.first_duration_s = 0.12;
  iky.last_duration_s = 0.11;
  iky.rms_mm = 0.05;
  iky.rms_percent = 0.45;
  iky.max_rms_percent = 0.6;
  iky.num_samples = 96;
  iky.source_items = {"vcv_iky_0", "vcv_iky_1", "vcv_iky_2"};
  iky.vi_sd = 0.02;
  iky.vf_sd = 0.03;
  iky.c_sd = 1.5;
  iky.t0_fraction_sd = 0.04;
  iky.t0_offset_sd = 0.003;
  set.sigmoids[iky.key] = iky;
  ReferenceSigmoid ap;
  ap.key = {LabialParam::kLA, {"a", "p"}};
  ap.vi = 15.8;
  ap.vf = 0.1;
  ap.c = 62.0;
  ap.t0 = RelativeT0{0.0, 0.011, 0.0};
  ap.num_samples = 20;
  ap.source_items = {"vcv_apa_0"};
  set.sigmoids[ap.key] = ap;
  PhonemeStats p;
  p.phoneme = "p";
  p.param = LabialParam::kLA;
  p.all = ValueStats{48, -0.1, 6.0, 1.2, 0.02, 0.05};
  p.by_context["a_i"] = ValueStats{3, -0.05, 5.0, 1.1, 0.01, 0.02};
  p.by_context["#_a"] = ValueStats{1, 0.0, 4.0, 1.0, 0.03, 0.0};
  p.context_sd_mm = 0.01;
  set.phoneme_stats.push_back(p);
  PhonemeStats y;
  y.phoneme = "y";
  y.param = LabialParam::kPR;
  y.all = ValueStats{30, 8.0, 9.5, 8.9, 9.0, 0.2};
  set.phoneme_stats.push_back(y);
  VowelReference a;
  a.phoneme = "a";
  a.mean_mm = {16.0, 1.0, std::nan(""), 12.0};
  a.sd_mm = {0.1, 0.05, std::nan(""), 0.2};
  a.count = 3;
  a.source_items = {"vowel_a_0", "vowel_a_1", "vowel_a_2"};
  set.vowels["a"] = a;
  ConstraintEntry e1{"p", LabialParam::kLA, true, true, 0.4, 0.1, 48, "prior confirmed"};
  ConstraintEntry e2{"y", LabialParam::kPR, true, true, 2.0, 1.0, 30, "prior confirmed"};
  ConstraintEntry e3{
      "y",          LabialParam::kST, false, false,
      std::nan(""), std::nan(""),     0,     "prior; parameter not available in the recordings"};
  set.constraints.entries = {e1, e2, e3};
  set.constraints.st_on_pr = StOnPrDependency{true, -0.8, 30.0, -0.99, 5000};
  return set;
}

void ExpectSameDouble(double a, double b) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b));
  } else {
    EXPECT_DOUBLE_EQ(a, b);
  }
}

TEST(ReferenceKey, StringFormRoundTrips) {
  const ReferenceKey key{LabialParam::kPR, {"i", "k", "y"}};
  EXPECT_EQ(key.ToString(), "PR:i k y");
  ReferenceKey parsed;
  ASSERT_TRUE(ReferenceKey::Parse("PR:i k y", &parsed));
  EXPECT_EQ(parsed, key);
  EXPECT_FALSE(ReferenceKey::Parse("XX:i y", &parsed));
  EXPECT_FALSE(ReferenceKey::Parse("PR:i", &parsed));
  EXPECT_FALSE(ReferenceKey::Parse("i k y", &parsed));
}

TEST(RelativeT0, KeepsRelativePositionOrOffset) {
  const RelativeT0 inside{0.25, 0.02, 0.08};
  EXPECT_DOUBLE_EQ(inside.Absolute(1.0, 1.2), 1.05);  // a quarter of the new gap
  EXPECT_DOUBLE_EQ(inside.Absolute(1.0, 1.0), 1.02);  // adjacent in the sentence: the offset
  const RelativeT0 adjacent{0.0, 0.011, 0.0};
  EXPECT_DOUBLE_EQ(adjacent.Absolute(2.0, 2.3), 2.011);
}

TEST(RelativeT0, BeyondTheGapKeepsItsPlaceInsideTheVowel) {
  // Recorded: t0 half a gap (0.05 s) past the last phoneme's onset.
  const RelativeT0 late{1.5, 0.15, 0.1};
  // A cluster three times as long: still 0.05 s past the onset (the fraction would say 0.15 s).
  EXPECT_NEAR(late.Absolute(1.0, 1.3), 1.35, 1e-12);
  // The last phoneme twice as long as recorded: twice as far into it.
  EXPECT_NEAR(late.Absolute(1.0, 1.3, 1.0, 2.0), 1.40, 1e-12);
  // Before the end of the first phoneme, likewise.
  const RelativeT0 early{-0.5, -0.05, 0.1};
  EXPECT_NEAR(early.Absolute(1.0, 1.3), 0.95, 1e-12);
  EXPECT_NEAR(early.Absolute(1.0, 1.3, 0.5, 1.0), 0.975, 1e-12);
  // Inside the gap the fraction of the new gap, whatever the vowels' durations.
  const RelativeT0 inside{0.25, 0.02, 0.08};
  EXPECT_NEAR(inside.Absolute(1.0, 1.2, 3.0, 3.0), 1.05, 1e-12);

  ReferenceSigmoid ref;
  ref.t0 = late;
  ref.last_duration_s = 0.1;
  EXPECT_NEAR(ref.ToSigmoid(1.0, 1.3).t0, 1.35, 1e-12);
  EXPECT_NEAR(ref.ToSigmoid(1.0, 1.3, 0.08, 0.2).t0, 1.40, 1e-12);
  ref.last_duration_s = 0.0;  // a set without recorded durations: unscaled
  EXPECT_NEAR(ref.ToSigmoid(1.0, 1.3, 0.08, 0.2).t0, 1.35, 1e-12);
}

TEST(ReferenceSet, LookupByKey) {
  const ReferenceSet set = SampleSet();
  ASSERT_NE(set.Find(LabialParam::kPR, "i k y"), nullptr);
  EXPECT_EQ(set.Find(LabialParam::kPR, std::vector<std::string>{"i", "k", "y"})->c, 41.5);
  EXPECT_EQ(set.Find(LabialParam::kLA, "i k y"), nullptr);
  EXPECT_EQ(set.Find(LabialParam::kPR, "i y"), nullptr);
  EXPECT_EQ(set.SigmoidsOf(LabialParam::kLA).size(), 1u);
  EXPECT_NE(set.FindStats("p", LabialParam::kLA), nullptr);
  EXPECT_EQ(set.FindStats("p", LabialParam::kPR), nullptr);
  EXPECT_TRUE(set.constraints.Constrains("y", LabialParam::kST));  // through ST on PR
  EXPECT_FALSE(set.constraints.Constrains("k", LabialParam::kPR));
}

TEST(ReferenceSet, WriteReadRoundTripsEverything) {
  testing::TempDir dir;
  const fs::path path = dir / "speaker.h5";
  const ReferenceSet set = SampleSet();
  WriteReferenceSet(path, set);
  const ReferenceSet back = ReadReferenceSet(path);
  EXPECT_EQ(back.metadata.format_version, ReferenceSet::kFormatVersion);
  EXPECT_EQ(back.metadata.speaker, "spk01");
  EXPECT_EQ(back.metadata.language, "fr");
  EXPECT_EQ(back.metadata.tool_version, "0.1.0");
  EXPECT_EQ(back.metadata.manifest_sha256, set.metadata.manifest_sha256);
  EXPECT_EQ(back.metadata.created_utc, set.metadata.created_utc);
  EXPECT_EQ(back.metadata.training_options, set.metadata.training_options);
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_EQ(back.ranges[p].available, set.ranges[p].available);
    EXPECT_EQ(back.ranges[p].min_mm, set.ranges[p].min_mm);
    EXPECT_EQ(back.ranges[p].max_mm, set.ranges[p].max_mm);
  }
  ASSERT_EQ(back.sigmoids.size(), 2u);
  for (const auto& [key, s] : set.sigmoids) {
    const ReferenceSigmoid* r = back.Find(key);
    ASSERT_NE(r, nullptr) << key.ToString();
    EXPECT_EQ(r->vi, s.vi);
    EXPECT_EQ(r->vf, s.vf);
    EXPECT_EQ(r->c, s.c);
    EXPECT_EQ(r->t0.t0_fraction, s.t0.t0_fraction);
    EXPECT_EQ(r->t0.t0_offset_s, s.t0.t0_offset_s);
    EXPECT_EQ(r->t0.gap_s, s.t0.gap_s);
    EXPECT_EQ(r->first_duration_s, s.first_duration_s);
    EXPECT_EQ(r->last_duration_s, s.last_duration_s);
    EXPECT_EQ(r->rms_mm, s.rms_mm);
    EXPECT_EQ(r->rms_percent, s.rms_percent);
    EXPECT_EQ(r->max_rms_percent, s.max_rms_percent);
    EXPECT_EQ(r->num_samples, s.num_samples);
    EXPECT_EQ(r->source_items, s.source_items);
    EXPECT_EQ(r->vi_sd, s.vi_sd);
    EXPECT_EQ(r->vf_sd, s.vf_sd);
    EXPECT_EQ(r->c_sd, s.c_sd);
    EXPECT_EQ(r->t0_fraction_sd, s.t0_fraction_sd);
    EXPECT_EQ(r->t0_offset_sd, s.t0_offset_sd);
  }
  ASSERT_EQ(back.phoneme_stats.size(), 2u);
  const PhonemeStats* p = back.FindStats("p", LabialParam::kLA);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->all.count, 48u);
  EXPECT_EQ(p->all.centre_sd_mm, 0.05);
  EXPECT_EQ(p->context_sd_mm, 0.01);
  ASSERT_EQ(p->by_context.size(), 2u);
  EXPECT_EQ(p->by_context.at("a_i").count, 3u);
  EXPECT_EQ(p->by_context.at("#_a").max_mm, 4.0);
  const VowelReference* a = back.FindVowel("a");
  ASSERT_NE(a, nullptr);
  for (int k = 0; k < 4; ++k) {
    ExpectSameDouble(a->mean_mm[k], set.vowels.at("a").mean_mm[k]);
    ExpectSameDouble(a->sd_mm[k], set.vowels.at("a").sd_mm[k]);
  }
  EXPECT_EQ(a->count, 3u);
  EXPECT_EQ(a->source_items, set.vowels.at("a").source_items);
  ASSERT_EQ(back.constraints.entries.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const ConstraintEntry& x = set.constraints.entries[i];
    const ConstraintEntry& y = back.constraints.entries[i];
    EXPECT_EQ(x.phoneme, y.phoneme);
    EXPECT_EQ(x.param, y.param);
    EXPECT_EQ(x.prior, y.prior);
    EXPECT_EQ(x.constrains, y.constrains);
    ExpectSameDouble(x.spread_percent, y.spread_percent);
    ExpectSameDouble(x.context_spread_percent, y.context_spread_percent);
    EXPECT_EQ(x.count, y.count);
    EXPECT_EQ(x.reason, y.reason);
  }
  EXPECT_TRUE(back.constraints.st_on_pr.used);
  EXPECT_EQ(back.constraints.st_on_pr.slope, -0.8);
  EXPECT_EQ(back.constraints.st_on_pr.num_samples, 5000u);
}

TEST(ReferenceSet, EmptySetRoundTrips) {
  testing::TempDir dir;
  const fs::path path = dir / "empty.h5";
  ReferenceSet set;
  set.metadata.speaker = "nobody";
  WriteReferenceSet(path, set);
  const ReferenceSet back = ReadReferenceSet(path);
  EXPECT_TRUE(back.sigmoids.empty());
  EXPECT_TRUE(back.vowels.empty());
  EXPECT_EQ(back.metadata.speaker, "nobody");
}

TEST(ReferenceSet, TruncatedFileIsADataError) {
  testing::TempDir dir;
  const fs::path path = dir / "speaker.h5";
  WriteReferenceSet(path, SampleSet());
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  try {
    ReadReferenceSet(path);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), path) << e.what();
  }
}

TEST(ReferenceSet, ForeignFilesAreDataErrors) {
  testing::TempDir dir;
  // Not HDF5.
  const fs::path text = dir / "notes.h5";
  std::ofstream(text) << "hello\n";
  try {
    ReadReferenceSet(text);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
  // HDF5, but not a reference set.
  const fs::path other = dir / "other.h5";
  {
    hdf5::FileWriter w(other);
    w.root().SetAttribute("labial_format", "tracks");
    w.Commit();
  }
  try {
    ReadReferenceSet(other);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("not a labial reference set"), std::string::npos)
        << e.what();
  }
  // Missing.
  EXPECT_THROW(ReadReferenceSet(dir / "absent.h5"), DataError);
}

TEST(ReferenceSet, NewerFormatVersionIsRefused) {
  testing::TempDir dir;
  const fs::path path = dir / "v3.h5";
  {
    hdf5::FileWriter w(path);
    w.root().SetAttribute("labial_format", "labial_reference_set");
    w.root().SetAttribute("format_version", ReferenceSet::kFormatVersion + 1);
    w.Commit();
  }
  try {
    ReadReferenceSet(path);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  fmt::format("format_version {}", ReferenceSet::kFormatVersion + 1)),
              std::string::npos)
        << e.what();
  }
}

TEST(ReferenceSet, SynthesisSettingsRoundTrip) {
  testing::TempDir dir;
  ReferenceSet set = SampleSet();
  EXPECT_FALSE(set.synthesis.selected);
  set.synthesis.selected = true;
  set.synthesis.paradigmatic_scale = {0.0, 0.5, 1.0, 2.0};
  set.synthesis.stiffness = {0.01, std::nan(""), 1.0, 0.3};
  set.synthesis.context_vowel_targets = {-1, 0, 1, 1};
  set.synthesis.junction_incoming_weight = {0.5, std::nan(""), 0.9, 1.0};
  set.synthesis.junction_blend = {1.0, 2.0, std::nan(""), 0.0};
  set.synthesis.junction_relevel = {0.0, std::nan(""), 1.0, 0.5};
  set.synthesis.method = "4-fold cross-validation";
  WriteReferenceSet(dir / "s.h5", set);
  const ReferenceSet back = ReadReferenceSet(dir / "s.h5");
  EXPECT_TRUE(back.synthesis.selected);
  EXPECT_EQ(back.synthesis.paradigmatic_scale, set.synthesis.paradigmatic_scale);
  EXPECT_DOUBLE_EQ(back.synthesis.stiffness[0], 0.01);
  EXPECT_TRUE(std::isnan(back.synthesis.stiffness[1]));
  EXPECT_DOUBLE_EQ(back.synthesis.stiffness[3], 0.3);
  EXPECT_EQ(back.synthesis.context_vowel_targets, set.synthesis.context_vowel_targets);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_incoming_weight[0], 0.5);
  EXPECT_TRUE(std::isnan(back.synthesis.junction_incoming_weight[1]));
  EXPECT_DOUBLE_EQ(back.synthesis.junction_incoming_weight[2], 0.9);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_incoming_weight[3], 1.0);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_blend[0], 1.0);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_blend[1], 2.0);
  EXPECT_TRUE(std::isnan(back.synthesis.junction_blend[2]));
  EXPECT_DOUBLE_EQ(back.synthesis.junction_blend[3], 0.0);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_relevel[0], 0.0);
  EXPECT_TRUE(std::isnan(back.synthesis.junction_relevel[1]));
  EXPECT_DOUBLE_EQ(back.synthesis.junction_relevel[2], 1.0);
  EXPECT_DOUBLE_EQ(back.synthesis.junction_relevel[3], 0.5);
  EXPECT_EQ(back.synthesis.method, "4-fold cross-validation");
}

// A junction setting out of its range is refused by name and index: a re-levelling above 1 or a
// weight below 0 would move sigmoids past the node or away from it.
TEST(ReferenceSet, JunctionSettingsOutOfRangeAreADataError) {
  ReferenceSet set = SampleSet();
  set.synthesis.junction_relevel = {0.0, 0.5, 1.5, 1.0};
  std::string error = ReadBackError(set);
  EXPECT_NE(error.find("/synthesis"), std::string::npos) << error;
  EXPECT_NE(error.find("junction_relevel[2] = 1.5"), std::string::npos) << error;
  set.synthesis.junction_relevel = {0.0, 0.5, 1.0, 1.0};
  set.synthesis.junction_incoming_weight = {-0.25, 0.5, 0.5, 0.5};
  error = ReadBackError(set);
  EXPECT_NE(error.find("junction_incoming_weight[0] = -0.25"), std::string::npos) << error;
}

TEST(ReferenceSet, FailedWriteLeavesThePreviousFile) {
  testing::TempDir dir;
  const fs::path path = dir / "speaker.h5";
  WriteReferenceSet(path, SampleSet());
  // A writer that cannot create its file (its folder would have to be a regular file) fails
  // with a DataError and leaves nothing behind.
  std::ofstream(dir / "blocker") << "a file, not a folder\n";
  EXPECT_THROW(WriteReferenceSet(dir / "blocker" / "x.h5", SampleSet()), DataError);
  // The earlier file is untouched and readable.
  EXPECT_EQ(ReadReferenceSet(path).sigmoids.size(), 2u);
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "speaker.h5" || name == "blocker") << "left behind: " << entry.path();
  }
}

TEST(ReferenceSet, ReadableWithH5py) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  const fs::path path = dir / "speaker.h5";
  WriteReferenceSet(path, SampleSet());
  const std::string script =
      "import h5py,sys\n"
      "f=h5py.File(sys.argv[1],'r')\n"
      "assert f.attrs['labial_format']=='labial_reference_set'\n"
      "g=f['sigmoids/PR']\n"
      "assert g.attrs['count']==1\n"
      "assert list(g['key'].asstr()[...])==['i k y']\n"
      "assert abs(g['c'][0]-41.5)<1e-12 and g['c'].attrs['unit']=='1/s'\n"
      "s=g['source_items_start'][...]\n"
      "assert list(g['source_items'].asstr()[s[0]:s[1]])==['vcv_iky_0','vcv_iky_1','vcv_iky_2']\n"
      "assert f['vowels/mean_mm'].shape==(1,4)\n"
      "assert f['constraints'].attrs['constraining_ST']=='y'\n"
      "assert f['constraints/st_on_pr'].attrs['slope']==-0.8\n"
      "print('ok')\n";
  const fs::path py = dir / "check.py";
  std::ofstream(py) << script;
  std::string out;
  EXPECT_EQ(testing::RunCommand("/usr/bin/python3 " + py.string() + " " + path.string(), &out), 0)
      << out;
  EXPECT_NE(out.find("ok"), std::string::npos) << out;
}

// The set's other two models, auto's choice, the closure (format 3) and its contact timing
// (format 5), read back and with h5py.
ReferenceSet SetWithModels() {
  ReferenceSet set = SampleSet();
  set.closure.la_mm = 0.25;
  set.closure.segments = 41;
  set.closure.timing.onset = {{"*", {-0.004, 41}}, {"*vowel", {0.002, 30}}, {"a", {0.006, 12}}};
  set.closure.timing.release = {{"*", {0.03, 41}}, {"*pause", {0.2, 3}}};
  set.closure.timing.closing_mm_per_s = 480.0;
  set.closure.timing.opening_mm_per_s = 250.0;
  set.closure.timing.margin_s = 0.004;
  DominanceModelData& d = set.dominance;
  d.fitted = true;
  d.exponent = 1.0;
  d.window_s = 0.6;
  d.available = {true, true, false, true};
  d.default_target_mm = {8.0, 3.5, 0.0, 7.0};
  d.phonemes[0] = {{"_", 10.0, 0.1, 3.0, 3.1, 0.0, -20.0, false},
                   {"p", 0.2, 1.5, 4.0, 4.5, 0.01, 2.5, true}};
  WindowModelData& w = set.window;
  w.fitted = true;
  w.step_s = 0.025;
  w.features = {"pause", "vowel"};
  w.method = "3-fold cross-validation";
  w.params[1].fitted = true;
  w.params[1].context_steps = 1;
  w.params[1].output_steps = 0;
  w.params[1].ridge = 0.001;
  w.params[1].min_mm = -2.0;
  w.params[1].max_mm = 9.0;
  w.params[1].weights = Eigen::MatrixXd::Constant(3 * 2 + 1, 1, 0.5);
  set.choice.decided = true;
  set.choice.mix = ModelMix::Single({SynthesisModel::kPaper, SynthesisModel::kWindow,
                                     SynthesisModel::kPaper, SynthesisModel::kDominance});
  set.choice.mix.weight[2] = {0.7, 0.3, 0.0};
  set.choice.cv_rmse_percent[1] = {7.0, 6.5, 6.1};
  set.choice.auto_cv_rmse_percent = {5.0, 6.0, 5.5, 4.5};
  set.choice.method = "least pooled held-out RMSE";
  return set;
}

TEST(ReferenceSet, ModelsRoundTrip) {
  testing::TempDir dir;
  const ReferenceSet set = SetWithModels();
  WriteReferenceSet(dir / "m.h5", set);
  const ReferenceSet back = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(back.metadata.format_version, ReferenceSet::kFormatVersion);
  EXPECT_DOUBLE_EQ(back.closure.la_mm, 0.25);
  EXPECT_EQ(back.closure.segments, 41u);
  ASSERT_EQ(back.closure.timing.onset.size(), 3u);
  EXPECT_DOUBLE_EQ(back.closure.timing.onset.at("a").s, 0.006);
  EXPECT_EQ(back.closure.timing.onset.at("a").count, 12u);
  EXPECT_DOUBLE_EQ(back.closure.timing.release.at("*pause").s, 0.2);
  EXPECT_DOUBLE_EQ(back.closure.timing.closing_mm_per_s, 480.0);
  EXPECT_DOUBLE_EQ(back.closure.timing.opening_mm_per_s, 250.0);
  EXPECT_DOUBLE_EQ(back.closure.timing.margin_s, 0.004);
  // The most specific key measured: the symbol, its class, every bilabial.
  EXPECT_DOUBLE_EQ(ContactTiming::Lookup(back.closure.timing.onset, "a", "*vowel"), 0.006);
  EXPECT_DOUBLE_EQ(ContactTiming::Lookup(back.closure.timing.onset, "i", "*vowel"), 0.002);
  EXPECT_DOUBLE_EQ(ContactTiming::Lookup(back.closure.timing.onset, "R", "*consonant"), -0.004);
  ASSERT_TRUE(back.dominance.fitted);
  EXPECT_EQ(back.dominance.available, set.dominance.available);
  ASSERT_EQ(back.dominance.phonemes[0].size(), 2u);
  EXPECT_EQ(back.dominance.phonemes[0][1].phoneme, "p");
  EXPECT_TRUE(back.dominance.phonemes[0][1].resistant);
  EXPECT_DOUBLE_EQ(back.dominance.phonemes[0][1].resistance_logit, 2.5);
  EXPECT_TRUE(back.dominance.phonemes[1].empty());
  ASSERT_TRUE(back.window.fitted);
  EXPECT_EQ(back.window.features, set.window.features);
  EXPECT_FALSE(back.window.params[0].fitted);
  EXPECT_EQ(back.window.params[1].weights, set.window.params[1].weights);
  EXPECT_EQ(back.choice.mix.weight, set.choice.mix.weight);
  EXPECT_EQ(back.choice.mix.Describe(),
            "LA paper, PR window, ST 0.70 paper + 0.30 dominance, JA dominance");
  EXPECT_EQ(back.choice.auto_cv_rmse_percent, set.choice.auto_cv_rmse_percent);
  EXPECT_DOUBLE_EQ(back.choice.cv_rmse_percent[1][2], 6.1);
  EXPECT_TRUE(std::isnan(back.choice.cv_rmse_percent[0][0]));
}

TEST(ReferenceSet, AChoiceOfAMissingModelIsADataError) {
  ReferenceSet set = SetWithModels();
  set.window = WindowModelData();  // the choice still names the window model for PR
  const std::string error = ReadBackError(set);
  EXPECT_NE(error.find("/models"), std::string::npos) << error;
  EXPECT_NE(error.find("window"), std::string::npos) << error;
}

// Auto's weights must be a convex combination: a row that does not sum to 1 is refused by name.
TEST(ReferenceSet, AutoWeightsOffTheSimplexAreADataError) {
  ReferenceSet set = SetWithModels();
  set.choice.mix.weight[2] = {0.7, 0.7, 0.0};  // ST's sum 1.4
  const std::string error = ReadBackError(set);
  EXPECT_NE(error.find("weights"), std::string::npos) << error;
  EXPECT_NE(error.find("/models"), std::string::npos) << error;
}

// A format-3 set (auto's choice without weights, as labial wrote them before) reads with each
// parameter's chosen model at weight 1. The older file is made with h5py from a new one.
TEST(ReferenceSet, FormatThreeSetsGiveTheChosenModelWeightOne) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  WriteReferenceSet(dir / "m.h5", SetWithModels());
  std::string out;
  ASSERT_EQ(EditWithH5py(dir / "m.h5",
                         "del f['models/weights']; del f['models/auto_cv_rmse_percent']; "
                         "f.attrs['format_version']=3",
                         &out),
            0)
      << out;
  const ReferenceSet back = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(back.metadata.format_version, 3);
  EXPECT_TRUE(back.choice.decided);
  // The "choice" attribute names each parameter's main model: ST's 0.7 paper.
  EXPECT_EQ(back.choice.mix.Describe(), "LA paper, PR window, ST paper, JA dominance");
  // Auto was the chosen model: its held-out error (PR's window, 6.1 %; LA's not measured).
  EXPECT_DOUBLE_EQ(back.choice.auto_cv_rmse_percent[1], 6.1);
  EXPECT_TRUE(std::isnan(back.choice.auto_cv_rmse_percent[0]));
}

// A format-2 set (no /models, as labial wrote them before) reads with no other model and an
// undecided choice. The older file is made with h5py from a new one.
TEST(ReferenceSet, FormatTwoSetsHaveNoOtherModels) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  WriteReferenceSet(dir / "m.h5", SetWithModels());
  std::string out;
  ASSERT_EQ(EditWithH5py(dir / "m.h5", "del f['models']; f.attrs['format_version']=2", &out), 0)
      << out;
  const ReferenceSet back = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(back.metadata.format_version, 2);
  EXPECT_EQ(back.sigmoids.size(), 2u);
  EXPECT_FALSE(back.dominance.fitted);
  EXPECT_FALSE(back.window.fitted);
  EXPECT_FALSE(back.choice.decided);
  EXPECT_TRUE(std::isnan(back.closure.la_mm));
}

// The parameters' lags (format 7) round-trip and read with h5py; a format-7 set has no junction
// re-levelling (format 8); a format-6 set (no lag_s) reads with no lag; a lag outside [0, 1] s is
// a DataError that names the attribute.
TEST(ReferenceSet, LagsRoundTripAndOlderSetsHaveNone) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  ReferenceSet set = SampleSet();
  set.lag_s = {0.04, 0.085, 0.08, 0.065};
  set.synthesis.junction_relevel = {1.0, 0.0, 1.0, 0.5};
  WriteReferenceSet(dir / "m.h5", set);
  EXPECT_EQ(ReadReferenceSet(dir / "m.h5").lag_s, set.lag_s);
  std::string out;
  ASSERT_EQ(
      EditWithH5py(dir / "m.h5", "assert list(f.attrs['lag_s'])==[0.04,0.085,0.08,0.065]", &out), 0)
      << out;
  // A format-7 set has no re-levelling: synthesis's own (NaN).
  ASSERT_EQ(EditWithH5py(dir / "m.h5",
                         "assert list(f['synthesis'].attrs['junction_relevel'])==[1,0,1,0.5]\n"
                         "del f['synthesis'].attrs['junction_relevel']; "
                         "f.attrs['format_version']=7",
                         &out),
            0)
      << out;
  const ReferenceSet seven = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(seven.lag_s, set.lag_s);
  for (double r : seven.synthesis.junction_relevel) EXPECT_TRUE(std::isnan(r));
  ASSERT_EQ(EditWithH5py(dir / "m.h5", "f.attrs['lag_s']=[0.04,-0.01,0.0,0.0]", &out), 0) << out;
  try {
    ReadReferenceSet(dir / "m.h5");
    ADD_FAILURE() << "a negative lag was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("lag_s[1] = -0.01"), std::string::npos) << e.what();
  }
  ASSERT_EQ(EditWithH5py(dir / "m.h5", "del f.attrs['lag_s']; f.attrs['format_version']=6", &out),
            0)
      << out;
  const ReferenceSet old = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(old.metadata.format_version, 6);
  for (double lag : old.lag_s) EXPECT_EQ(lag, 0.0);
}

// The contact's margin (format 9): a set before it holds contacts at their medians (margin 0);
// a negative margin is a DataError naming the attribute.
TEST(ReferenceSet, ContactMarginOfOlderSetsIsZeroAndANegativeOneIsADataError) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  WriteReferenceSet(dir / "m.h5", SetWithModels());
  std::string out;
  ASSERT_EQ(EditWithH5py(dir / "m.h5", "f['models'].attrs['contact_margin_s']=-0.002", &out), 0)
      << out;
  try {
    ReadReferenceSet(dir / "m.h5");
    ADD_FAILURE() << "a negative margin was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("contact_margin_s is -0.002"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("/models"), std::string::npos) << e.what();
  }
  ASSERT_EQ(
      EditWithH5py(dir / "m.h5",
                   "del f['models'].attrs['contact_margin_s']; f.attrs['format_version']=8", &out),
      0)
      << out;
  const ReferenceSet eight = ReadReferenceSet(dir / "m.h5");
  EXPECT_EQ(eight.metadata.format_version, 8);
  EXPECT_EQ(eight.closure.timing.margin_s, 0.0);
  EXPECT_DOUBLE_EQ(eight.closure.timing.opening_mm_per_s, 250.0);
}

TEST(ReferenceSet, ModelsReadableWithH5py) {
  if (!HaveH5py()) GTEST_SKIP() << "h5py (python3-h5py) is not installed";
  testing::TempDir dir;
  const fs::path path = dir / "speaker.h5";
  WriteReferenceSet(path, SetWithModels());
  const std::string script =
      "import h5py,sys\n"
      "f=h5py.File(sys.argv[1],'r')\n"
      "assert f.attrs['format_version']==9\n"
      "m=f['models']\n"
      "assert m.attrs['choice']=='paper window paper dominance', m.attrs['choice']\n"
      "assert m['weights'].shape==(4,3) and list(m['weights'][2])==[0.7,0.3,0.0]\n"
      "assert list(m['auto_cv_rmse_percent'][...])==[5.0,6.0,5.5,4.5]\n"
      "assert m['cv_rmse_percent'].shape==(4,3)\n"
      "assert abs(m['cv_rmse_percent'][1,2]-6.1)<1e-12\n"
      "assert abs(m.attrs['closure_la_mm']-0.25)<1e-12\n"
      "o=m['contact_onset_s']\n"
      "assert list(o.attrs['keys'])==['*','*vowel','a'], list(o.attrs['keys'])\n"
      "assert list(o[...])==[-0.004,0.002,0.006] and "
      "list(m['contact_onset_count'][...])==[41,30,12]\n"
      "assert list(m['contact_release_s'].attrs['keys'])==['*','*pause']\n"
      "assert m.attrs['contact_closing_mm_per_s']==480.0\n"
      "assert m.attrs['contact_margin_s']==0.004\n"
      "d=m['dominance/LA']\n"
      "assert list(d['phoneme'].asstr()[...])==['_','p']\n"
      "assert list(d['resistant'][...])==[0,1]\n"
      "w=m['window']\n"
      "assert list(w.attrs['features'])==['pause','vowel']\n"
      "assert w['PR/weights'].shape==(7,1) and w['PR'].attrs['context_steps']==1\n"
      "assert w['LA'].attrs['fitted']==0 and 'weights' not in w['LA']\n"
      "print('ok')\n";
  const fs::path py = dir / "check.py";
  std::ofstream(py) << script;
  std::string out;
  EXPECT_EQ(testing::RunCommand("/usr/bin/python3 " + py.string() + " " + path.string(), &out), 0)
      << out;
  EXPECT_NE(out.find("ok"), std::string::npos) << out;
}

}  // namespace
}  // namespace labial
