#include "core/phonetics/inventory.h"

#include <set>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/phonetics/symbol_map.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::UnorderedElementsAre;

TEST(Inventory, FrenchHasAllVowelsSemivowelsAndConsonants) {
  const Inventory fr = Inventory::Load("fr");
  EXPECT_EQ(fr.language(), "fr");
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery().Class(PhonemeClass::kVowel).Nasal(false)),
              UnorderedElementsAre("i", "e", "E", "a", "A", "O", "o", "u", "y", "2", "9", "@"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery().Class(PhonemeClass::kVowel).Nasal(true)),
              UnorderedElementsAre("e~", "a~", "o~", "9~"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery().Class(PhonemeClass::kSemivowel)),
              UnorderedElementsAre("j", "w", "H"));
  EXPECT_EQ(fr.SelectSymbols(FeatureQuery().Class(PhonemeClass::kConsonant)).size(), 18u);
}

TEST(Inventory, SelectsByFeaturesNotSymbols) {
  const Inventory fr = Inventory::Load("fr");
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery::Parse("place=bilabial")),
              UnorderedElementsAre("p", "b", "m"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery::Parse("place=labiodental")),
              UnorderedElementsAre("f", "v"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery::Parse("class=vowel rounding=rounded nasal=false")),
              UnorderedElementsAre("O", "o", "u", "y", "2", "9", "@"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery::Parse("class=vowel height=open")),
              UnorderedElementsAre("a", "A", "a~"));
  EXPECT_THAT(fr.SelectSymbols(FeatureQuery::Parse("manner=plosive voicing=voiceless")),
              UnorderedElementsAre("p", "t", "k"));
}

TEST(Inventory, PriorFollowsThePaper) {
  const Inventory fr = Inventory::Load("fr");
  // Bilabial closure on LA; /p/ constrains neither stretching nor protrusion.
  for (const Phoneme* p : fr.Select(FeatureQuery().At(Place::kBilabial))) {
    EXPECT_TRUE(p->Constrains(LabialParam::kLA)) << p->symbol;
    EXPECT_EQ(p->Target(LabialParam::kLA), TargetHint::kClosed) << p->symbol;
    EXPECT_FALSE(p->Constrains(LabialParam::kPR)) << p->symbol;
    EXPECT_FALSE(p->Constrains(LabialParam::kST)) << p->symbol;
  }
  // /k/ is neutral for LA and PR.
  EXPECT_FALSE(fr.Get("k").Constrains(LabialParam::kLA));
  EXPECT_FALSE(fr.Get("k").Constrains(LabialParam::kPR));
  // Rounded vowels and /S Z w H/ drive protrusion up.
  EXPECT_THAT(fr.SelectSymbols(
                  FeatureQuery().Class(PhonemeClass::kConsonant).Constraining(LabialParam::kPR)),
              UnorderedElementsAre("S", "Z"));
  EXPECT_EQ(fr.Get("w").Target(LabialParam::kPR), TargetHint::kHigh);
  EXPECT_EQ(fr.Get("H").Target(LabialParam::kPR), TargetHint::kHigh);
  // Every vowel constrains all four parameters' lip criteria (opening, stretching, protrusion).
  for (const Phoneme* p : fr.Select(FeatureQuery().Class(PhonemeClass::kVowel))) {
    EXPECT_TRUE(p->Constrains(LabialParam::kLA)) << p->symbol;
    EXPECT_TRUE(p->Constrains(LabialParam::kJA)) << p->symbol;
  }
  // Spread vowels stretch; open vowels open the jaw.
  EXPECT_EQ(fr.Get("i").Target(LabialParam::kST), TargetHint::kHigh);
  EXPECT_EQ(fr.Get("a").Target(LabialParam::kJA), TargetHint::kHigh);
  EXPECT_EQ(fr.Get("y").Target(LabialParam::kST), TargetHint::kLow);
}

TEST(Inventory, UnknownLanguageListsTheAvailableOnes) {
  try {
    Inventory::Load("xx");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'xx'"));
    EXPECT_THAT(e.what(), HasSubstr("de, en, fr"));
  }
}

TEST(Inventory, MalformedFileNamesTheLine) {
  labial::testing::TempDir dir;
  WriteFileAtomically(dir / "zz.yaml",
                      "language: zz\nphonemes:\n  - {symbol: a, class: vowel, height: open, "
                      "backness: front}\n  - {symbol: b, class: consonant, place: lips, manner: "
                      "plosive}\n");
  try {
    Inventory::LoadFile(dir / "zz.yaml");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("zz.yaml: line 4:"));
    EXPECT_THAT(e.what(), HasSubstr("place 'lips': expected one of"));
  }
}

TEST(FeatureQuery, RejectsUnknownKeysAndValues) {
  EXPECT_THROW(FeatureQuery::Parse("colour=red"), DataError);
  EXPECT_THROW(FeatureQuery::Parse("place=lips"), DataError);
  EXPECT_THROW(FeatureQuery::Parse("place"), DataError);
  EXPECT_NO_THROW(FeatureQuery::Parse("constrains=LA,PR neutral=ST"));
}

TEST(Inventory, EveryBuiltinMapTargetsItsInventory) {
  for (const std::string language : {"fr", "en", "de"}) {
    const Inventory inventory = Inventory::Load(language);
    for (const auto& set : SymbolMap::BuiltinSets(language)) {
      const SymbolMap map = SymbolMap::Builtin(set, language);
      EXPECT_GT(map.size(), 10u) << set << "_" << language;
      EXPECT_NO_THROW(inventory.CheckMap(map, set + "_" + language)) << set << "_" << language;
    }
  }
}

TEST(Inventory, EnglishCoversTheHaskinsPhones) {
  LABIAL_REQUIRE_SHARED_DATA("ema/haskins_F01_B01_S01_R01_N.mat");
  // Read the PHONES labels with scipy (a real reader of the file, independent of labial).
  const auto mat = labial::testing::SharedDataDir() / "ema/haskins_F01_B01_S01_R01_N.mat";
  std::string output;
  const int status = labial::testing::RunCommand(
      "/usr/bin/python3 -c \"import scipy.io as s; "
      "m = s.loadmat('" +
          mat.string() +
          "', squeeze_me=True, struct_as_record=False); "
          "k = [x for x in m if not x.startswith('_')][0]; "
          "print(' '.join(p.LABEL for p in m[k][0].PHONES))\"",
      &output);
  if (status != 0) GTEST_SKIP() << "scipy is not available: " << output;
  const Inventory en = Inventory::Load("en");
  const SymbolMap map = SymbolMap::AllBuiltin("en");
  Tier tier;
  tier.name = "PHONES";
  std::istringstream labels(output);
  std::string label;
  double t = 0.0;
  while (labels >> label) {
    tier.intervals.push_back({t, t + 0.05, label, {}, 0});
    t += 0.05;
  }
  ASSERT_EQ(tier.intervals.size(), 29u);
  MapReport report;
  const PhoneSequence sequence = MapTier(tier, en, map, &report);
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(report.num_pauses, 2u);  // sp ... sp
  EXPECT_EQ(report.num_phonemes, 27u);
  EXPECT_EQ(sequence.phones[1].symbol, "DH");
  EXPECT_EQ(sequence.phones[2].symbol, "AH");  // AH0: stress digit ignored
}

TEST(Inventory, GermanCoversTheEmuSegments) {
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  const auto bundle = nlohmann::json::parse(
      ReadFile(labial::testing::SharedDataDir() / "ema/emu_dfgspp_mo1_prosody_0020_bndl.json"));
  Tier tier;
  tier.name = "Segment";
  for (const auto& level : bundle["annotation"]["levels"]) {
    if (level["name"] != "Segment") continue;
    for (const auto& item : level["items"]) {
      const double rate = bundle["annotation"]["sampleRate"].get<double>();
      const double start = item["sampleStart"].get<double>() / rate;
      const double end = start + item["sampleDur"].get<double>() / rate;
      tier.intervals.push_back({start, end, item["labels"][0]["value"].get<std::string>(), {}, 0});
    }
  }
  ASSERT_EQ(tier.intervals.size(), 32u);
  MapReport report;
  MapTier(tier, Inventory::Load("de"), SymbolMap::AllBuiltin("de"), &report);
  EXPECT_TRUE(report.ok()) << report.unmapped.size() << " unmapped, first: "
                           << (report.unmapped.empty() ? "" : report.unmapped.begin()->first);
  EXPECT_EQ(report.num_pauses, 2u);  // &p: at both ends
  EXPECT_EQ(report.num_phonemes, 30u);
}

TEST(MapTier, UnknownSymbolNamesFileLineAndSymbol) {
  const Inventory fr = Inventory::Load("fr");
  Tier tier;
  tier.name = "phones";
  tier.source_file = "x.TextGrid";
  tier.intervals = {{0.0, 0.1, "a", {}, 18}, {0.1, 0.2, "qq", {}, 22}};
  try {
    MapTier(tier, fr, SymbolMap::AllBuiltin("fr"));
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("x.TextGrid: line 22: unknown symbol 'qq'"));
    EXPECT_THAT(e.what(), HasSubstr("expected"));
  }
}

TEST(MapTier, SplitsMultiPhonemeLabelsAndKeepsPauses) {
  const Inventory fr = Inventory::Load("fr");
  SymbolMap map;
  map.Add("dZ", std::vector<std::string>{"d", "Z"});
  map.Add("sil", std::string(kPauseSymbol));
  Tier tier;
  tier.intervals = {{0.0, 0.2, "dZ", {}, 0},
                    {0.2, 0.3, "sil", {}, 0},
                    {0.3, 0.4, "", {}, 0},
                    {0.4, 0.5, "a", {}, 0}};
  const PhoneSequence seq = MapTier(tier, fr, map);
  ASSERT_EQ(seq.phones.size(), 5u);
  EXPECT_EQ(seq.SymbolString(), "d Z _ _ a");
  EXPECT_DOUBLE_EQ(seq.phones[0].end_s, 0.1);
  EXPECT_DOUBLE_EQ(seq.phones[1].start_s, 0.1);
  EXPECT_EQ(seq.phones[1].label, "dZ");
  EXPECT_TRUE(seq.phones[2].pause);
  EXPECT_EQ(seq.num_phonemes(), 3u);
}

// One test per real SPPAS alignment: every PhonAlign label maps onto the French inventory.
class SppasAlignment : public ::testing::TestWithParam<const char*> {};

TEST_P(SppasAlignment, MapsWithNoUnmappedSymbol) {
  const std::string relative = std::string("french/sppas/") + GetParam() + ".TextGrid";
  LABIAL_REQUIRE_SHARED_DATA(relative);
  const Tier tier = ReadPhoneTier(labial::testing::SharedDataDir() / relative, "PhonAlign");
  MapReport report;
  const PhoneSequence seq =
      MapTier(tier, Inventory::Load("fr"), SymbolMap::AllBuiltin("fr"), &report);
  EXPECT_TRUE(report.ok()) << report.unmapped.size() << " unmapped, e.g. "
                           << (report.unmapped.empty() ? "" : report.unmapped.begin()->first);
  EXPECT_EQ(report.num_phonemes + report.num_pauses, tier.intervals.size());
  EXPECT_GT(seq.num_phonemes(), 20u);
  for (std::size_t i = 1; i < seq.phones.size(); ++i) {
    EXPECT_GE(seq.phones[i].start_s, seq.phones[i - 1].end_s - 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Sppas, SppasAlignment,
                         ::testing::Values("AC_track_0379", "AG_eac_0460", "AP_track_0711",
                                           "BX_track_0451", "EB_track_0641", "F_F_B003-P8",
                                           "F_F_B003-P9", "IM_track_0767", "LJ_track_0431",
                                           "MB_track_0674", "MG_track_0702", "NH_track_636",
                                           "SR_track_631"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (c == '-') c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace labial
