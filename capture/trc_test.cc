#include "capture/trc.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseTrc(text, "x.trc");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(ReadTrc, GaitReads) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/trc/Gait.trc");
  const TrcFile t = ReadTrc(testing::SharedDataDir() / "mocap/trc/Gait.trc");
  EXPECT_EQ(t.tracks.num_frames(), 487u);
  // NumMarkers is 66, line 4 names 33, the rows hold values for more: all are kept, with warnings.
  EXPECT_GE(t.tracks.num_markers(), 66u);
  EXPECT_EQ(t.tracks.names[0], "R.Shoulder");
  EXPECT_EQ(t.tracks.names[33], "M034");
  EXPECT_FALSE(t.warnings.empty());
  EXPECT_DOUBLE_EQ(t.tracks.rate_hz, 100.0);
  EXPECT_EQ(t.units, "mm");
  EXPECT_EQ(t.first_frame, 1);
  // Frame 1 is empty in the file: all gaps; the middle of the trial has real points.
  EXPECT_TRUE(std::isnan(t.tracks.positions(0, 0)));
  const double valid =
      static_cast<double>((t.tracks.positions.array() == t.tracks.positions.array()).count());
  EXPECT_GT(valid, 0.2 * static_cast<double>(t.tracks.positions.size()));
  // Line 200 of the file (data row 194) has all 33 named markers.
  EXPECT_TRUE(t.tracks.positions.row(193).head(99).allFinite());
}

TEST(ReadTrc, EmptyFileIsAClearError) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/trc/Empty.trc");
  try {
    ReadTrc(testing::SharedDataDir() / "mocap/trc/Empty.trc");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("Empty.trc: empty file"), std::string::npos) << e.what();
  }
}

TEST(ParseTrc, BadInputNamesTheLine) {
  const std::string header =
      "PathFileType\t4\t(X/Y/Z)\tx.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames\n"
      "100\t100\t1\t1\tm\t100\t1\t1\n"
      "Frame#\tTime\tA\t\t\n"
      "\t\tX1\tY1\tZ1\n\n";
  const TrcFile ok = ParseTrc(header + "1\t0.0\t1\t2\t3\n", "x.trc");
  EXPECT_DOUBLE_EQ(ok.tracks.positions(0, 2), 3000.0);  // m -> mm
  EXPECT_NE(ErrorOf(header + "1\t0.0\t1\tx\t3\n").find("x.trc: line 7: column 4 is 'x'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(header + "1\t0.0\t1\t2\t3\n2\t\t1\n").find("line 8"), std::string::npos);
  EXPECT_NE(ErrorOf("hello\n").find("line 1"), std::string::npos);
  EXPECT_NE(ErrorOf("PathFileType\t4\n").find("header"), std::string::npos);
}

TEST(WriteTrc, RoundTripsThroughOurReader) {
  testing::TempDir dir;
  MarkerTracks t;
  t.rate_hz = 120;
  t.start_s = 0.5;
  t.names = {"UL", "LL", "L C"};
  t.positions.resize(4, 9);
  for (Eigen::Index i = 0; i < t.positions.size(); ++i) t.positions.data()[i] = 0.125 * i - 3;
  t.positions.block<1, 3>(2, 3).setConstant(kGap);
  WriteTrc(dir / "t.trc", t);
  const TrcFile r = ReadTrc(dir / "t.trc");
  EXPECT_EQ(r.tracks.names, t.names);
  EXPECT_DOUBLE_EQ(r.tracks.rate_hz, 120);
  EXPECT_NEAR(r.tracks.start_s, 0.5, 1e-9);
  ASSERT_EQ(r.tracks.num_frames(), 4u);
  for (Eigen::Index i = 0; i < t.positions.size(); ++i) {
    const double a = t.positions.data()[i], b = r.tracks.positions.data()[i];
    EXPECT_EQ(std::isnan(a), std::isnan(b));
    if (!std::isnan(a)) {
      EXPECT_NEAR(a, b, 1e-6);
    }
  }
}

}  // namespace
}  // namespace labial::capture
