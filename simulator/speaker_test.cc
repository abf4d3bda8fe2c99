#include "simulator/speaker.h"

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/error.h"

namespace labial::sim {
namespace {

TEST(Speaker, DefaultsAreValid) { EXPECT_NO_THROW(Speaker().Validate("defaults")); }

TEST(Speaker, ShippedSpeakersLoadAndDifferInStrategy) {
  const Speaker look = LoadSpeaker(DataFile("speakers/spk_lookahead.yaml"));
  const Speaker locked = LoadSpeaker(DataFile("speakers/spk_timelocked.yaml"));
  const Speaker exp = LoadSpeaker(DataFile("speakers/spk_expansionist.yaml"));
  EXPECT_EQ(look.id, "spk_lookahead");
  EXPECT_EQ(look.strategy, Strategy::kLookAhead);
  EXPECT_EQ(locked.strategy, Strategy::kTimeLocked);
  EXPECT_EQ(exp.strategy, Strategy::kExpansionist);
  EXPECT_DOUBLE_EQ(locked.lead_s, 0.075);
  EXPECT_DOUBLE_EQ(locked.closure_mm, 3.5);
  EXPECT_DOUBLE_EQ(look.stiffness_per_s[static_cast<int>(LabialParam::kPR)], 22.0);
}

TEST(Speaker, BadValuesNameTheFileAndKey) {
  try {
    ParseSpeaker("strategy: sideways\n", "bad.yaml");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(
        std::string(e.what()).find("bad.yaml: line 1 (strategy): unknown strategy 'sideways'"),
        std::string::npos)
        << e.what();
  }
  try {
    ParseSpeaker("vowels:\n  LA: [1, 2]\n", "bad.yaml");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2 (vowels.LA): expected a list of 7 numbers"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseSpeaker("rest: {XX: 1}\n", "bad.yaml"), DataError);
  EXPECT_THROW(ParseSpeaker("closure_mm: -1\n", "bad.yaml"), DataError);
  EXPECT_THROW(ParseSpeaker("closure_mm: [1\n", "bad.yaml"), DataError);
}

TEST(Speaker, TargetsFollowFeaturesNotSymbols) {
  const Inventory fr = Inventory::Load("fr");
  const Speaker s;
  auto targets = [&](const char* sym) { return s.Targets(PhoneClass::FromPhoneme(fr.Get(sym))); };
  constexpr int kLA = 0, kPR = 1, kST = 2, kJA = 3;
  for (const Phoneme* p : fr.Select(FeatureQuery::Parse("place=bilabial"))) {
    const PhoneTargets t = s.Targets(PhoneClass::FromPhoneme(*p));
    EXPECT_TRUE(t[kLA].constrains);
    EXPECT_LT(t[kLA].value_mm, s.closure_mm) << p->symbol << ": virtual target below contact";
    EXPECT_FALSE(t[kPR].constrains) << p->symbol;
    EXPECT_FALSE(t[kST].constrains) << p->symbol;
  }
  for (const Phoneme* p : fr.Select(FeatureQuery::Parse("class=vowel rounding=rounded"))) {
    EXPECT_GT(s.Targets(PhoneClass::FromPhoneme(*p))[kPR].value_mm, 3.0) << p->symbol;
  }
  EXPECT_FALSE(targets("k")[kLA].constrains);
  EXPECT_FALSE(targets("k")[kPR].constrains);
  EXPECT_TRUE(targets("S")[kPR].constrains);
  EXPECT_TRUE(targets("f")[kLA].constrains);
  EXPECT_GT(targets("a")[kJA].value_mm, targets("i")[kJA].value_mm + 5);
  EXPECT_GT(targets("i")[kST].value_mm, targets("u")[kST].value_mm + 3);
}

}  // namespace
}  // namespace labial::sim
