#include "capture/c3d.h"

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

std::filesystem::path C3dOrg(const std::string& relative) {
  return testing::SharedDataDir() / "mocap/c3d/c3d.org" / relative;
}

// Largest absolute difference over points valid in both; counts the gap pattern mismatches.
double MaxDifference(const MarkerTracks& a, const MarkerTracks& b, int* gap_mismatches) {
  double worst = 0;
  *gap_mismatches = 0;
  for (Eigen::Index f = 0; f < a.positions.rows(); ++f) {
    for (Eigen::Index c = 0; c < a.positions.cols(); ++c) {
      const double x = a.positions(f, c), y = b.positions(f, c);
      if (std::isnan(x) != std::isnan(y)) {
        ++*gap_mismatches;
      } else if (!std::isnan(x)) {
        worst = std::max(worst, std::abs(x - y));
      }
    }
  }
  return worst;
}

TEST(C3dWriteOptions, DefaultsAreValid) { EXPECT_TRUE(C3dWriteOptions().Check()); }

// The must-show: the six processor/storage variants of sample02 give the same points, to the
// storage precision (integer storage: one scale step).
TEST(ReadC3d, Sample02AllProcessorFormatsAgree) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/c3d/c3d.org/sample02/pc_real.c3d");
  const C3dFile reference = ReadC3d(C3dOrg("sample02/pc_real.c3d"));
  ASSERT_GT(reference.tracks.num_frames(), 0u);
  ASSERT_GT(reference.tracks.num_markers(), 0u);
  EXPECT_TRUE(reference.float_storage);
  EXPECT_EQ(reference.processor, C3dProcessor::kIntel);
  struct Variant {
    const char* file;
    C3dProcessor processor;
    bool float_storage;
  };
  for (const Variant& v : {Variant{"sample02/Dec_real.c3d", C3dProcessor::kDec, true},
                           Variant{"sample02/sgi_real.c3d", C3dProcessor::kMips, true},
                           Variant{"sample02/pc_int.c3d", C3dProcessor::kIntel, false},
                           Variant{"sample02/DEC_INT.C3D", C3dProcessor::kDec, false},
                           Variant{"sample02/sgi_int.c3d", C3dProcessor::kMips, false}}) {
    SCOPED_TRACE(v.file);
    const C3dFile c = ReadC3d(C3dOrg(v.file));
    EXPECT_EQ(c.processor, v.processor);
    for (const std::string& w : c.warnings) std::printf("  warning: %s\n", w.c_str());
    EXPECT_EQ(c.float_storage, v.float_storage);
    ASSERT_EQ(c.tracks.num_frames(), reference.tracks.num_frames());
    ASSERT_EQ(c.tracks.names, reference.tracks.names);
    EXPECT_DOUBLE_EQ(c.tracks.rate_hz, reference.tracks.rate_hz);
    int gaps = 0;
    const double diff = MaxDifference(c.tracks, reference.tracks, &gaps);
    EXPECT_EQ(gaps, 0);
    // Real files agree to float precision; integer files to one quantisation step (the
    // integer files were rounded, not truncated, from the same data: up to one step apart).
    const double tolerance = v.float_storage ? 1e-3 : std::abs(c.scale) + 1e-3;
    EXPECT_LE(diff, tolerance) << "scale " << c.scale;
    std::printf("%s: max |diff| vs pc_real %.6g mm (scale %g)\n", v.file, diff, c.scale);
  }
}

TEST(ReadC3d, Sample01IntegerAndRealAgree) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/c3d/c3d.org/sample01/Eb015pi.c3d");
  const C3dFile pi = ReadC3d(C3dOrg("sample01/Eb015pi.c3d"));
  const C3dFile pr = ReadC3d(C3dOrg("sample01/Eb015pr.c3d"));
  EXPECT_FALSE(pi.float_storage);
  EXPECT_TRUE(pr.float_storage);
  ASSERT_EQ(pi.tracks.num_frames(), pr.tracks.num_frames());
  ASSERT_EQ(pi.tracks.names, pr.tracks.names);
  ASSERT_GT(pi.tracks.num_frames(), 0u);
  int gaps = 0;
  const double diff = MaxDifference(pi.tracks, pr.tracks, &gaps);
  EXPECT_EQ(gaps, 0);
  EXPECT_LE(diff, std::abs(pi.scale) + 1e-3);
  std::printf("sample01 pi vs pr: max |diff| %.6g mm (scale %g), %zu frames, %zu markers\n", diff,
              pi.scale, pi.tracks.num_frames(), pi.tracks.num_markers());
}

TEST(ReadC3d, GolfswingReads) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/c3d/c3d.org/sample13/golfswing.c3d");
  const C3dFile c = ReadC3d(C3dOrg("sample13/golfswing.c3d"));
  EXPECT_GT(c.tracks.num_frames(), 100u);
  EXPECT_GT(c.tracks.num_markers(), 10u);
  EXPECT_GT(c.tracks.rate_hz, 0);
  // Most of the points are real measurements.
  const double valid =
      static_cast<double>((c.tracks.positions.array() == c.tracks.positions.array()).count());
  EXPECT_GT(valid / static_cast<double>(c.tracks.positions.size()), 0.5);
}

// sample18: a group record with a bad offset. The documented recovery: the parameters before the
// damage are kept, a warning names the byte, the points are read.
TEST(ReadC3d, BadParameterSectionIsRecoveredWithWarning) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/c3d/c3d.org/sample18/bad_parameter_section.c3d");
  const C3dFile c = ReadC3d(C3dOrg("sample18/bad_parameter_section.c3d"));
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings[0].find("parameter section damaged at byte"), std::string::npos)
      << c.warnings[0];
  EXPECT_GT(c.tracks.num_frames(), 0u);
  EXPECT_GT(c.tracks.num_markers(), 0u);
  // The POINT group came before the damage: real labels, not generated ones.
  EXPECT_NE(c.tracks.names[0], "M001");
  EXPECT_EQ(c.parameters.count("POINT:LABELS"), 1u);
  std::printf("sample18: %zu frames, %zu markers, first label %s; %s\n", c.tracks.num_frames(),
              c.tracks.num_markers(), c.tracks.names[0].c_str(), c.warnings[0].c_str());
}

TEST(ParseC3d, EmptyAndForeignFilesAreClearErrors) {
  try {
    ParseC3d("", "x.c3d");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("x.c3d: byte 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseC3d(std::string(600, 'a'), "x.c3d"), DataError);
  EXPECT_THROW(ParseC3d(std::string(10, '\0'), "x.c3d"), DataError);
}

MarkerTracks TestTracks(std::size_t frames, std::size_t markers) {
  MarkerTracks t;
  t.rate_hz = 120;
  t.start_s = 0;
  std::mt19937 rng(59);
  std::uniform_real_distribution<double> u(-500, 500);
  for (std::size_t m = 0; m < markers; ++m) t.names.push_back("M" + std::to_string(m));
  t.positions.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(3 * markers));
  for (Eigen::Index i = 0; i < t.positions.size(); ++i) t.positions.data()[i] = u(rng);
  t.positions.block(3, 0, 2, 3).setConstant(kGap);  // a gap of marker 0
  return t;
}

TEST(WriteC3d, RoundTripsThroughOurReader) {
  testing::TempDir dir;
  MarkerTracks t = TestTracks(50, 7);
  t.names[2] = "UL";
  t.start_s = 10.0 / 120.0;
  WriteC3d(dir / "t.c3d", t);
  const C3dFile c = ReadC3d(dir / "t.c3d");
  EXPECT_TRUE(c.warnings.empty()) << c.warnings[0];
  EXPECT_EQ(c.tracks.names, t.names);
  EXPECT_DOUBLE_EQ(c.tracks.rate_hz, 120);
  EXPECT_NEAR(c.tracks.start_s, t.start_s, 1e-12);
  EXPECT_EQ(c.first_frame, 11);
  int gaps = 0;
  EXPECT_LE(MaxDifference(c.tracks, t, &gaps), 1e-4);  // float precision at 500 mm
  EXPECT_EQ(gaps, 0);
  EXPECT_TRUE(std::isnan(c.tracks.positions(3, 0)));
  EXPECT_EQ(c.parameters.at("POINT:UNITS")[0], "mm");
}

TEST(WriteC3d, ManyFramesUseTrialFields) {
  testing::TempDir dir;
  const MarkerTracks t = TestTracks(70000, 1);
  WriteC3d(dir / "long.c3d", t);
  const C3dFile c = ReadC3d(dir / "long.c3d");
  EXPECT_EQ(c.tracks.num_frames(), 70000u);
  int gaps = 0;
  EXPECT_LE(MaxDifference(c.tracks, t, &gaps), 1e-4);
  EXPECT_EQ(gaps, 0);
}

TEST(WriteC3d, ManyMarkersUseLabels2) {
  testing::TempDir dir;
  const MarkerTracks t = TestTracks(6, 300);
  WriteC3d(dir / "wide.c3d", t);
  const C3dFile c = ReadC3d(dir / "wide.c3d");
  EXPECT_EQ(c.tracks.names, t.names);
  EXPECT_EQ(c.parameters.count("POINT:LABELS2"), 1u);
  int gaps = 0;
  EXPECT_LE(MaxDifference(c.tracks, t, &gaps), 1e-4);
  EXPECT_EQ(gaps, 0);
}

TEST(WriteC3d, RejectsTooLongNames) {
  testing::TempDir dir;
  MarkerTracks t = TestTracks(6, 1);
  t.names[0] = std::string(40, 'x');
  EXPECT_THROW(WriteC3d(dir / "t.c3d", t), DataError);
  EXPECT_FALSE(std::filesystem::exists(dir / "t.c3d"));
}

// Every truncation of a valid file is either read or refused with a DataError; never a crash.
TEST(ParseC3d, TruncationsNeverCrash) {
  testing::TempDir dir;
  WriteC3d(dir / "t.c3d", TestTracks(5, 3));
  const std::string bytes = ReadFile(dir / "t.c3d");
  for (std::size_t n = 0; n < bytes.size(); n += 7) {
    try {
      ParseC3d(bytes.substr(0, n), "t.c3d");
    } catch (const DataError&) {
    }
  }
}

}  // namespace
}  // namespace labial::capture
