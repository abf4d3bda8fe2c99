// Corpora recorded in the motion-capture formats the manifest accepts go through the main job as
// they are: the project's own example manifest (TRC tracks) runs to the end, and a corpus whose
// items are a mixture of .h5, TRC and C3D (written by `labial export` from the simulator's tracks)
// gives the same parameters, reference set and evaluation as the same corpus in .h5 alone.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "tests/end_to_end.h"

namespace labial::e2e {
namespace {

using ::testing::HasSubstr;

// The largest difference between the parameters of every item of two params.h5 files.
double MaxParamsDifference(const fs::path& a, const fs::path& b) {
  const TrackFileReader ra(a), rb(b);
  EXPECT_EQ(ra.ItemIds(), rb.ItemIds());
  double worst = 0.0;
  for (const std::string& id : ra.ItemIds()) {
    const ParamTracks pa = ra.ReadParams(id), pb = rb.ReadParams(id);
    EXPECT_EQ(pa.num_frames(), pb.num_frames()) << id;
    for (int k = 0; k < kNumLabialParams; ++k) EXPECT_EQ(pa.available[k], pb.available[k]) << id;
    if (pa.num_frames() != pb.num_frames()) return INFINITY;
    for (Eigen::Index k = 0; k < pa.values.size(); ++k) {
      const double x = pa.values.data()[k], y = pb.values.data()[k];
      EXPECT_EQ(std::isfinite(x), std::isfinite(y)) << id << " value " << k;
      if (std::isfinite(x) && std::isfinite(y)) worst = std::max(worst, std::abs(x - y));
    }
  }
  return worst;
}

nlohmann::json Json(const fs::path& file) { return nlohmann::json::parse(ReadFile(file)); }

TEST(CorpusFormats, ExampleManifestRunsToTheEnd) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  const fs::path example = testing::SourceDir() / "corpus_manifest/example.yaml";
  const Result r = Labial("run " + Quote(example) + " --out " + Quote(dir / "run"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("items: 4 ingested, 0 reused, 0 failed"));
  EXPECT_THAT(r.output, HasSubstr("evaluation (test split): RMSE"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("labial import")));
  EXPECT_TRUE(fs::exists(dir / "run/speaker.h5"));
  EXPECT_TRUE(fs::exists(dir / "run/evaluation/summary.json"));
  EXPECT_TRUE(fs::exists(dir / "run/report/index.html"));
  // Every item's parameters from its TRC file: four parameters over its frames.
  const TrackFileReader params(dir / "run/params.h5");
  for (const char* id : {"vowel_a", "cv_pa", "vcv_apa", "sent_01"}) {
    ASSERT_TRUE(params.HasParams(id)) << id;
    const ParamTracks p = params.ReadParams(id);
    EXPECT_GT(p.num_frames(), 10) << id;
    for (int k = 0; k < kNumLabialParams; ++k) EXPECT_TRUE(p.available[k]) << id << " " << k;
  }
  // `labial params` reads the same files through the same mechanism.
  const Result one = Labial("params --manifest " + Quote(example) + " --item cv_pa --out " +
                            Quote(dir / "cv_pa.h5"));
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_THAT(one.output, HasSubstr("cv_pa: 54 frames at 120 Hz (trc; manifest marker map)"));
  const Result file = Labial("params " + Quote(example.parent_path() / "example/rec/cv_pa.trc") +
                             " --manifest " + Quote(example) + " --out " + Quote(dir / "f.h5"));
  ASSERT_EQ(file.code, 0) << file.output;
  EXPECT_EQ(TrackFileReader(dir / "f.h5").ReadParams("cv_pa").values,
            TrackFileReader(dir / "cv_pa.h5").ReadParams("cv_pa").values);
}

TEST(CorpusFormats, MixedH5TrcC3dCorpusEqualsTheAllH5Corpus) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  SimulateTracksCorpus(dir / "corpus");
  // The mixed copy: items in turn kept as .h5, exported to TRC, exported to C3D.
  Manifest manifest = LoadManifest(dir / "corpus/manifest.yaml");
  ASSERT_GE(manifest.items.size(), 6u);
  fs::create_directories(dir / "corpus/mocap");
  int trc = 0, c3d = 0;
  for (std::size_t i = 0; i < manifest.items.size(); ++i) {
    ManifestItem& item = manifest.items[i];
    ASSERT_EQ(item.recording_kind, RecordingKind::kTracks);
    if (i % 3 == 0) continue;
    const char* format = i % 3 == 1 ? "trc" : "c3d";
    const fs::path out = dir / "corpus/mocap" / (item.id + "." + format);
    const Result exported =
        Labial(std::string("export ") + format + " " + Quote(item.tracks.file.path) + " --out " +
               Quote(out) + " --item " + item.tracks.item);
    ASSERT_EQ(exported.code, 0) << exported.output;
    item.tracks.file = ManifestFile{out, ""};
    item.tracks.item.clear();
    item.tracks.format = i % 3 == 1 ? TracksFormat::kTrc : TracksFormat::kC3d;
    (i % 3 == 1 ? trc : c3d)++;
  }
  ASSERT_GT(trc, 0);
  ASSERT_GT(c3d, 0);
  WriteManifest(dir / "corpus/mixed.yaml", manifest);

  const Result h5 = Labial("run " + Quote(dir / "corpus/manifest.yaml") + " --out " +
                           Quote(dir / "h5") + " --no-report");
  ASSERT_EQ(h5.code, 0) << h5.output;
  const Result mixed = Labial("run " + Quote(dir / "corpus/mixed.yaml") + " --out " +
                              Quote(dir / "mixed") + " --no-report");
  ASSERT_EQ(mixed.code, 0) << mixed.output;
  EXPECT_THAT(mixed.output, HasSubstr("items: 8 ingested, 0 reused, 0 failed"));
  // TRC keeps 6 decimals of a mm, C3D float32: the parameters agree to a micrometre.
  EXPECT_LT(MaxParamsDifference(dir / "h5/params.h5", dir / "mixed/params.h5"), 1e-3);
  const nlohmann::json a = Json(dir / "h5/evaluation/summary.json");
  const nlohmann::json b = Json(dir / "mixed/evaluation/summary.json");
  EXPECT_NEAR(a["overall"]["rmse_percent"].get<double>(),
              b["overall"]["rmse_percent"].get<double>(), 1e-3);
  EXPECT_NEAR(a["overall"]["r"].get<double>(), b["overall"]["r"].get<double>(), 1e-4);
}

}  // namespace
}  // namespace labial::e2e
