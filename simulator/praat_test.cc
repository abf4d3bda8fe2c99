// The simulator's TextGrids as Praat reads them: every interval of every simulated item, to 1e-9 s,
// and each annotation covers its item's recording (ground-truth frames at the rig's rate).
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/annotation/annotation.h"
#include "core/data_dir.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "simulator/simulate.h"

namespace labial::sim {
namespace {

TEST(SimulatedTextGrids, PraatReadsTheSameIntervalsAndTheyCoverTheRecording) {
  if (std::system("command -v praat > /dev/null 2>&1") != 0) GTEST_SKIP() << "praat is absent";
  testing::TempDir dir;
  SimulateOptions o;
  o.preset = "tiny";
  o.speaker_file = DataFile("speakers/spk_timelocked.yaml");
  o.seed = 4;
  o.out_dir = dir / "corpus";
  o.render = false;
  Simulate(o, nullptr);
  const auto script = testing::SourceDir() / "core/annotation/testdata/dump_textgrid.praat";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(o.out_dir / "ann")) {
    const std::filesystem::path path = entry.path();
    SCOPED_TRACE(path.string());
    const Annotation ours = ReadAnnotation(path);
    std::string output;
    ASSERT_EQ(testing::RunCommand("praat --run '" + script.string() + "' '" + path.string() + "'",
                                  &output),
              0)
        << output;
    std::istringstream lines(output);
    std::string line;
    std::getline(lines, line);
    EXPECT_EQ(line, "tiers\t" + std::to_string(ours.tiers.size()));
    for (const Tier& tier : ours.tiers) {
      std::getline(lines, line);
      EXPECT_EQ(line, "tier\t" + tier.name + "\t" + std::to_string(tier.intervals.size()));
      for (const Interval& interval : tier.intervals) {
        ASSERT_TRUE(std::getline(lines, line)) << "Praat printed fewer intervals";
        std::istringstream fields(line);
        std::string t0, t1, label;
        std::getline(fields, t0, '\t');
        std::getline(fields, t1, '\t');
        std::getline(fields, label);
        EXPECT_NEAR(std::stod(t0), interval.start_s, 1e-9) << line;
        EXPECT_NEAR(std::stod(t1), interval.end_s, 1e-9) << line;
        EXPECT_EQ(label, interval.label) << line;
      }
    }
    // The annotation spans the item's recording: its frames end within one frame of xmax.
    const std::string id = path.stem().string();
    const TrackFileReader truth(o.out_dir / "truth" / (id + ".h5"));
    const MarkerTracks m = truth.ReadMarkers(id);
    EXPECT_NEAR(ours.xmin, m.start_s, 1.0 / m.rate_hz);
    EXPECT_NEAR(ours.xmax, m.start_s + m.num_frames() / m.rate_hz, 1.0 / m.rate_hz);
    ++files;
  }
  EXPECT_EQ(files, 8);  // the tiny preset's items
}

}  // namespace
}  // namespace labial::sim
