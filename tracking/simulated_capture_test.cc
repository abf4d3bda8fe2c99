// `labial capture` on a rendered simulated corpus, scored against the simulator's ground truth
// (tracking/simulated_capture_eval.h): 3D marker error, identity swaps, marker-frames recovered,
// and LA PR ST JA from the captured markers (params/captured_params_eval.h: a test-only link to
// the stage above). The corpus is the `tiny` preset's first item (the
// isolated vowel /a/, ~1 s at 120 Hz, 2 x ~130 images, 15 chessboard pairs) so that the test
// takes seconds; bench/tracking/simulated_capture_bench gives the same figures for `demo`.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "params/captured_params_eval.h"
#include "simulator/simulate.h"
#include "tracking/capture_pipeline.h"
#include "tracking/simulated_capture_eval.h"

namespace labial {
namespace {

// The simulator's corpus design with one more preset, "one": tiny's isolated vowel /a/ only.
struct OneItemCorpus {
  ::labial::testing::TempDir dir;
  std::filesystem::path corpus;
  Manifest manifest;
  OneItemCorpus() {
    const std::filesystem::path design = dir / "logatoms.yaml";
    std::filesystem::copy_file(DataFile("corpus/fr_logatoms.yaml"), design);
    std::ofstream(design, std::ios::app)
        << "  one:\n    vowels: [a]\n    cv_consonants: []\n    vcv_consonants: []\n"
           "    vcv_pairs: same\n    vccv: []\n    train_sentences: 0\n    test_sentences: 0\n";
    sim::SimulateOptions options;
    options.preset = "one";
    options.logatoms_file = design;
    options.speaker_file = DataFile("speakers/spk_lookahead.yaml");
    options.seed = 1;
    corpus = dir / "corpus";
    options.out_dir = corpus;
    sim::Simulate(options, nullptr);
    manifest = LoadManifest(corpus / "manifest.yaml");
  }
};

const OneItemCorpus& Corpus() {
  static const OneItemCorpus corpus;  // removed at exit
  return corpus;
}

CaptureRunOptions OptionsFor(const Manifest& manifest) {
  CaptureRunOptions options;
  options.force = true;
  options.capture.detection = DetectionOptionsFromManifest(manifest.detection);
  options.capture.recording.rate_hz = manifest.rate_hz;
  return options;
}

TEST(SimulatedCapture, RecoversTheTruthFromRenderedImages) {
  const OneItemCorpus& c = Corpus();
  ASSERT_EQ(c.manifest.items.size(), 1u);
  const std::filesystem::path out = c.dir / "capture";
  const CaptureRunSummary run = RunCapture(c.manifest, out, OptionsFor(c.manifest), nullptr);
  std::printf("%s", run.FullReport().c_str());
  ASSERT_EQ(run.failed, 0);
  ASSERT_EQ(run.processed, 1);
  EXPECT_TRUE(std::filesystem::exists(out / "calibration.yml"));
  ::labial::testing::SimulatedCaptureScore score;
  const std::string id = c.manifest.items[0].id;
  ::labial::testing::ScoreCapturedItem(id, out / (id + ".h5"), c.corpus / "truth" / (id + ".h5"),
                                       &score);
  ::labial::testing::CapturedParamsScore params;
  ::labial::testing::ScoreCapturedParams(c.manifest, id, out / (id + ".h5"),
                                         c.corpus / "truth" / (id + ".h5"), &params);
  std::printf(
      "simulated capture (%s): 3D error median %.3f mm, p95 %.3f mm (head frame: %.3f, %.3f); "
      "recovered %.2f %%; swaps "
      "%ld marker-frames in %d events; params RMSE LA %.3f PR %.3f ST %.3f JA %.3f mm\n",
      id.c_str(), score.Percentile(0.5), score.Percentile(0.95), score.HeadPercentile(0.5),
      score.HeadPercentile(0.95), 100.0 * score.Recovered(), score.swapped_marker_frames,
      score.swap_events, params.ParamRmse(0), params.ParamRmse(1), params.ParamRmse(2),
      params.ParamRmse(3));
  // World frame = the calibrated left camera's: its pose from 15 chessboard renders is off the
  // true camera's by a near-constant ~1.3 mm at the face (measured: median 1.35, p95 1.46 mm);
  // in the head frame, which that pose does not affect: median 0.05, p95 0.18 mm.
  EXPECT_LT(score.Percentile(0.5), 2.0);
  EXPECT_LT(score.Percentile(0.95), 2.5);
  EXPECT_LT(score.HeadPercentile(0.5), 0.2);
  EXPECT_LT(score.HeadPercentile(0.95), 0.5);
  EXPECT_EQ(score.swapped_marker_frames, 0);
  EXPECT_GT(score.Recovered(), 0.9);
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_LT(params.ParamRmse(p), 0.2) << LabialParamName(static_cast<LabialParam>(p));
  }
  // Resumable: a second run finds the output up to date.
  CaptureRunOptions again = OptionsFor(c.manifest);
  again.force = false;
  const CaptureRunSummary second = RunCapture(c.manifest, out, again, nullptr);
  EXPECT_EQ(second.skipped, 1);
  EXPECT_EQ(second.processed, 0);
}

TEST(SimulatedCapture, CaptureCommandEndToEnd) {
  if (!std::filesystem::exists(::labial::testing::LabialProgram())) {
    GTEST_SKIP() << "labial program not built: " << ::labial::testing::LabialProgram();
  }
  const OneItemCorpus& c = Corpus();
  const std::filesystem::path out = c.dir / "cli";
  std::string output;
  const int code = ::labial::testing::RunCommand(
      ::labial::testing::LabialProgram().string() + " capture " +
          (c.corpus / "manifest.yaml").string() + " --out " + out.string() + " --threads 1",
      &output);
  ASSERT_EQ(code, 0) << output;
  const std::string id = c.manifest.items[0].id;
  EXPECT_NE(output.find(id + ": "), std::string::npos) << output;
  EXPECT_NE(output.find("1 items captured, 0 up to date, 0 failed"), std::string::npos) << output;
  ASSERT_TRUE(std::filesystem::exists(out / (id + ".h5")));
  const TrackFileReader reader(out / (id + ".h5"));
  EXPECT_TRUE(reader.HasMarkers(id));
  EXPECT_FALSE(reader.RootAttribute("capture_fingerprint").empty());
  EXPECT_EQ(reader.ReadMarkers(id).num_markers(), c.manifest.markers.template_markers.size());
  // Again: resumed, nothing recomputed.
  ASSERT_EQ(::labial::testing::RunCommand(::labial::testing::LabialProgram().string() +
                                              " capture " + (c.corpus / "manifest.yaml").string() +
                                              " --out " + out.string() + " --threads 1",
                                          &output),
            0)
      << output;
  EXPECT_NE(output.find("0 items captured, 1 up to date, 0 failed"), std::string::npos) << output;
}

}  // namespace
}  // namespace labial
