#include "params/labial_params.h"

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "params/item_params.h"

namespace labial {
namespace {

// Five markers moving with known laws: UL/LL open vertically (y), both protrude (z), the corners
// LC/RC spread along x, the chin CH drops along -y.
MarkerTracks MakeFace(const std::vector<std::string>& names) {
  MarkerTracks t;
  t.rate_hz = 100.0;
  t.frame = MarkerFrame::kHead;
  t.names = names;
  const int frames = 200;
  t.positions.resize(frames, 15);
  for (int f = 0; f < frames; ++f) {
    const double s = std::sin(2.0 * M_PI * f / 50.0);
    const double c = std::cos(2.0 * M_PI * f / 40.0);
    const Eigen::Vector3d ul(0, 10 + 2 * s, 80 + c), ll(0, -5 - 3 * s, 80 + c), lc(-25 - s, 0, 70),
        rc(25 + s, 0, 70), ch(0, -40 - 4 * s, 75);
    const Eigen::Vector3d all[5] = {ul, ll, lc, rc, ch};
    for (int m = 0; m < 5; ++m) t.positions.block<1, 3>(f, 3 * m) = all[m].transpose();
  }
  return t;
}

ParamDefinition Def(ParamDefinition::Kind kind, std::vector<std::string> markers, int axis = -1,
                    int sign = 1, bool deviation = false) {
  ParamDefinition d;
  d.kind = kind;
  d.markers = std::move(markers);
  d.axis = axis;
  d.axis_sign = sign;
  d.deviation = deviation;
  return d;
}

ParamDefinitions Layout(const std::string& ul, const std::string& ll, const std::string& lc,
                        const std::string& rc, const std::string& ch) {
  using K = ParamDefinition::Kind;
  ParamDefinitions d;
  d[0] = Def(K::kDistance, {ul, ll});
  d[1] = Def(K::kMeanOf, {ul, ll}, 2, 1, true);
  d[2] = Def(K::kDistance, {lc, rc}, -1, 1, true);
  d[3] = Def(K::kMeanOf, {ch}, 1, -1, true);
  return d;
}

TEST(ComputeParams, GivesTheFourModesByDeviationFromTheMean) {
  const MarkerTracks t = MakeFace({"UL", "LL", "LC", "RC", "CH"});
  const ParamTracks p = ComputeParams(t, Layout("UL", "LL", "LC", "RC", "CH"));
  ASSERT_EQ(p.num_frames(), 200u);
  for (int f = 0; f < 200; ++f) {
    const double s = std::sin(2.0 * M_PI * f / 50.0);
    const double c = std::cos(2.0 * M_PI * f / 40.0);
    EXPECT_NEAR(p.values(f, 0), 15 + 5 * s, 1e-9);  // absolute distance
    EXPECT_NEAR(p.values(f, 1), c, 1e-9);           // the mean over 200 frames of c is 0
    EXPECT_NEAR(p.values(f, 2), 2 * s, 1e-9);
    EXPECT_NEAR(p.values(f, 3), 4 * s, 1e-9);  // along -y: the chin dropping opens the jaw
  }
  for (bool a : p.available) EXPECT_TRUE(a);
}

TEST(ComputeParams, WorksForAnyMarkerLayout) {
  const MarkerTracks a = MakeFace({"UL", "LL", "LC", "RC", "CH"});
  const MarkerTracks b = MakeFace({"lip_top", "lip_bottom", "corner_l", "corner_r", "chin"});
  const ParamTracks pa = ComputeParams(a, Layout("UL", "LL", "LC", "RC", "CH"));
  const ParamTracks pb =
      ComputeParams(b, Layout("lip_top", "lip_bottom", "corner_l", "corner_r", "chin"));
  EXPECT_LT((pa.values - pb.values).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ComputeParams, DeviationUsesTheTemplatePositionsWhenGiven) {
  const MarkerTracks t = MakeFace({"UL", "LL", "LC", "RC", "CH"});
  ParamOptions options;
  options.reference_positions = {{"CH", Eigen::Vector3d(0, -50, 75)}};
  const ParamTracks p = ComputeParams(t, Layout("UL", "LL", "LC", "RC", "CH"), options);
  EXPECT_NEAR(p.values(0, 3), -10.0, 1e-9);  // chin at -40 is 10 mm above the template's -50
}

TEST(ComputeParams, MissingMarkersMakeAParameterUnavailableNotZero) {
  MarkerTracks t = MakeFace({"UL", "LL", "LC", "RC", "CH"});
  t.positions(7, 3 * 4 + 1) = std::numeric_limits<double>::quiet_NaN();  // a gap in CH
  ParamDefinitions defs = Layout("UL", "LL", "ML", "RC", "CH");          // no ML marker
  defs[1].reset();                                                       // PR not defined
  std::vector<std::string> missing;
  const ParamTracks p = ComputeParams(t, defs, ParamOptions(), &missing);
  EXPECT_TRUE(p.available[0]);
  EXPECT_FALSE(p.available[1]);
  EXPECT_FALSE(p.available[2]);
  EXPECT_TRUE(p.values.col(1).array().isNaN().all());
  EXPECT_TRUE(p.values.col(2).array().isNaN().all());
  EXPECT_TRUE(std::isnan(p.values(7, 3)));
  EXPECT_TRUE(std::isfinite(p.values(8, 3)));
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_EQ(missing[0], "PR: no definition");
  EXPECT_EQ(missing[1], "ST: no marker ML");
}

TEST(ComputeParams, RejectsAnInvalidDefinition) {
  const MarkerTracks t = MakeFace({"UL", "LL", "LC", "RC", "CH"});
  ParamDefinitions defs;
  defs[0] = Def(ParamDefinition::Kind::kMeanOf, {"UL"});  // no axis
  EXPECT_THROW(ComputeParams(t, defs), DataError);
}

// Items' parameters are stamped with ToMap() (pipeline/run.cc): every option shows in it.
TEST(ItemParamsOptions, ToMapChangesWithEachOption) {
  const std::map<std::string, std::string> reference = ItemParamsOptions().ToMap();
  const std::vector<std::pair<std::string, std::function<void(ItemParamsOptions&)>>> changes = {
      {"smooth", [](ItemParamsOptions& o) { o.smooth = false; }},
      {"ema_sensor_sets_file", [](ItemParamsOptions& o) { o.ema_sensor_sets_file = "sets.yaml"; }},
      {"ema_sensor_set", [](ItemParamsOptions& o) { o.ema_sensor_set = "haskins"; }},
      {"smoothing.max_gap_s", [](ItemParamsOptions& o) { o.smoothing.max_gap_s = 1; }},
      {"smoothing.spline.lam", [](ItemParamsOptions& o) { o.smoothing.spline.lam = 1e-3; }},
  };
  // The smoothing's own options are each tested by ResampleOptions' test.
  EXPECT_EQ(reference.size(), 3 + ResampleOptions().ToMap().size());
  for (const auto& [key, change] : changes) {
    ItemParamsOptions options;
    change(options);
    ASSERT_TRUE(reference.count(key)) << key;
    EXPECT_NE(options.ToMap().at(key), reference.at(key)) << key;
  }
}

}  // namespace
}  // namespace labial
