// End-to-end tests of `labial calibrate`, `labial import tdf|c3d|trc` and `labial export`.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "capture/c3d.h"
#include "capture/calibration.h"
#include "capture/trc.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

std::string Labial() { return testing::LabialProgram().string(); }

TEST(CalibrateCommand, CalibratesOpenCvSampleImages) {
  LABIAL_REQUIRE_PROGRAM();
  const std::filesystem::path data = "/usr/share/doc/opencv-doc/examples/data";
  if (!std::filesystem::exists(data / "left01.jpg")) GTEST_SKIP() << "opencv-doc absent";
  testing::TempDir dir;
  std::string out;
  const int code =
      testing::RunCommand(Labial() + " calibrate --left '" + (data / "left[01][0-9].jpg").string() +
                              "' --right '" + (data / "right[01][0-9].jpg").string() +
                              "' --board 9x6 --square 25 --out " + (dir / "calib.yml").string(),
                          &out);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("RMS reprojection error"), std::string::npos) << out;
  EXPECT_NE(out.find("Views: 13 of 13 used"), std::string::npos) << out;
  const StereoCalibration c = ReadStereoCalibration(dir / "calib.yml");
  EXPECT_LE(c.rms_px, 0.634);
  EXPECT_LE(c.epipolar_error_px, 0.445);
  EXPECT_DOUBLE_EQ(c.square_mm, 25);
  EXPECT_GT(c.T.norm(), 50);  // about 3.3 squares of 25 mm
}

TEST(CalibrateCommand, BadUsageExitsWithTwo) {
  LABIAL_REQUIRE_PROGRAM();
  std::string out;
  EXPECT_EQ(testing::RunCommand(Labial() + " calibrate --left 'a*' --right 'b*' --board 9by6 "
                                           "--square 1 --out /tmp/x.yml",
                                &out),
            2)
      << out;
  EXPECT_EQ(testing::RunCommand(Labial() + " calibrate --left '/nonexistent/a*' --right "
                                           "'/nonexistent/b*' --square 1 --out /tmp/x.yml",
                                &out),
            1)
      << out;
}

TEST(ImportExportCommands, C3dToTrackFileToTrcAndC3d) {
  LABIAL_REQUIRE_PROGRAM();
  LABIAL_REQUIRE_SHARED_DATA("mocap/c3d/c3d.org/sample01/Eb015pr.c3d");
  testing::TempDir dir;
  const std::string c3d =
      (testing::SharedDataDir() / "mocap/c3d/c3d.org/sample01/Eb015pr.c3d").string();
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " import c3d " + c3d + " --out " +
                                    (dir / "t.h5").string() + " --item walk",
                                &out),
            0)
      << out;
  TrackFileReader reader(dir / "t.h5");
  ASSERT_TRUE(reader.HasMarkers("walk"));
  const MarkerTracks imported = reader.ReadMarkers("walk");
  const C3dFile original = ReadC3d(c3d);
  EXPECT_EQ(imported.names, original.tracks.names);
  ASSERT_EQ(imported.num_frames(), original.tracks.num_frames());

  ASSERT_EQ(testing::RunCommand(Labial() + " export trc " + (dir / "t.h5").string() + " --out " +
                                    (dir / "t.trc").string(),
                                &out),
            0)
      << out;
  ASSERT_EQ(testing::RunCommand(Labial() + " export c3d " + (dir / "t.h5").string() + " --out " +
                                    (dir / "t.c3d").string() + " --item walk",
                                &out),
            0)
      << out;
  const TrcFile trc = ReadTrc(dir / "t.trc");
  const C3dFile back = ReadC3d(dir / "t.c3d");
  EXPECT_EQ(trc.tracks.names, original.tracks.names);
  EXPECT_EQ(back.tracks.names, original.tracks.names);
  double worst = 0;
  for (Eigen::Index i = 0; i < original.tracks.positions.size(); ++i) {
    const double a = original.tracks.positions.data()[i];
    const double b = back.tracks.positions.data()[i], t = trc.tracks.positions.data()[i];
    ASSERT_EQ(std::isnan(a), std::isnan(b));
    ASSERT_EQ(std::isnan(a), std::isnan(t));
    if (!std::isnan(a)) worst = std::max({worst, std::abs(a - b), std::abs(a - t)});
  }
  EXPECT_LT(worst, 1e-3);
}

TEST(ImportExportCommands, TdfAndTrcImportAndClearErrors) {
  LABIAL_REQUIRE_PROGRAM();
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  testing::TempDir dir;
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " import tdf " +
                                    (testing::SharedDataDir() / "mocap/tdf/gait9.tdf").string() +
                                    " --out " + (dir / "g.h5").string(),
                                &out),
            0)
      << out;
  EXPECT_NE(out.find("30 markers"), std::string::npos) << out;
  EXPECT_TRUE(TrackFileReader(dir / "g.h5").HasMarkers("gait9"));
  ASSERT_EQ(testing::RunCommand(Labial() + " import trc " +
                                    (testing::SharedDataDir() / "mocap/trc/Gait.trc").string() +
                                    " --out " + (dir / "t.h5").string(),
                                &out),
            0)
      << out;
  EXPECT_EQ(testing::RunCommand(Labial() + " import tdf " +
                                    (testing::SharedDataDir() / "mocap/tdf/false.tdf").string() +
                                    " --out " + (dir / "f.h5").string(),
                                &out),
            1);
  EXPECT_NE(out.find("not a BTS TDF file"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "f.h5"));
}

}  // namespace
}  // namespace labial::capture
