// `labial simulate --model/--strategy/--closure-mm`: the flags select the speaker model, the
// strategy and the lip markers' distance at closure; the corpus records the speaker as used;
// bad values are refused with a message.
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "tests/end_to_end.h"

namespace labial::e2e {
namespace {

using ::testing::HasSubstr;

// The LA track of one item of a tracks corpus.
Eigen::VectorXd LipAperture(const fs::path& corpus, const std::string& id) {
  const TrackFileReader reader(corpus / "truth" / (id + ".h5"));
  return reader.ReadParams(id).Column(LabialParam::kLA);
}

TEST(SimulateCommand, ModelFlagSelectsTheSpeakerModelAndTheCorpusRecordsIt) {
  LABIAL_REQUIRE_PROGRAM();
  const testing::TempDir tmp;
  const fs::path ta = tmp.path() / "ta", ohman = tmp.path() / "ohman";
  const Result a = Labial("simulate --preset tiny --no-render --out " + Quote(ta));
  ASSERT_EQ(a.code, 0) << a.output;
  const Result b = Labial(
      "simulate --preset tiny --no-render --model ohman --strategy "
      "time_locked --closure-mm 10 --out " +
      Quote(ohman));
  ASSERT_EQ(b.code, 0) << b.output;
  const std::string used = ReadFile(ohman / "speaker.yaml");
  EXPECT_THAT(used, HasSubstr("model: ohman"));
  EXPECT_THAT(used, HasSubstr("strategy: time_locked"));
  EXPECT_THAT(used, HasSubstr("distance_at_closure_mm: 10"));
  // Without overrides the speaker file is copied as it is.
  EXPECT_EQ(ReadFile(ta / "speaker.yaml"), ReadFile(DataFile("speakers/spk_lookahead.yaml")));
  const Manifest m = LoadManifest(ohman / "manifest.yaml");
  bool compared = false;
  for (const ManifestItem& item : m.items) {
    const Eigen::VectorXd la_ta = LipAperture(ta, item.id);
    const Eigen::VectorXd la_oh = LipAperture(ohman, item.id);
    EXPECT_GE(la_oh.minCoeff(), 10.0 - 1e-9) << item.id;
    if (la_ta.size() == la_oh.size()) {
      // Not the ta trajectory moved by 6 mm: another model.
      EXPECT_GT((la_oh.array() - la_ta.array() - 6.0).abs().maxCoeff(), 0.5) << item.id;
      compared = true;
    }
  }
  EXPECT_TRUE(compared);
}

TEST(SimulateCommand, UnknownModelIsRefused) {
  LABIAL_REQUIRE_PROGRAM();
  const testing::TempDir tmp;
  const Result r =
      Labial("simulate --preset tiny --no-render --model dominance --out " + Quote(tmp.path()));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.output, HasSubstr("--model"));
}

}  // namespace
}  // namespace labial::e2e
