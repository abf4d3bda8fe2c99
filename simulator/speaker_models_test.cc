// The speaker models side by side (ta, ohman, gestural): what each must show over the paper
// preset's design, what makes the new ones structurally different from ta, and ta's output
// unchanged by their arrival (a golden checksum taken before they were written).
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/io/sha256.h"
#include "simulator/articulation.h"
#include "simulator/corpus.h"
#include "simulator/figures.h"
#include "simulator/gestural.h"
#include "simulator/ohman.h"

namespace labial::sim {
namespace {

constexpr int kLA = static_cast<int>(LabialParam::kLA);
constexpr int kPR = static_cast<int>(LabialParam::kPR);
constexpr int kST = static_cast<int>(LabialParam::kST);
constexpr int kJA = static_cast<int>(LabialParam::kJA);

struct Fixture {
  Inventory fr = Inventory::Load("fr");
  std::vector<CorpusItemSpec> items = DesignCorpus(fr, "paper", DataFile("corpus/fr_logatoms.yaml"),
                                                   DataFile("corpus/fr_sentences.tsv"));

  std::vector<ArticulatorySegment> Segments(const std::vector<TimedPhone>& phones) const {
    std::vector<ArticulatorySegment> segs;
    for (const TimedPhone& p : phones) {
      segs.push_back({p.symbol, p.start_s, p.end_s,
                      p.pause ? PhoneClass::Silence() : PhoneClass::FromPhoneme(fr.Get(p.symbol))});
    }
    return segs;
  }
  // Timed phones for a sequence of symbols ("_": silence), each lasting `d` seconds.
  std::vector<ArticulatorySegment> Timed(const std::vector<std::string>& symbols,
                                         const std::vector<double>& d) const {
    std::vector<ArticulatorySegment> segs;
    double t = 0.0;
    for (std::size_t i = 0; i < symbols.size(); ++i) {
      const PhoneClass c =
          symbols[i] == "_" ? PhoneClass::Silence() : PhoneClass::FromPhoneme(fr.Get(symbols[i]));
      segs.push_back({symbols[i], t, t + d[i], c});
      t += d[i];
    }
    return segs;
  }
};

const Fixture& TheFixture() {
  static const Fixture fx;
  return fx;
}

Speaker ShippedSpeaker(const std::string& file, SpeakerModel model, Strategy strategy) {
  Speaker s = LoadSpeaker(DataFile("speakers/" + file));
  s.model = model;
  s.strategy = strategy;
  return s;
}

// Frame index at time t.
Eigen::Index FrameAt(const ParamTracks& p, double t) {
  return static_cast<Eigen::Index>(std::lround((t - p.start_s) * p.rate_hz));
}

class SpeakerModels : public ::testing::TestWithParam<SpeakerModel> {};

INSTANTIATE_TEST_SUITE_P(, SpeakerModels,
                         ::testing::Values(SpeakerModel::kTargetApproximation, SpeakerModel::kOhman,
                                           SpeakerModel::kGestural),
                         [](const auto& info) {
                           return std::string(SpeakerModelName(info.param));
                         });

const char* FileFor(SpeakerModel m) {
  switch (m) {
    case SpeakerModel::kTargetApproximation:
      return "spk_lookahead.yaml";
    case SpeakerModel::kOhman:
      return "spk_ohman.yaml";
    case SpeakerModel::kGestural:
      return "spk_gestural.yaml";
  }
  return "";
}

TEST_P(SpeakerModels, EveryBilabialReachesClosureAndLaNeverGoesBelow) {
  const Fixture& fx = TheFixture();
  const auto bilabials = fx.fr.SelectSymbols(FeatureQuery::Parse("place=bilabial"));
  for (Strategy strategy : {Strategy::kLookAhead, Strategy::kTimeLocked}) {
    for (double closure : {0.0, 10.0}) {
      Speaker speaker = ShippedSpeaker(FileFor(GetParam()), GetParam(), strategy);
      speaker.SetMarkerDistanceAtClosure(closure);
      for (std::uint64_t seed : {1, 2}) {
        double worst = 0.0, lowest = 1e9;
        std::size_t items = 0;
        for (const CorpusItemSpec& item : fx.items) {
          Rng rng = Rng::ForPart(seed, item.id);
          const auto phones = TimeItem(item, fx.fr, speaker, &rng);
          const Articulation a =
              Articulate(fx.Segments(phones), speaker, ArticulationOptions(), rng.Next());
          const double w = WorstClosure(a.params, phones, bilabials, closure);
          if (!std::isnan(w)) {
            worst = std::max(worst, w);
            ++items;
          }
          lowest = std::min(lowest, a.params.Column(LabialParam::kLA).minCoeff());
        }
        std::printf(
            "%s %s closure %.0f mm seed %d: %zu items with bilabials, worst LA minimum "
            "in /p b m/ closure + %.4f mm, lowest LA %.4f mm\n",
            SpeakerModelName(GetParam()), StrategyName(strategy), closure, static_cast<int>(seed),
            items, worst, lowest);
        EXPECT_GT(items, 150u);
        EXPECT_EQ(worst, 0.0) << StrategyName(strategy) << " seed " << seed;
        EXPECT_GE(lowest, closure);
      }
    }
  }
}

TEST_P(SpeakerModels, LookAheadAnticipatesRoundingEarlierThanTimeLocked) {
  const Fixture& fx = TheFixture();
  const Speaker look = ShippedSpeaker(FileFor(GetParam()), GetParam(), Strategy::kLookAhead);
  const Speaker locked = ShippedSpeaker(FileFor(GetParam()), GetParam(), Strategy::kTimeLocked);
  double sum = 0.0;
  int n = 0;
  for (const CorpusItemSpec& item : fx.items) {
    if (item.category != ItemCategory::kVccv || item.tokens.front() != "i" ||
        item.tokens.back() != "y")
      continue;
    bool neutral = true;  // clusters neutral for protrusion only, as the paper's /iCy/
    for (std::size_t i = 1; i + 1 < item.tokens.size(); ++i) {
      if (look.Targets(PhoneClass::FromPhoneme(fx.fr.Get(item.tokens[i])))[kPR].constrains)
        neutral = false;
    }
    if (!neutral) continue;
    Rng rng = Rng::ForPart(1, item.id);
    const auto phones = TimeItem(item, fx.fr, look, &rng);
    ArticulationOptions options;
    options.variability = false;
    const double ta =
        ProtrusionRiseOnset(Articulate(fx.Segments(phones), look, options, 1).params, phones);
    const double tb =
        ProtrusionRiseOnset(Articulate(fx.Segments(phones), locked, options, 1).params, phones);
    ASSERT_FALSE(std::isnan(ta) || std::isnan(tb)) << item.id;
    EXPECT_LT(ta, tb) << item.id;
    sum += tb - ta;
    ++n;
  }
  ASSERT_GE(n, 8);
  std::printf("%s: over %d /iCCy/ items look-ahead starts PR %.0f ms before time-locked\n",
              SpeakerModelName(GetParam()), n, 1000 * sum / n);
  EXPECT_GT(1000 * sum / n, 40.0);
}

TEST_P(SpeakerModels, SameSeedSameTrajectoriesOtherSeedVaries) {
  const Fixture& fx = TheFixture();
  const Speaker s = ShippedSpeaker(FileFor(GetParam()), GetParam(), Strategy::kLookAhead);
  const auto segs =
      fx.Timed({"_", "a", "p", "y", "S", "i", "_"}, {0.3, 0.15, 0.08, 0.15, 0.1, 0.15, 0.3});
  const Articulation a = Articulate(segs, s, ArticulationOptions(), 11);
  const Articulation b = Articulate(segs, s, ArticulationOptions(), 11);
  const Articulation c = Articulate(segs, s, ArticulationOptions(), 12);
  EXPECT_EQ(a.params.values, b.params.values);
  EXPECT_GT((a.params.values - c.params.values).cwiseAbs().maxCoeff(), 0.05);
}

// Öhman: a consonant moves only the parameters its coarticulation function binds. /k/ binds
// none, so /aka/ is the bare vowel-to-vowel movement whatever w_c is; /p/ binds LA and JA, so
// /ipy/ and /iky/ differ in LA and JA only.
TEST(OhmanSpeaker, ConsonantMovesOnlyTheParametersItsCoarticulationFunctionBinds) {
  const Fixture& fx = TheFixture();
  Speaker s = ShippedSpeaker("spk_ohman.yaml", SpeakerModel::kOhman, Strategy::kLookAhead);
  ArticulationOptions options;
  options.variability = false;
  const std::vector<double> d = {0.3, 0.2, 0.09, 0.2, 0.3};
  const auto aka = Articulate(fx.Timed({"_", "a", "k", "a", "_"}, d), s, options, 1).params;
  Speaker unbound = s;
  unbound.ohman.coarticulation = {0.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(aka.values,
            Articulate(fx.Timed({"_", "a", "k", "a", "_"}, d), unbound, options, 1).params.values);
  const auto ipy = Articulate(fx.Timed({"_", "i", "p", "y", "_"}, d), s, options, 1).params;
  const auto iky = Articulate(fx.Timed({"_", "i", "k", "y", "_"}, d), s, options, 1).params;
  EXPECT_EQ(ipy.values.col(kPR), iky.values.col(kPR));
  EXPECT_GT((ipy.values.col(kLA) - iky.values.col(kLA)).cwiseAbs().maxCoeff(), 2.0);
  EXPECT_GT((ipy.values.col(kJA) - iky.values.col(kJA)).cwiseAbs().maxCoeff(), 0.2);
  // ST: only through the shared ST-PR coupling, and PR is the same.
  EXPECT_EQ(ipy.values.col(kST), iky.values.col(kST));
}

// Öhman against ta: a consonant that binds a parameter partly (w_c < 1) pulls it only part of
// the way from the vowel movement, however long it lasts (s = v + w_c (c - v)); ta's gesture
// reaches the consonant's own target.
TEST(OhmanSpeaker, PartialBindingStopsShortOfTheConsonantTargetWhereTaReachesIt) {
  const Fixture& fx = TheFixture();
  const Speaker oh = ShippedSpeaker("spk_ohman.yaml", SpeakerModel::kOhman, Strategy::kLookAhead);
  Speaker ta = oh;
  ta.model = SpeakerModel::kTargetApproximation;
  ArticulationOptions options;
  options.variability = false;
  const auto segs = fx.Timed({"_", "a", "t", "a", "_"}, {0.3, 0.25, 0.4, 0.25, 0.3});
  const double mid = 0.5 * (segs[2].start_s + segs[2].end_s);
  const auto p_oh = Articulate(segs, oh, options, 1).params;
  const auto p_ta = Articulate(segs, ta, options, 1).params;
  const double vowel = oh.Targets(segs[1].phone)[kJA].value_mm;
  const double consonant = oh.Targets(segs[2].phone)[kJA].value_mm;
  const double w = oh.ohman.coarticulation[kJA];
  EXPECT_NEAR(p_oh.values(FrameAt(p_oh, mid), kJA), vowel + w * (consonant - vowel), 0.3);
  EXPECT_NEAR(p_ta.values(FrameAt(p_ta, mid), kJA), consonant, 0.3);
}

// Gestural: no active gesture, the neutral attractor. Time-locked, a long stretch of labially
// neutral /k/ after /a/ lets every tract variable relax towards rest (and the jaw's return
// closes the lips with it), where ta holds the /a/ target until the next gesture.
TEST(GesturalSpeaker, NeutralAttractorRelaxesTowardsRestWhereTaHoldsTheTarget) {
  const Fixture& fx = TheFixture();
  const Speaker gs =
      ShippedSpeaker("spk_gestural.yaml", SpeakerModel::kGestural, Strategy::kTimeLocked);
  Speaker ta = gs;
  ta.model = SpeakerModel::kTargetApproximation;
  ArticulationOptions options;
  options.variability = false;
  const auto segs = fx.Timed({"_", "a", "k", "k", "k", "k", "a", "_"},
                             {0.3, 0.25, 0.15, 0.15, 0.15, 0.15, 0.25, 0.3});
  const double late = segs[5].start_s;  // 450 ms into the neutral stretch
  const auto p_gs = Articulate(segs, gs, options, 1).params;
  const auto p_ta = Articulate(segs, ta, options, 1).params;
  const double open_la = gs.Targets(segs[1].phone)[kLA].value_mm;
  const double open_ja = gs.Targets(segs[1].phone)[kJA].value_mm;
  EXPECT_NEAR(p_ta.values(FrameAt(p_ta, late), kLA), open_la, 0.3);
  EXPECT_NEAR(p_ta.values(FrameAt(p_ta, late), kJA), open_ja, 0.3);
  // Relaxed at least a third of the way to rest.
  EXPECT_LT(p_gs.values(FrameAt(p_gs, late), kLA), open_la - (open_la - gs.rest_mm[kLA]) / 3.0);
  EXPECT_LT(p_gs.values(FrameAt(p_gs, late), kJA), open_ja - (open_ja - gs.rest_mm[kJA]) / 3.0);
}

// Gestural: jaw and lips are one structure. When a bilabial closes the lips with the jaw held
// open by a strong jaw gesture, the lips do the closing: the closure is reached, and the jaw
// stays where its gesture holds it.
TEST(GesturalSpeaker, LipsCompensateForAnOpenJawAtClosure) {
  const Fixture& fx = TheFixture();
  Speaker gs = ShippedSpeaker("spk_gestural.yaml", SpeakerModel::kGestural, Strategy::kLookAhead);
  gs.consonant_ja_mm = 9.0;  // the bilabial's own jaw target: open
  ArticulationOptions options;
  options.variability = false;
  const auto segs = fx.Timed({"_", "a", "p", "a", "_"}, {0.3, 0.2, 0.15, 0.2, 0.3});
  const auto p = Articulate(segs, gs, options, 1).params;
  const Eigen::Index mid = FrameAt(p, 0.5 * (segs[2].start_s + segs[2].end_s));
  EXPECT_DOUBLE_EQ(p.values(mid, kLA), gs.closure_mm);
  EXPECT_GT(p.values(mid, kJA), 8.0);
  // The gestures the score lists: the bilabial's on LA, stronger than the vowels'.
  const Articulation a = Articulate(segs, gs, options, 1);
  double bilabial_weight = 0.0, vowel_weight = 0.0;
  for (const Gesture& g : a.gestures[kLA]) {
    (g.segment == 2 ? bilabial_weight : vowel_weight) = g.weight;
  }
  EXPECT_GT(bilabial_weight, vowel_weight);
}

TEST(SpeakerModel, NamesRoundTripAndTheSpeakerFileSelectsTheModel) {
  for (SpeakerModel m :
       {SpeakerModel::kTargetApproximation, SpeakerModel::kOhman, SpeakerModel::kGestural}) {
    SpeakerModel back;
    ASSERT_TRUE(ParseSpeakerModel(SpeakerModelName(m), &back));
    EXPECT_EQ(back, m);
  }
  SpeakerModel unused;
  EXPECT_FALSE(ParseSpeakerModel("dominance", &unused));
  EXPECT_EQ(LoadSpeaker(DataFile("speakers/spk_ohman.yaml")).model, SpeakerModel::kOhman);
  EXPECT_EQ(LoadSpeaker(DataFile("speakers/spk_gestural.yaml")).model, SpeakerModel::kGestural);
  EXPECT_EQ(LoadSpeaker(DataFile("speakers/spk_lookahead.yaml")).model,
            SpeakerModel::kTargetApproximation);
  // The Öhman speaker's markers meet at closure: its LA values moved with them.
  const Speaker oh = LoadSpeaker(DataFile("speakers/spk_ohman.yaml"));
  EXPECT_DOUBLE_EQ(oh.closure_mm, 0.0);
  EXPECT_DOUBLE_EQ(oh.vowel_la_mm[6], 20.5 - 4.0);
}

TEST(SpeakerModel, MarkerDistanceAtClosureMovesEveryLaValueAndKeepsTheGaps) {
  Speaker s;
  const Speaker before = s;
  s.SetMarkerDistanceAtClosure(10.0);
  EXPECT_DOUBLE_EQ(s.closure_mm, 10.0);
  EXPECT_DOUBLE_EQ(s.rest_mm[kLA] - s.closure_mm, before.rest_mm[kLA] - before.closure_mm);
  EXPECT_DOUBLE_EQ(s.vowel_la_mm[3] - s.closure_mm, before.vowel_la_mm[3] - before.closure_mm);
  EXPECT_NO_THROW(s.Validate("shifted"));
  const auto segs = TheFixture().Timed({"_", "a", "p", "a", "_"}, {0.3, 0.2, 0.1, 0.2, 0.3});
  for (SpeakerModel m :
       {SpeakerModel::kTargetApproximation, SpeakerModel::kOhman, SpeakerModel::kGestural}) {
    Speaker a = before, b = s;
    a.model = b.model = m;
    const auto pa = Articulate(segs, a, ArticulationOptions(), 3).params;
    const auto pb = Articulate(segs, b, ArticulationOptions(), 3).params;
    EXPECT_LT((pb.values.col(kLA).array() - pa.values.col(kLA).array() - 6.0).abs().maxCoeff(),
              1e-9)
        << SpeakerModelName(m);
    EXPECT_EQ(pa.values.col(kPR), pb.values.col(kPR)) << SpeakerModelName(m);
  }
}

TEST(SpeakerModel, BadModelAndSectionsNameTheFileAndKey) {
  try {
    ParseSpeaker("model: sigmoid\n", "bad.yaml");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml: line 1 (model): unknown model 'sigmoid'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseSpeaker("ohman:\n  coarticulation: {LA: 2}\n", "bad.yaml"), DataError);
  EXPECT_THROW(ParseSpeaker("gestural:\n  jaw_weight: -1\n", "bad.yaml"), DataError);
  EXPECT_THROW(ParseSpeaker("lip_markers: {distance_at_closure_mm: -2}\n", "bad.yaml"), DataError);
}

// ta's output is the same, bit for bit, as before the other models existed: a checksum of the
// trajectories of the three shipped ta speakers on fixed utterances, with variability, taken
// from the code before this change.
TEST(SpeakerModel, TargetApproximationOutputIsUnchanged) {
  const Fixture& fx = TheFixture();
  const std::vector<std::vector<std::string>> utterances = {
      {"_", "a", "p", "a", "_"},
      {"_", "i", "k", "s", "t", "y", "_"},
      {"_", "u", "S", "i", "m", "o~", "_"},
      {"_", "a", "f", "w", "a", "l", "j", "e", "_"},
      {"_", "b", "o", "_", "Z", "H", "i", "_"}};
  std::string bytes;
  for (const char* file : {"spk_lookahead.yaml", "spk_timelocked.yaml", "spk_expansionist.yaml"}) {
    const Speaker speaker = LoadSpeaker(DataFile(std::string("speakers/") + file));
    for (std::size_t u = 0; u < utterances.size(); ++u) {
      std::vector<double> d;
      for (std::size_t i = 0; i < utterances[u].size(); ++i) d.push_back(0.06 + 0.013 * (i % 5));
      const Articulation a =
          Articulate(fx.Timed(utterances[u], d), speaker, ArticulationOptions(), 100 + u);
      const Eigen::MatrixXd& v = a.params.values;
      bytes.append(reinterpret_cast<const char*>(v.data()),
                   static_cast<std::size_t>(v.size()) * sizeof(double));
    }
  }
  EXPECT_EQ(Sha256OfString(bytes),
            "3e53a6fd220662af51287f3cd98e4d243f07e4fd8879ef9175ebc241c9cba2ef");
}

}  // namespace
}  // namespace labial::sim
