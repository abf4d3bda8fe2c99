// The simulator's ground truth: LA, PR, ST, JA extracted from its true head-frame markers with the
// manifest's marker map match the simulator's own parameters to under 0.1 mm RMS.
#include <cmath>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "params/item_params.h"
#include "params/labial_params.h"
#include "simulator/simulate.h"

namespace labial {
namespace {

// A tiny simulated corpus (tracks only) in dir/corpus, and its manifest.
Manifest SimulateTinyCorpus(const testing::TempDir& dir, std::uint64_t seed) {
  sim::SimulateOptions o;
  o.preset = "tiny";
  o.speaker_file = DataFile("speakers/spk_lookahead.yaml");
  o.seed = seed;
  o.out_dir = dir / "corpus";
  o.render = false;
  sim::Simulate(o, nullptr);
  return LoadManifest(dir / "corpus" / "manifest.yaml");
}

TEST(SimulatorTruth, ExtractedParamsMatchTheSimulatorsOwnToATenthOfAMillimetre) {
  testing::TempDir dir;
  const Manifest manifest = SimulateTinyCorpus(dir, 7);
  ASSERT_FALSE(manifest.items.empty());
  const ParamDefinitions defs = DefinitionsFromManifest(manifest.markers);
  ParamOptions popt;
  popt.reference_positions = manifest.markers.template_markers;
  double worst = 0.0;
  for (const ManifestItem& item : manifest.items) {
    TrackFileReader truth(dir / "corpus" / "truth" / (item.id + ".h5"));
    const ExtraTrack head = truth.ReadExtra(item.id, "markers_head");
    MarkerTracks markers;
    markers.rate_hz = head.rate_hz;
    markers.frame = MarkerFrame::kHead;
    markers.positions = head.values;
    for (std::size_t c = 0; c < head.columns.size(); c += 3) {
      markers.names.push_back(head.columns[c].substr(0, head.columns[c].size() - 2));  // "UL.x"
    }
    const ParamTracks ours = ComputeParams(markers, defs, popt);
    const ParamTracks expected = truth.ReadParams(item.id);
    ASSERT_EQ(ours.num_frames(), expected.num_frames());
    for (int p = 0; p < kNumLabialParams; ++p) {
      ASSERT_TRUE(ours.available[p]);
      const Eigen::ArrayXd d = (ours.values.col(p) - expected.values.col(p)).array();
      const double rms = std::sqrt(d.square().mean());
      EXPECT_LT(rms, 0.1) << item.id << " " << LabialParamName(static_cast<LabialParam>(p));
      worst = std::max(worst, rms);
    }
  }
  std::printf("simulator truth: %zu items, worst RMS %.2g mm\n", manifest.items.size(), worst);
}

// The ingest path users take: the manifest's tracks are the WORLD-frame markers, with head motion;
// LoadItemParams brings them into the head frame on the rigid markers before the marker map.
TEST(SimulatorTruth, WorldFrameTracksGiveTheSimulatorsParamsThroughLoadItemParams) {
  testing::TempDir dir;
  const Manifest manifest = SimulateTinyCorpus(dir, 11);
  ItemParamsOptions options;
  options.smooth = false;
  double worst = 0.0;
  for (const ManifestItem& item : manifest.items) {
    const ItemParams ours = LoadItemParams(manifest, item, options);
    ASSERT_EQ(ours.markers.frame, MarkerFrame::kHead) << item.id;
    const ParamTracks expected =
        TrackFileReader(dir / "corpus" / "truth" / (item.id + ".h5")).ReadParams(item.id);
    ASSERT_EQ(ours.raw.num_frames(), expected.num_frames());
    for (int p = 0; p < kNumLabialParams; ++p) {
      const Eigen::ArrayXd d = (ours.raw.values.col(p) - expected.values.col(p)).array();
      const double rms = std::sqrt(d.square().mean());
      EXPECT_LT(rms, 0.1) << item.id << " " << LabialParamName(static_cast<LabialParam>(p));
      worst = std::max(worst, rms);
    }
  }
  std::printf("world-frame tracks: %zu items, worst RMS %.2g mm\n", manifest.items.size(), worst);
}

}  // namespace
}  // namespace labial
