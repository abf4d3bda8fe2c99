#include "synthesis/synthesizer.h"

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "synthesis/trajectory_io.h"
#include "training/training.h"

namespace labial {
namespace {

// A hand-made reference set over the French inventory: ranges, isolated vowels, the prior's
// constraint table and per-phoneme statistics from simple targets.
class SynthesizerTest : public ::testing::Test {
 protected:
  SynthesizerTest() : inventory_(Inventory::Load("fr")) {
    refset_.ranges[0] = {true, 0.0, 20.0};
    refset_.ranges[1] = {true, -5.0, 5.0};
    refset_.ranges[2] = {true, -6.0, 6.0};
    refset_.ranges[3] = {true, 0.0, 15.0};
    AddVowel("a", {16.0, -2.0, 2.0, 12.0});
    AddVowel("i", {6.0, -3.0, 5.0, 3.0});
    AddVowel("u", {5.0, 4.0, -4.0, 3.0});
    AddVowel("y", {5.0, 3.0, -3.0, 2.0});
    AddVowel("E", {11.0, -2.5, 3.5, 7.5});  // halfway between a and i
    refset_.constraints = PriorConstraintTable(inventory_);
    for (const auto& [symbol, v] : refset_.vowels) {
      for (int p = 0; p < kNumLabialParams; ++p) AddStats(symbol, p, v.mean_mm[p]);
    }
    for (const char* c : {"p", "b", "m"}) AddStats(c, 0, 0.0);
    AddStats("t", 0, 8.0);
    AddStats("k", 0, 9.0);
  }
  void AddVowel(const std::string& s, std::array<double, 4> values) {
    VowelReference v;
    v.phoneme = s;
    v.mean_mm = values;
    v.count = 1;
    refset_.vowels[s] = v;
  }
  void AddStats(const std::string& s, int param, double value) {
    PhonemeStats st;
    st.phoneme = s;
    st.param = static_cast<LabialParam>(param);
    st.all.count = 5;
    st.all.centre_mean_mm = st.all.mean_mm = value;
    st.all.min_mm = st.all.max_mm = value;
    refset_.phoneme_stats.push_back(st);
  }
  // /a p a/ whose LA references, recorded in other contexts, disagree by 3 mm at the centre of
  // /p/ (0.2 s): /a p/ ends at 3 mm, /p a/ starts at 0 mm.
  PhoneSequence JumpAtP() {
    AddSigmoid(LabialParam::kLA, "a p", 18.0, 3.0, 80.0, 0.0, 0.0, 0.0);
    AddSigmoid(LabialParam::kLA, "p a", 0.0, 16.0, 80.0, 0.0, 0.0, 0.0);
    return Phones({{"a", 0.15}, {"p", 0.1}, {"a", 0.15}});
  }
  void AddSigmoid(LabialParam param, const std::string& phonemes, double vi, double vf,
                  double c = 60.0, double fraction = 0.5, double offset = 0.0, double gap = 0.05) {
    ReferenceSigmoid r;
    r.key.param = param;
    std::string word;
    for (char ch : phonemes + " ") {
      if (ch == ' ') {
        if (!word.empty()) r.key.phonemes.push_back(word);
        word.clear();
      } else {
        word += ch;
      }
    }
    r.vi = vi;
    r.vf = vf;
    r.c = c;
    r.t0 = RelativeT0{fraction, offset, gap};
    r.source_items = {"test"};
    refset_.sigmoids[r.key] = r;
  }
  PhoneSequence Phones(const std::vector<std::pair<std::string, double>>& list) {
    PhoneSequence seq;
    seq.language = "fr";
    double t = 0.0;
    for (const auto& [symbol, duration] : list) {
      Phone p;
      p.start_s = t;
      p.end_s = t + duration;
      p.pause = symbol == "_";
      p.symbol = symbol;
      seq.phones.push_back(p);
      t += duration;
    }
    return seq;
  }
  static double At(const ParamTracks& tracks, LabialParam param, double t) {
    const auto f = static_cast<Eigen::Index>(std::lround((t - tracks.start_s) * tracks.rate_hz));
    return tracks.values(f, static_cast<int>(param));
  }

  Inventory inventory_;
  ReferenceSet refset_;
};

TEST_F(SynthesizerTest, DefaultOptionsAreValid) {
  EXPECT_TRUE(SynthesisOptions().Check());
  SynthesisOptions bad;
  bad.rate_hz = 0.0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(Synthesizer(refset_, inventory_, bad), UsageError);
}

TEST(Barycentric, WeightsReproduceAVowelInsideTheSimplex) {
  const std::vector<std::array<double, 4>> anchors = {
      {16, -2, 2, 12}, {6, -3, 5, 3}, {5, 4, -4, 3}, {5, 3, -3, 2}};
  const std::array<double, 4> scale = {20, 10, 12, 15};
  std::vector<double> w = BarycentricWeights({11, -2.5, 3.5, 7.5}, anchors, scale);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_NEAR(w[0], 0.5, 1e-9);
  EXPECT_NEAR(w[1], 0.5, 1e-9);
  EXPECT_NEAR(w[2] + w[3], 0.0, 1e-9);
  w = BarycentricWeights(anchors[2], anchors, scale);
  EXPECT_NEAR(w[2], 1.0, 1e-9);
  // Outside the simplex: weights stay non-negative and sum to 1 (the nearest convex combination).
  w = BarycentricWeights({30, -2, 2, 20}, anchors, scale);
  double sum = 0.0;
  for (double x : w) {
    EXPECT_GE(x, 0.0);
    sum += x;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR(w[0], 1.0, 1e-9);
}

TEST_F(SynthesizerTest, ResolveRetrievesRecordedKeys) {
  AddSigmoid(LabialParam::kLA, "a p", 15.0, 0.5);
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kLA, {"a", "p"}});
  EXPECT_EQ(r.source, SigmoidSource::kRecorded);
  EXPECT_DOUBLE_EQ(r.reference.vi, 15.0);
}

TEST_F(SynthesizerTest, MissingVowelIsBarycentricCombination) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 1.0);
  AddSigmoid(LabialParam::kLA, "i p", 6.0, 0.0);
  AddSigmoid(LabialParam::kLA, "u p", 5.0, 0.0);
  AddSigmoid(LabialParam::kLA, "y p", 5.0, 0.0);
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kLA, {"E", "p"}});
  EXPECT_EQ(r.source, SigmoidSource::kVowelCompletion) << r.detail;
  EXPECT_NEAR(r.reference.vi, 11.0, 1e-6);  // 0.5 a + 0.5 i
  EXPECT_NEAR(r.reference.vf, 0.5, 1e-6);
  EXPECT_NE(r.detail.find("LA:a p"), std::string::npos);
}

TEST_F(SynthesizerTest, BothVowelsMissingCompletesInTwoSteps) {
  const std::vector<std::string> anchors = {"a", "i", "u", "y"};
  for (const std::string& v1 : anchors) {
    for (const std::string& v2 : anchors) {
      AddSigmoid(LabialParam::kPR, v1 + " k " + v2, refset_.vowels[v1].mean_mm[1],
                 refset_.vowels[v2].mean_mm[1]);
    }
  }
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kPR, {"E", "k", "E"}});
  EXPECT_EQ(r.source, SigmoidSource::kVowelCompletion);
  EXPECT_NEAR(r.reference.vi, -2.5, 1e-6);
  EXPECT_NEAR(r.reference.vf, -2.5, 1e-6);
}

TEST_F(SynthesizerTest, MissingClusterOverlapsItsConsonants) {
  AddSigmoid(LabialParam::kPR, "i k y", -3.0, 3.0, 40.0, 0.6);
  AddSigmoid(LabialParam::kPR, "i t y", -3.0, 2.0, 80.0, 0.2);
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kPR, {"i", "k", "t", "y"}});
  EXPECT_EQ(r.source, SigmoidSource::kClusterCompletion);
  EXPECT_NEAR(r.reference.vf, 2.5, 1e-9);
  EXPECT_NEAR(r.reference.c, 60.0, 1e-9);
  EXPECT_NEAR(r.reference.t0.t0_fraction, 0.4, 1e-9);
}

TEST_F(SynthesizerTest, UncompletableKeyFallsBackToStatisticsAndSaysWhere) {
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kLA, {"p", "m"}});
  EXPECT_EQ(r.source, SigmoidSource::kFallback);
  EXPECT_DOUBLE_EQ(r.reference.vi, 0.0);
  const SynthesisResult result =
      synth.Synthesize(Phones({{"a", 0.1}, {"p", 0.08}, {"m", 0.08}, {"a", 0.1}}));
  bool reported = false;
  for (const std::string& line : result.fallbacks) {
    reported = reported || line.find("LA:p m") != std::string::npos;
  }
  EXPECT_TRUE(reported);
  bool found = false;
  for (const TransitionProvenance& t : result.transitions) {
    if (t.key == "LA:p m") {
      found = true;
      EXPECT_EQ(t.source, SigmoidSource::kFallback);
      EXPECT_EQ(t.first_phone, 1u);
      EXPECT_EQ(t.last_phone, 2u);
    }
  }
  EXPECT_TRUE(found);
}

// A fallback takes the speaker's typical dynamics for its kind of transition: the medians of the
// recorded references' rate and t0 (adjacent constraining phonemes here: the offset), not a
// fixed rate.
TEST_F(SynthesizerTest, FallbackTakesTheSpeakersTypicalDynamics) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.0, 90.0, 0.5, 0.010, 0.0);
  AddSigmoid(LabialParam::kLA, "i p", 6.0, 0.0, 70.0, 0.5, 0.020, 0.0);
  AddSigmoid(LabialParam::kLA, "u p", 5.0, 0.0, 110.0, 0.5, 0.030, 0.0);
  AddSigmoid(LabialParam::kLA, "a t a", 16.0, 16.0, 20.0, 0.3, 0.0, 0.05);  // another kind
  const Synthesizer synth(refset_, inventory_);
  const ResolvedSigmoid r = synth.Resolve({LabialParam::kLA, {"p", "m"}});
  ASSERT_EQ(r.source, SigmoidSource::kFallback);
  EXPECT_DOUBLE_EQ(r.reference.c, 90.0);
  EXPECT_DOUBLE_EQ(r.reference.t0.t0_offset_s, 0.020);
  // A kind the set has no reference of: the options' rate.
  const ResolvedSigmoid pause = synth.Resolve({LabialParam::kLA, {"m", "_"}});
  ASSERT_EQ(pause.source, SigmoidSource::kFallback);
  EXPECT_DOUBLE_EQ(pause.reference.c, SynthesisOptions().fallback_rate_per_s);
  // A recorded pause transition is retrieved like any other.
  AddSigmoid(LabialParam::kLA, "m _", 0.0, 5.0, 30.0, 0.5, 0.04, 0.0);
  const Synthesizer with_pause(refset_, inventory_);
  EXPECT_EQ(with_pause.Resolve({LabialParam::kLA, {"m", "_"}}).source, SigmoidSource::kRecorded);
}

// A transition completed from its constraining ends' V1 V2 (recorded adjacent, without the gap)
// takes V1 V2's values and the t0 of the speaker's recorded transitions of its kind: a return to
// rest after a neutral consonant where the speaker's V C _ references place it (after the pause
// starts here), not the V _ offset from the vowel's end; the transitions leaving rest, another
// kind, do not count, nor, into a consonant, those into vowels.
TEST_F(SynthesizerTest, AVowelToVowelCompletionIsTimedAsTheTransitionsOfItsKind) {
  AddSigmoid(LabialParam::kLA, "a _", 16.0, 1.5, 30.0, 0.5, 0.02, 0.0);
  const PhoneSequence seq = Phones({{"a", 0.1}, {"s", 0.1}, {"_", 0.3}});
  const auto t0 = [&](const Synthesizer& synth) {
    for (const TransitionProvenance& t : synth.Synthesize(seq).transitions) {
      if (t.key == "LA:a s _") {
        EXPECT_EQ(t.source, SigmoidSource::kVowelToVowel);
        EXPECT_EQ(t.detail, "LA:a _");
        EXPECT_DOUBLE_EQ(t.sigmoid.vi, 16.0);
        EXPECT_DOUBLE_EQ(t.sigmoid.vf, 1.5);
        return t.sigmoid.t0;
      }
    }
    ADD_FAILURE() << "no LA:a s _ transition";
    return 0.0;
  };
  // No recorded transition of the kind: V1 V2's offset after /a/.
  EXPECT_NEAR(t0(Synthesizer(refset_, inventory_)), 0.12, 1e-12);
  for (const auto& [key, fraction] : std::vector<std::pair<std::string, double>>{
           {"_ s a", 0.2}, {"_ k i", 0.3}, {"_ t u", 0.25}, {"_ f a", 0.2}}) {
    AddSigmoid(LabialParam::kLA, key, 1.5, 10.0, 30.0, fraction, 0.0, 0.1);
  }
  EXPECT_NEAR(t0(Synthesizer(refset_, inventory_)), 0.12, 1e-12);
  AddSigmoid(LabialParam::kLA, "i s _", 6.0, 1.5, 30.0, 1.1, 0.11, 0.12);
  AddSigmoid(LabialParam::kLA, "u k _", 5.0, 1.5, 30.0, 1.2, 0.12, 0.1);
  AddSigmoid(LabialParam::kLA, "y t _", 5.0, 1.5, 30.0, 1.3, 0.13, 0.08);
  // The median fraction 1.2 of the median gap 0.1 s: 0.02 s after the pause starts.
  EXPECT_NEAR(t0(Synthesizer(refset_, inventory_)), 0.22, 1e-12);
  // Into a consonant's constraint, the transitions into consonants count, once there are three,
  // not those into vowels (the coarse kind, every transition with one phoneme inside: 0.8).
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.0, 60.0, 0.5, 0.01, 0.0);
  AddSigmoid(LabialParam::kLA, "i s u", 6.0, 5.0, 30.0, 0.8, 0.08, 0.1);
  AddSigmoid(LabialParam::kLA, "e t a", 9.0, 16.0, 30.0, 0.9, 0.09, 0.1);
  AddSigmoid(LabialParam::kLA, "i t p", 6.0, 0.0, 30.0, 0.1, 0.01, 0.1);
  const ResolvedSigmoid one =
      Synthesizer(refset_, inventory_).Resolve({LabialParam::kLA, {"a", "s", "p"}});
  EXPECT_DOUBLE_EQ(one.reference.t0.t0_fraction, 0.8);  // one of its kind: the coarse kind's
  AddSigmoid(LabialParam::kLA, "u k b", 5.0, 0.0, 30.0, 0.05, 0.01, 0.1);
  AddSigmoid(LabialParam::kLA, "y t m", 5.0, 0.0, 30.0, 0.15, 0.01, 0.1);
  const ResolvedSigmoid closing =
      Synthesizer(refset_, inventory_).Resolve({LabialParam::kLA, {"a", "s", "p"}});
  ASSERT_EQ(closing.source, SigmoidSource::kVowelToVowel);
  EXPECT_DOUBLE_EQ(closing.reference.t0.t0_fraction, 0.1);
  // A fallback leaving rest takes the leaving transitions' timing (median fraction 0.25).
  const ResolvedSigmoid leaving =
      Synthesizer(refset_, inventory_).Resolve({LabialParam::kLA, {"_", "f", "p"}});
  ASSERT_EQ(leaving.source, SigmoidSource::kFallback);
  EXPECT_DOUBLE_EQ(leaving.reference.t0.t0_fraction, 0.25);
}

TEST_F(SynthesizerTest, TemporalAdaptationKeepsTheRelativeCentre) {
  AddSigmoid(LabialParam::kPR, "i k y", -3.0, 3.0, 50.0, 0.25, 0.01, 0.06);
  const Synthesizer synth(refset_, inventory_);
  // /i/ ends at 0.1, /k/ lasts 0.2 s here (0.06 s in training): t0 = 0.1 + 0.25 * 0.2.
  const SynthesisResult r = synth.Synthesize(Phones({{"i", 0.1}, {"k", 0.2}, {"y", 0.1}}));
  bool found = false;
  for (const TransitionProvenance& t : r.transitions) {
    if (t.key != "PR:i k y") continue;
    found = true;
    EXPECT_EQ(t.source, SigmoidSource::kRecorded);
    EXPECT_NEAR(t.sigmoid.t0, 0.15, 1e-12);
    EXPECT_NEAR(t.t_min_s, 0.05, 1e-12);
    EXPECT_NEAR(t.t_max_s, 0.35, 1e-12);
  }
  EXPECT_TRUE(found);
}

TEST_F(SynthesizerTest, BilabialClosesAndOutputCoversTheSequence) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.0, 80.0, 0.0, 0.0, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", 0.0, 16.0, 80.0, 0.0, 0.0, 0.0);
  const Synthesizer synth(refset_, inventory_);
  const SynthesisResult r = synth.Synthesize(Phones({{"a", 0.15}, {"p", 0.1}, {"a", 0.15}}));
  EXPECT_EQ(r.tracks.num_frames(), 49u);  // 0.4 s at 120 Hz, both ends
  EXPECT_DOUBLE_EQ(r.tracks.rate_hz, 120.0);
  for (Eigen::Index f = 0; f < r.tracks.values.rows(); ++f) {
    for (int p = 0; p < 4; ++p) ASSERT_TRUE(std::isfinite(r.tracks.values(f, p)));
  }
  EXPECT_LT(At(r.tracks, LabialParam::kLA, 0.2), 1.0);
  EXPECT_GT(At(r.tracks, LabialParam::kLA, 0.075), 14.0);
  EXPECT_GT(At(r.tracks, LabialParam::kLA, 0.325), 14.0);
  EXPECT_FALSE(r.units.empty());
  EXPECT_EQ(r.units.front().kind, "VCV");
}

// A set trained with lags (ReferenceSet::lag_s) places each parameter's sigmoids that much
// later: the trajectory is the unlagged one delayed by the lag, parameter by parameter.
TEST_F(SynthesizerTest, EachParameterIsDelayedByItsLag) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.0, 80.0, 0.0, 0.01, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", 0.0, 16.0, 80.0, 0.0, 0.01, 0.0);
  AddSigmoid(LabialParam::kPR, "a p u", -2.0, 4.0, 50.0, 0.6, 0.0, 0.1);
  // A leading pause longer than pause_reach_s: its anchor moves with its end.
  const PhoneSequence phones = Phones(
      {{"_", 0.8}, {"a", 0.15}, {"p", 0.1}, {"a", 0.12}, {"p", 0.08}, {"u", 0.2}, {"_", 0.3}});
  const SynthesisResult plain = Synthesizer(refset_, inventory_).Synthesize(phones);
  // Multiples of the knot spacing (10 ms) and of the frame (1/120 s): the same knots and frames.
  refset_.lag_s = {0.05, 0.1, 0.0, 0.05};
  const SynthesisResult late = Synthesizer(refset_, inventory_).Synthesize(phones);
  ASSERT_EQ(late.tracks.num_frames(), plain.tracks.num_frames());
  const Eigen::Index frames = late.tracks.values.rows();
  for (int p = 0; p < kNumLabialParams; ++p) {
    const auto shift = static_cast<Eigen::Index>(std::lround(refset_.lag_s[p] * 120.0));
    double largest_step = 0.0;
    for (Eigen::Index f = shift; f < frames; ++f) {
      ASSERT_NEAR(late.tracks.values(f, p), plain.tracks.values(f - shift, p), 1e-9)
          << LabialParamName(static_cast<LabialParam>(p)) << " frame " << f;
      if (f > 0) {
        largest_step = std::max(
            largest_step, std::abs(plain.tracks.values(f, p) - plain.tracks.values(f - 1, p)));
      }
    }
    // The comparison is of movements, not of flat lines.
    if (p < 2) {
      EXPECT_GT(largest_step, 0.1);
    }
  }
  for (std::size_t k = 0; k < late.transitions.size(); ++k) {
    const int p = static_cast<int>(late.transitions[k].param);
    EXPECT_NEAR(late.transitions[k].t_max_s, plain.transitions[k].t_max_s + refset_.lag_s[p],
                1e-12);
  }
}

// A sigmoid into /p/ whose asymptote lies beyond contact (a virtual target) makes LA go below the
// closure; with the speaker's closure measured in the set, lip contact stops it there.
TEST_F(SynthesizerTest, LipContactStopsLaAtTheSpeakersClosure) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, -4.0, 80.0, 0.0, 0.0, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", -4.0, 16.0, 80.0, 0.0, 0.0, 0.0);
  const PhoneSequence phones = Phones({{"a", 0.15}, {"p", 0.12}, {"a", 0.15}});
  SynthesisOptions options;
  options.amplitude_adaptation = false;  // the sigmoids as recorded, beyond contact
  const double free_min =
      Synthesizer(refset_, inventory_, options).Synthesize(phones).tracks.values.col(0).minCoeff();
  EXPECT_LT(free_min, -3.0);
  refset_.closure.la_mm = 0.5;
  refset_.closure.segments = 3;
  for (const bool adaptation : {false, true}) {
    options.amplitude_adaptation = adaptation;
    const SynthesisResult r = Synthesizer(refset_, inventory_, options).Synthesize(phones);
    EXPECT_GE(r.tracks.values.col(0).minCoeff(), 0.5) << adaptation;
    EXPECT_NEAR(At(r.tracks, LabialParam::kLA, 0.21), 0.5, 1e-9) << adaptation;  // at contact
    EXPECT_GT(At(r.tracks, LabialParam::kLA, 0.075), 14.0) << adaptation;  // the vowels untouched
    // The virtual trajectory passes contact; the stopped one is it, frame by frame, at least the
    // closure (what auto's blends rely on: synthesis/model_choice.h).
    SynthesisOptions free = options;
    free.stop_at_lip_contact = false;
    const ParamTracks v = Synthesizer(refset_, inventory_, free).Synthesize(phones).tracks;
    EXPECT_LT(v.values.col(0).minCoeff(), 0.4) << adaptation;  // beyond the 0.5 mm contact
    for (Eigen::Index f = 0; f < v.values.rows(); ++f) {
      EXPECT_EQ(r.tracks.values(f, 0), std::max(v.values(f, 0), 0.5)) << f;
    }
  }
}

// The references into and out of /p/ aim 4.5 mm beyond contact (virtual, as training with lip
// contact fits them). For such a set, Eq. 2 takes the speaker's closure as a limit and leaves that
// depth: the closure is held as recorded. For a set fitted as measured, /p/'s target (the closure)
// pulls the sigmoids up by the depth, and the lips part sooner.
TEST_F(SynthesizerTest, AClosuresTargetIsALimitTheVirtualMovementPasses) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, -4.0, 80.0, 0.0, 0.0, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", -4.0, 16.0, 80.0, 0.0, 0.0, 0.0);
  const PhoneSequence phones = Phones({{"a", 0.15}, {"p", 0.12}, {"a", 0.15}});
  refset_.closure.la_mm = 0.5;
  refset_.closure.segments = 3;
  const SynthesisResult pulled = Synthesizer(refset_, inventory_).Synthesize(phones);
  refset_.metadata.training_options["lip_contact"] = "true";
  const SynthesisResult held = Synthesizer(refset_, inventory_).Synthesize(phones);
  for (const TransitionProvenance& t : held.transitions) {
    if (t.param == LabialParam::kLA) {
      EXPECT_LT(std::abs(t.shift_mm), 0.1) << t.key;  // the vowels' pull only
    }
  }
  double pulled_up = 0.0;
  for (const TransitionProvenance& t : pulled.transitions) {
    if (t.param == LabialParam::kLA) pulled_up = std::max(pulled_up, t.shift_mm);
  }
  EXPECT_GT(pulled_up, 1.0);
  // Frames within 1 mm of the closure: more of them when the depth is kept.
  auto closed = [](const ParamTracks& tr, double closure) {
    int n = 0;
    for (Eigen::Index f = 0; f < tr.values.rows(); ++f) n += tr.values(f, 0) <= closure + 1.0;
    return n;
  };
  EXPECT_GT(closed(held.tracks, 0.5), closed(pulled.tracks, 0.5));
}

// The lips meet for the time training measured around a bilabial: here from 20 ms before /p/
// starts to 30 ms after it ends (by its neighbours' classes), when the sigmoids alone would only
// touch the closure at the centre of /p/. Around the contact LA approaches and leaves the closure
// no faster than the speaker's lips (200 and 150 mm/s here); the other parameters and the frames
// far from it do not change.
TEST_F(SynthesizerTest, TheLipsMeetForTheContactTimingTrainingMeasured) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.5, 40.0, 0.0, 0.0, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", 0.5, 16.0, 40.0, 0.0, 0.0, 0.0);
  const PhoneSequence phones = Phones({{"a", 0.2}, {"p", 0.1}, {"a", 0.2}});
  refset_.closure.la_mm = 0.5;
  refset_.closure.segments = 3;
  const SynthesisResult free = Synthesizer(refset_, inventory_).Synthesize(phones);
  ContactTiming& timing = refset_.closure.timing;
  timing.onset = {{"*", {-0.01, 3}}, {"*vowel", {-0.02, 3}}};
  timing.release = {{"*", {0.0, 3}}, {"*vowel", {0.03, 3}}};
  timing.closing_mm_per_s = 200.0;
  timing.opening_mm_per_s = 150.0;
  const SynthesisResult met = Synthesizer(refset_, inventory_).Synthesize(phones);
  const double from = phones.phones[1].start_s - 0.02, to = phones.phones[1].end_s + 0.03;
  const ParamTracks& a = free.tracks;
  const ParamTracks& b = met.tracks;
  ASSERT_EQ(a.num_frames(), b.num_frames());
  std::size_t held = 0, opened = 0, slowed = 0, unchanged = 0;
  double speed_a = 0.0, speed_b = 0.0;
  for (std::size_t f = 0; f < b.num_frames(); ++f) {
    const Eigen::Index i = static_cast<Eigen::Index>(f);
    const double t = b.time(f), va = a.values(i, 0), vb = b.values(i, 0);
    if (t >= from && t <= to) {
      EXPECT_EQ(vb, 0.5) << t;
      ++held;
      opened += va > 1.5;
    } else {
      const double bound = 0.5 + (t < from ? 200.0 * (from - t) : 150.0 * (t - to));
      EXPECT_EQ(vb, std::min(va, bound)) << t;
      slowed += va > bound;
      unchanged += vb == va;
    }
    for (int p = 1; p < kNumLabialParams; ++p) EXPECT_EQ(b.values(i, p), a.values(i, p));
    if (f > 0) {
      speed_a = std::max(speed_a, std::abs(va - a.values(i - 1, 0)) * 120.0);
      speed_b = std::max(speed_b, std::abs(vb - b.values(i - 1, 0)) * 120.0);
    }
  }
  // The contact is in the result and in the provenance.
  ASSERT_EQ(met.contacts.size(), 1u);
  EXPECT_EQ(met.contacts[0].phone, 1u);
  EXPECT_NEAR(met.contacts[0].start_s, from, 1e-12);
  EXPECT_NEAR(met.contacts[0].end_s, to, 1e-12);
  EXPECT_NE(ProvenanceCsv(met).find("LA,1,1,LA:p,contact,"), std::string::npos)
      << ProvenanceCsv(met);
  EXPECT_TRUE(free.contacts.empty());
  EXPECT_GE(held, 17u);   // 150 ms at 120 Hz
  EXPECT_GT(opened, 4u);  // the sigmoids alone open the lips within the contact
  EXPECT_GT(slowed, 2u);
  EXPECT_GT(unchanged, 20u);
  // No snap: no faster than the sigmoids or the speaker's lips.
  EXPECT_LE(speed_b, std::max(speed_a, 200.0) + 1e-9);
}

// A bilabial shorter than the speaker's contact offsets (trained on long ones: the lips meet
// 40 ms after the start and part 40 ms before the end), as a text-to-speech timing gives: the
// lips touch once, midway between the onset and the release, inside the phone, not 20 ms after
// it at the onset; a long one keeps its contact as measured.
TEST(ContactHolds, ABilabialTooShortForItsOffsetsIsTouchedMidway) {
  const Inventory inventory = Inventory::Load("fr");
  ClosureMeasure closure;
  closure.la_mm = 1.0;
  closure.timing.onset = {{"*", {0.04, 5}}};
  closure.timing.release = {{"*", {-0.04, 5}}};
  closure.timing.closing_mm_per_s = closure.timing.opening_mm_per_s = 200.0;
  PhoneSequence phones;
  double t = 0.0;
  for (const auto& [symbol, d] : std::vector<std::pair<const char*, double>>{
           {"a", 0.15}, {"p", 0.02}, {"a", 0.15}, {"m", 0.12}, {"a", 0.15}}) {
    Phone p;
    p.symbol = symbol;
    p.start_s = t;
    p.end_s = t += d;
    phones.phones.push_back(p);
  }
  // Each hold's start and end, s.
  const auto expect_holds = [&](std::vector<std::pair<double, double>> expected) {
    const std::vector<ContactHold> holds = ContactHolds(closure, phones, inventory);
    ASSERT_EQ(holds.size(), expected.size());
    for (std::size_t i = 0; i < holds.size(); ++i) {
      EXPECT_NEAR(holds[i].start_s, expected[i].first, 1e-12) << holds[i].symbol;
      EXPECT_NEAR(holds[i].end_s, expected[i].second, 1e-12) << holds[i].symbol;
    }
  };
  // /p/ 0.15 .. 0.17: onset 0.19, release 0.13, touched at 0.16; /m/ 0.32 .. 0.44: 0.36 .. 0.40.
  expect_holds({{0.16, 0.16}, {0.36, 0.40}});
  // The set's margin widens each contact on both sides before the midway rule: /m/ 0.35 .. 0.41;
  // /p/ 0.18 .. 0.14 still inverted, touched at 0.16.
  closure.timing.margin_s = 0.01;
  expect_holds({{0.16, 0.16}, {0.35, 0.41}});
}

// ContactBounds answers in O(log n) what the least bound over every contact is, overlapping
// contacts (a contact that starts before an earlier one ends, one inside another) included.
TEST(ContactBounds, OpeningIsTheLeastBoundOverEveryContact) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> start(0.0, 3.0), length(0.0, 0.4);
  for (int round = 0; round < 20; ++round) {
    std::vector<ContactHold> holds(static_cast<std::size_t>(round % 7));
    for (ContactHold& h : holds) {
      h.start_s = start(rng);
      h.end_s = h.start_s + length(rng);
      h.closing_mm_per_s = 400.0;
      h.opening_mm_per_s = 250.0;
    }
    const ContactBounds bounds(holds);
    for (double t = -0.5; t < 4.0; t += 0.00731) {
      double least = std::numeric_limits<double>::infinity();
      for (const ContactHold& h : holds) {
        least = std::min(least, t < h.start_s ? 400.0 * (h.start_s - t)
                                : t > h.end_s ? 250.0 * (t - h.end_s)
                                              : 0.0);
      }
      ASSERT_EQ(bounds.Opening(t), least) << "round " << round << ", t " << t;
    }
  }
}

TEST_F(SynthesizerTest, AmplitudeAdaptationRemovesJunctionJumps) {
  // Recorded in other contexts: /a p/ ends at 3 mm, /p a/ starts at 0 mm, and /a/ here would
  // start 2 mm above its isolated value.
  const PhoneSequence seq = JumpAtP();
  SynthesisOptions hard;  // sigmoids switch at the centre: the adaptation alone at work
  hard.junction_blend = 0.0;
  const Synthesizer adapted(refset_, inventory_, hard);
  SynthesisOptions off = hard;
  off.amplitude_adaptation = false;
  const Synthesizer ablation(refset_, inventory_, off);
  const SynthesisResult with = adapted.Synthesize(seq);
  const SynthesisResult without = ablation.Synthesize(seq);
  EXPECT_LT(with.adaptation_final_cost, with.adaptation_initial_cost);
  EXPECT_DOUBLE_EQ(without.adaptation_final_cost, without.adaptation_initial_cost);
  // Just before the junction at the centre of /p/, /a p/ alone stays 3.6 mm open; adapted, it
  // closes, and the jump into /p a/ disappears.
  const double t = 0.2 - 1.0 / 120.0;
  EXPECT_GT(At(without.tracks, LabialParam::kLA, t), 2.5);
  EXPECT_LT(At(with.tracks, LabialParam::kLA, t), 1.0);
}

// What the adaptation leaves of a jump at a junction is cross-faded across the phoneme: no step
// between two frames, the value at the centre between the two sigmoids', and the phoneme's
// outer parts as before.
TEST_F(SynthesizerTest, JunctionBlendTurnsAJumpIntoAMovementWithinThePhoneme) {
  const PhoneSequence seq = JumpAtP();
  SynthesisOptions o;
  o.amplitude_adaptation = false;
  o.junction_blend = 0.0;
  const SynthesisResult hard = Synthesizer(refset_, inventory_, o).Synthesize(seq);
  o.junction_blend = 1.0;
  const SynthesisResult soft = Synthesizer(refset_, inventory_, o).Synthesize(seq);
  // The step between the two frames around the centre of /p/, where the sigmoids meet.
  auto step = [&](const ParamTracks& tr) {
    return std::abs(At(tr, LabialParam::kLA, 0.2) - At(tr, LabialParam::kLA, 0.2 - 1.0 / 120.0));
  };
  EXPECT_GT(step(hard.tracks), 2.0);
  EXPECT_LT(step(soft.tracks), 0.5);
  const double centre = At(soft.tracks, LabialParam::kLA, 0.2);
  EXPECT_GT(centre, 0.0);
  EXPECT_LT(centre, 3.2);
  EXPECT_NEAR(At(soft.tracks, LabialParam::kLA, 0.05), At(hard.tracks, LabialParam::kLA, 0.05),
              1e-9);
  EXPECT_NEAR(At(soft.tracks, LabialParam::kLA, 0.35), At(hard.tracks, LabialParam::kLA, 0.35),
              1e-9);
  SynthesisOptions bad;
  bad.junction_blend = -1.0;
  EXPECT_FALSE(bad.Check());
}

// The junction weight moves the cross-fade: at the node (the centre of /p/, on a knot and a frame)
// the incoming sigmoid has that weight, the outgoing one the rest; 0.5 is the centred
// cross-fade; at 1 the frames before the node are the incoming sigmoid's alone. A reference
// set's chosen weight applies, and the variants of one synthesis equal the syntheses.
TEST_F(SynthesizerTest, JunctionWeightGivesTheNodeToTheIncomingSigmoid) {
  const PhoneSequence seq = JumpAtP();
  SynthesisOptions o;
  o.amplitude_adaptation = false;
  o.stop_at_lip_contact = false;
  const SynthesisResult centred = Synthesizer(refset_, inventory_, o).Synthesize(seq);
  const TransitionProvenance* in = nullptr;
  const TransitionProvenance* out = nullptr;
  for (const TransitionProvenance& t : centred.transitions) {
    if (t.param != LabialParam::kLA) continue;
    if (t.first_phone == 0 && t.last_phone == 1) in = &t;
    if (t.first_phone == 1 && t.last_phone == 2) out = &t;
  }
  ASSERT_NE(in, nullptr);
  ASSERT_NE(out, nullptr);
  const double node = 0.2;
  const double incoming = in->sigmoid.Eval(node), outgoing = out->sigmoid.Eval(node);
  ASSERT_GT(incoming - outgoing, 2.5);  // a jump of 3 mm for the junction to decide
  EXPECT_NEAR(At(centred.tracks, LabialParam::kLA, node), 0.5 * (incoming + outgoing), 1e-9);
  SynthesisOptions hard = o;
  hard.junction_blend = 0.0;
  const SynthesisResult switched = Synthesizer(refset_, inventory_, hard).Synthesize(seq);
  // The larger of the two frame-to-frame steps either side of the node.
  const auto NodeStep = [&](const ParamTracks& tr) {
    const double dt = 1.0 / 120.0;
    const double v = At(tr, LabialParam::kLA, node);
    return std::max(std::abs(v - At(tr, LabialParam::kLA, node - dt)),
                    std::abs(At(tr, LabialParam::kLA, node + dt) - v));
  };
  ASSERT_GT(NodeStep(switched.tracks), 2.0);
  for (const double w : {0.75, 0.9, 1.0}) {
    o.junction_incoming_weight = w;
    const SynthesisResult r = Synthesizer(refset_, inventory_, o).Synthesize(seq);
    EXPECT_NEAR(At(r.tracks, LabialParam::kLA, node), w * incoming + (1.0 - w) * outgoing, 1e-9)
        << "weight " << w;
    // Still a movement, not the switch's step at the node; the phonemes' outer parts as before.
    EXPECT_LT(NodeStep(r.tracks), 0.5 * NodeStep(switched.tracks)) << "weight " << w;
    EXPECT_NEAR(At(r.tracks, LabialParam::kLA, 0.05), At(switched.tracks, LabialParam::kLA, 0.05),
                1e-9);
    EXPECT_NEAR(At(r.tracks, LabialParam::kLA, 0.35), At(switched.tracks, LabialParam::kLA, 0.35),
                1e-9);
    if (w == 1.0) {
      // Up to the node, the incoming sigmoid alone (less the spline's two knots of support).
      for (double t = 0.1; t <= node - 0.02 + 1e-9; t += 1.0 / 120.0) {
        EXPECT_NEAR(At(r.tracks, LabialParam::kLA, t), At(switched.tracks, LabialParam::kLA, t),
                    1e-9)
            << t;
      }
    }
  }
  // The variants of one synthesis, every weight at two widths, are the syntheses bit for bit.
  SynthesisOptions soft = o;
  soft.junction_incoming_weight = 0.5;
  const Synthesizer one(refset_, inventory_, soft);
  std::vector<JunctionShape> junctions;
  for (const double b : {1.0, 2.0}) {
    for (const double w : {0.5, 0.75, 0.9, 1.0}) junctions.push_back({w, b});
  }
  junctions.push_back({0.9, 1.0, 1.0});
  junctions.push_back({0.5, 2.0, 0.5});
  const std::vector<ParamTracks> variants =
      one.SynthesizeJunctionVariants(seq, 0.0, centred.tracks.num_frames(), junctions);
  ASSERT_EQ(variants.size(), junctions.size());
  for (std::size_t k = 0; k < junctions.size(); ++k) {
    SynthesisOptions alone = soft;
    alone.junction_incoming_weight = junctions[k].incoming_weight;
    alone.junction_blend = junctions[k].blend;
    alone.junction_relevel = junctions[k].relevel;
    const ParamTracks expected = Synthesizer(refset_, inventory_, alone).Synthesize(seq).tracks;
    EXPECT_EQ(variants[k].start_s, expected.start_s);
    EXPECT_EQ(variants[k].rate_hz, expected.rate_hz);
    for (int p = 0; p < kNumLabialParams; ++p) {
      EXPECT_EQ(variants[k].available[p], expected.available[p]);
    }
    ASSERT_EQ(variants[k].values.rows(), expected.values.rows());
    for (Eigen::Index f = 0; f < expected.values.rows(); ++f) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        const double a = variants[k].values(f, p), b = expected.values(f, p);
        EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b)))
            << "weight " << junctions[k].incoming_weight << ", width " << junctions[k].blend
            << ", re-levelled " << junctions[k].relevel << ", frame " << f << ", parameter " << p;
      }
    }
  }
  // The wider cross-fade is another curve (the frames before the node differ at weight 0.5).
  EXPECT_NE(At(variants[0], LabialParam::kLA, node - 0.02),
            At(variants[4], LabialParam::kLA, node - 0.02));
  // The reference set's choices for LA apply over the options' own.
  refset_.synthesis.junction_incoming_weight[0] = 1.0;
  const SynthesisResult chosen = Synthesizer(refset_, inventory_, soft).Synthesize(seq);
  EXPECT_NEAR(At(chosen.tracks, LabialParam::kLA, node), incoming, 1e-9);
  refset_.synthesis.junction_blend[0] = 2.0;
  SynthesisOptions wide = soft;
  wide.junction_incoming_weight = 1.0;
  wide.junction_blend = 2.0;
  wide.use_reference_set_settings = false;
  const ParamTracks by_set = Synthesizer(refset_, inventory_, soft).Synthesize(seq).tracks;
  const ParamTracks by_options = Synthesizer(refset_, inventory_, wide).Synthesize(seq).tracks;
  for (Eigen::Index f = 0; f < by_set.values.rows(); ++f) {
    EXPECT_EQ(by_set.values(f, 0), by_options.values(f, 0)) << f;
  }
  SynthesisOptions bad;
  bad.junction_incoming_weight = 1.5;
  EXPECT_FALSE(bad.Check());
  bad.junction_incoming_weight = -0.1;
  EXPECT_FALSE(bad.Check());
  bad.junction_incoming_weight = 0.5;
  bad.junction_blend = 2.5;
  EXPECT_FALSE(bad.Check());
}

// Re-levelled, the two sigmoids of a junction meet on the node: the incoming one's end and the
// outgoing one's start move to the junction's weight of the incoming end and the rest of the
// outgoing start (no jump left, even where they switch at the node), each keeping its far end;
// half re-levelled, each moves half the way. The reference set's choice applies.
TEST_F(SynthesizerTest, ReLevelledSigmoidsMeetOnTheNodeAndKeepTheirFarEnds) {
  const PhoneSequence seq = JumpAtP();
  SynthesisOptions o;
  o.amplitude_adaptation = false;
  o.stop_at_lip_contact = false;
  o.junction_blend = 0.0;  // a switch at the node: what meets there is the re-levelling's
  const SynthesisResult as_adapted = Synthesizer(refset_, inventory_, o).Synthesize(seq);
  const double node = 0.2, dt = 1.0 / 120.0;
  double incoming = 0.0, outgoing = 0.0;
  for (const TransitionProvenance& t : as_adapted.transitions) {
    if (t.param == LabialParam::kLA && t.first_phone == 0) incoming = t.sigmoid.Eval(node);
    if (t.param == LabialParam::kLA && t.first_phone == 1) outgoing = t.sigmoid.Eval(node);
  }
  ASSERT_GT(incoming - outgoing, 2.5);
  const auto la = [&](const ParamTracks& tr, double t) { return At(tr, LabialParam::kLA, t); };
  ASSERT_GT(std::abs(la(as_adapted.tracks, node) - la(as_adapted.tracks, node - dt)), 2.0);
  for (const double w : {0.5, 1.0}) {
    o.junction_incoming_weight = w;
    o.junction_relevel = 1.0;
    const ParamTracks met = Synthesizer(refset_, inventory_, o).Synthesize(seq).tracks;
    const double value = w * incoming + (1.0 - w) * outgoing;
    EXPECT_NEAR(la(met, node), value, 1e-9) << "weight " << w;
    // Either side of the node, the sigmoids' own slopes (under 0.6 mm a frame here), not a jump.
    EXPECT_LT(std::abs(la(met, node) - la(met, node - dt)), 0.6) << "weight " << w;
    EXPECT_LT(std::abs(la(met, node + dt) - la(met, node)), 0.6) << "weight " << w;
    // The far ends, held from the first /a/'s centre back and from the last one's on, as adapted.
    EXPECT_NEAR(la(met, 0.05), la(as_adapted.tracks, 0.05), 1e-9);
    EXPECT_NEAR(la(met, 0.35), la(as_adapted.tracks, 0.35), 1e-9);
    o.junction_relevel = 0.5;
    const ParamTracks half = Synthesizer(refset_, inventory_, o).Synthesize(seq).tracks;
    EXPECT_NEAR(la(half, node), outgoing + 0.5 * (value - outgoing), 1e-9) << "weight " << w;
  }
  // The reference set's choice for LA over the options' own (none).
  o.junction_incoming_weight = 1.0;
  o.junction_relevel = 0.0;
  refset_.synthesis.junction_relevel[0] = 1.0;
  const ParamTracks chosen = Synthesizer(refset_, inventory_, o).Synthesize(seq).tracks;
  EXPECT_NEAR(la(chosen, node), incoming, 1e-9);
  SynthesisOptions bad;
  bad.junction_relevel = 1.5;
  EXPECT_FALSE(bad.Check());
  bad.junction_relevel = -0.5;
  EXPECT_FALSE(bad.Check());
}

TEST_F(SynthesizerTest, SpeechRateAndHyperarticulation) {
  AddSigmoid(LabialParam::kLA, "a p", 16.0, 0.0, 80.0, 0.0, 0.0, 0.0);
  AddSigmoid(LabialParam::kLA, "p a", 0.0, 16.0, 80.0, 0.0, 0.0, 0.0);
  const PhoneSequence seq = Phones({{"a", 0.15}, {"p", 0.1}, {"a", 0.15}});
  SynthesisOptions fast;
  fast.speech_rate = 2.0;
  const SynthesisResult r = Synthesizer(refset_, inventory_, fast).Synthesize(seq);
  EXPECT_EQ(r.tracks.num_frames(), 25u);
  // The closure moved to 0.1 s (less complete: the sigmoids keep their rate).
  Eigen::Index argmin = 0;
  r.tracks.values.col(0).minCoeff(&argmin);
  EXPECT_NEAR(r.tracks.time(static_cast<std::size_t>(argmin)), 0.1, 1.0 / 120.0 + 1e-9);
  EXPECT_LT(At(r.tracks, LabialParam::kLA, 0.1), 3.0);
  SynthesisOptions hypo;
  hypo.hyperarticulation = 0.5;
  const SynthesisResult soft = Synthesizer(refset_, inventory_, hypo).Synthesize(seq);
  const SynthesisResult normal = Synthesizer(refset_, inventory_).Synthesize(seq);
  const double open_normal = At(normal.tracks, LabialParam::kLA, 0.075);
  const double open_soft = At(soft.tracks, LabialParam::kLA, 0.075);
  EXPECT_LT(open_soft, open_normal - 1.0);
  EXPECT_GT(At(soft.tracks, LabialParam::kLA, 0.2), At(normal.tracks, LabialParam::kLA, 0.2));
}

TEST_F(SynthesizerTest, PausesAreHandledAndBadInputNamesThePhone) {
  const Synthesizer synth(refset_, inventory_);
  const SynthesisResult r = synth.Synthesize(Phones(
      {{"_", 0.3}, {"a", 0.1}, {"p", 0.08}, {"i", 0.1}, {"_", 0.05}, {"u", 0.1}, {"_", 0.4}}));
  EXPECT_EQ(r.tracks.num_frames(), static_cast<std::size_t>(std::floor(1.13 * 120 + 1e-9)) + 1);
  for (Eigen::Index f = 0; f < r.tracks.values.rows(); ++f) {
    for (int p = 0; p < 4; ++p) ASSERT_TRUE(std::isfinite(r.tracks.values(f, p)));
  }
  PhoneSequence bad = Phones({{"a", 0.1}, {"Q", 0.1}});
  try {
    synth.Synthesize(bad);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("phone 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'Q'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(synth.Synthesize(Phones({{"_", 0.1}})), DataError);
}

}  // namespace
}  // namespace labial

namespace labial {
namespace {

// Results are stamped with SynthesisOptions::ToMap(): a change to any option must show in it.
TEST(SynthesisOptions, ToMapChangesWithEachOption) {
  const std::map<std::string, std::string> reference = SynthesisOptions().ToMap();
  const std::vector<std::pair<std::string, std::function<void(SynthesisOptions&)>>> changes = {
      {"rate_hz", [](SynthesisOptions& o) { o.rate_hz = 100; }},
      {"speech_rate", [](SynthesisOptions& o) { o.speech_rate = 1.5; }},
      {"hyperarticulation", [](SynthesisOptions& o) { o.hyperarticulation = 1.2; }},
      {"amplitude_adaptation", [](SynthesisOptions& o) { o.amplitude_adaptation = false; }},
      {"adaptation.algorithm",
       [](SynthesisOptions& o) { o.adaptation.algorithm = AmplitudeAlgorithm::kBobyqa; }},
      {"adaptation.max_shift_mm", [](SynthesisOptions& o) { o.adaptation.max_shift_mm = 5; }},
      {"adaptation.ridge", [](SynthesisOptions& o) { o.adaptation.ridge = 0.3; }},
      {"adaptation.smoothing_mm", [](SynthesisOptions& o) { o.adaptation.smoothing_mm = 0.1; }},
      {"adaptation.shift_tolerance_mm",
       [](SynthesisOptions& o) { o.adaptation.shift_tolerance_mm = 1e-3; }},
      {"adaptation.max_evaluations", [](SynthesisOptions& o) { o.adaptation.max_evaluations = 9; }},
      {"vowel_weights", [](SynthesisOptions& o) { o.vowel_weights.a2 = 0.1; }},
      {"consonant_weights", [](SynthesisOptions& o) { o.consonant_weights.a3 = 0.1; }},
      {"phoneme_weights",
       [](SynthesisOptions& o) {
         o.phoneme_weights["p"] = {1, 3, 3};
       }},
      {"resistance_spread_percent", [](SynthesisOptions& o) { o.resistance_spread_percent = 5; }},
      {"vowel_targets_from_context",
       [](SynthesisOptions& o) { o.vowel_targets_from_context = true; }},
      {"anchor_vowels", [](SynthesisOptions& o) { o.anchor_vowels.push_back("e"); }},
      {"use_reference_set_settings",
       [](SynthesisOptions& o) { o.use_reference_set_settings = false; }},
      {"phrase_pause_s", [](SynthesisOptions& o) { o.phrase_pause_s = 0.2; }},
      {"rest_mm", [](SynthesisOptions& o) { o.rest_mm[2] = 1.0; }},
      {"fallback_rate_per_s", [](SynthesisOptions& o) { o.fallback_rate_per_s = 30; }},
      {"junction_blend", [](SynthesisOptions& o) { o.junction_blend = 0.5; }},
      {"junction_incoming_weight", [](SynthesisOptions& o) { o.junction_incoming_weight = 0.9; }},
      {"junction_relevel", [](SynthesisOptions& o) { o.junction_relevel = 1.0; }},
      {"knot_spacing_s", [](SynthesisOptions& o) { o.knot_spacing_s = 0.02; }},
      {"stop_at_lip_contact", [](SynthesisOptions& o) { o.stop_at_lip_contact = false; }},
  };
  for (const auto& [name, change] : changes) {
    SynthesisOptions options;
    change(options);
    ASSERT_TRUE(options.Check()) << name;
    EXPECT_NE(options.ToMap(), reference) << name;
  }
}

}  // namespace
}  // namespace labial
