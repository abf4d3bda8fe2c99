#include "simulator/articulation.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "core/error.h"

namespace labial::sim {
namespace {

PhoneClass Vowel(PhoneClass::Height h, PhoneClass::Backness b, bool rounded) {
  PhoneClass c;
  c.kind = PhoneClass::Kind::kVowel;
  c.height = h;
  c.backness = b;
  c.rounded = rounded;
  return c;
}
PhoneClass Consonant(PhoneClass::Place place) {
  PhoneClass c;
  c.kind = PhoneClass::Kind::kConsonant;
  c.place = place;
  return c;
}

std::vector<ArticulatorySegment> Timed(const std::vector<std::pair<PhoneClass, double>>& phones) {
  std::vector<ArticulatorySegment> segs;
  double t = 0.0;
  for (const auto& [cls, dur] : phones) {
    segs.push_back({"x", t, t + dur, cls});
    t += dur;
  }
  return segs;
}

const PhoneClass kI = Vowel(PhoneClass::Height::kClose, PhoneClass::Backness::kFront, false);
const PhoneClass kY = Vowel(PhoneClass::Height::kClose, PhoneClass::Backness::kFront, true);
const PhoneClass kA = Vowel(PhoneClass::Height::kOpen, PhoneClass::Backness::kFront, false);
const PhoneClass kP = Consonant(PhoneClass::Place::kBilabial);
const PhoneClass kK = Consonant(PhoneClass::Place::kVelar);

TEST(ArticulationOptions, DefaultsAreValid) { EXPECT_TRUE(ArticulationOptions().Check()); }

TEST(Articulation, BilabialReachesTheSpeakersClosure) {
  Speaker speaker;
  speaker.closure_mm = 3.5;
  const auto segs = Timed({{PhoneClass::Silence(), 0.3},
                           {kA, 0.15},
                           {kP, 0.08},
                           {kA, 0.15},
                           {PhoneClass::Silence(), 0.3}});
  const Articulation a = Articulate(segs, speaker, ArticulationOptions(), 7);
  const Eigen::VectorXd la = a.params.Column(LabialParam::kLA);
  double min_in_p = 1e9, max_in_a = 0;
  for (Eigen::Index f = 0; f < la.size(); ++f) {
    const double t = a.params.time(static_cast<std::size_t>(f));
    if (t >= segs[2].start_s && t < segs[2].end_s) min_in_p = std::min(min_in_p, la(f));
    if (t >= segs[1].start_s && t < segs[1].end_s) max_in_a = std::max(max_in_a, la(f));
  }
  EXPECT_DOUBLE_EQ(min_in_p, 3.5);
  EXPECT_GT(max_in_a, 3.5 + 8.0);
  EXPECT_GE(la.minCoeff(), 3.5);
}

// Onset of the protrusion rise: first frame above 10 % of the way from the /i/ value to the peak.
double RiseOnset(const Articulation& a) {
  const Eigen::VectorXd pr = a.params.Column(LabialParam::kPR);
  Eigen::Index imax;
  const double peak = pr.maxCoeff(&imax);
  const double low = pr.head(imax + 1).minCoeff();
  Eigen::Index f = imax;
  while (f > 0 && pr(f) > low + 0.1 * (peak - low)) --f;
  return a.params.time(static_cast<std::size_t>(f));
}

TEST(Articulation, LookAheadStartsProtrusionEarlierThanTimeLocked) {
  const auto segs = Timed({{PhoneClass::Silence(), 0.3},
                           {kI, 0.15},
                           {kK, 0.08},
                           {kK, 0.08},
                           {kY, 0.15},
                           {PhoneClass::Silence(), 0.3}});
  Speaker look;
  look.strategy = Strategy::kLookAhead;
  Speaker locked;
  locked.strategy = Strategy::kTimeLocked;
  locked.lead_s = 0.06;
  ArticulationOptions options;
  options.variability = false;
  const double t_look = RiseOnset(Articulate(segs, look, options, 1));
  const double t_locked = RiseOnset(Articulate(segs, locked, options, 1));
  EXPECT_LT(t_look, segs[2].start_s + 0.03);  // right after /i/
  EXPECT_GT(t_locked, segs[3].start_s);       // within the last consonant
  EXPECT_GT(t_locked - t_look, 0.05);
}

TEST(Articulation, NeutralPhoneTakesNoGesture) {
  const auto segs = Timed({{PhoneClass::Silence(), 0.3},
                           {kI, 0.15},
                           {kK, 0.08},
                           {kY, 0.15},
                           {PhoneClass::Silence(), 0.3}});
  const Articulation a = Articulate(segs, Speaker(), ArticulationOptions(), 3);
  for (const auto& gestures : a.gestures) {
    for (const Gesture& g : gestures) EXPECT_NE(g.segment, 2) << "velar /k/ is labially neutral";
  }
  EXPECT_EQ(a.gestures[static_cast<int>(LabialParam::kPR)].size(), 4u);
}

TEST(Articulation, StretchingFallsAsProtrusionRises) {
  Speaker speaker;
  speaker.st_per_pr = 0.5;
  speaker.rounded_st_mm = 0.0;
  const auto segs = Timed({{PhoneClass::Silence(), 0.3}, {kY, 0.4}, {PhoneClass::Silence(), 0.3}});
  ArticulationOptions options;
  options.variability = false;
  const Articulation a = Articulate(segs, speaker, options, 1);
  const Eigen::Index mid = static_cast<Eigen::Index>(0.5 * 120);
  EXPECT_GT(a.params.values(mid, 1), 6.0);
  EXPECT_NEAR(a.params.values(mid, 2), -0.5 * a.params.values(mid, 1), 0.5);
}

TEST(Articulation, SameSeedSameTrajectoriesDifferentSeedVaries) {
  const auto segs = Timed({{PhoneClass::Silence(), 0.2},
                           {kA, 0.15},
                           {kP, 0.08},
                           {kY, 0.15},
                           {PhoneClass::Silence(), 0.2}});
  const Articulation a = Articulate(segs, Speaker(), ArticulationOptions(), 11);
  const Articulation b = Articulate(segs, Speaker(), ArticulationOptions(), 11);
  const Articulation c = Articulate(segs, Speaker(), ArticulationOptions(), 12);
  EXPECT_EQ(a.params.values, b.params.values);
  EXPECT_GT((a.params.values - c.params.values).cwiseAbs().maxCoeff(), 0.05);
}

TEST(Articulation, RejectsNonContiguousSegments) {
  std::vector<ArticulatorySegment> segs = {{"a", 0.0, 0.1, kA}, {"p", 0.2, 0.3, kP}};
  EXPECT_THROW(Articulate(segs, Speaker(), ArticulationOptions(), 1), DataError);
}

}  // namespace
}  // namespace labial::sim
