#include "synthesis/incremental.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

class IncrementalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    inventory_ = new Inventory(Inventory::Load("fr"));
    testing::SyntheticSpeaker speaker(*inventory_);
    std::mt19937 rng(5);
    refset_ = new ReferenceSet(speaker.Train(speaker.Corpus(6, 0, &rng)));
  }
  static void TearDownTestSuite() {
    delete refset_;
    delete inventory_;
  }
  static PhoneSequence Sentence() {
    testing::SyntheticSpeaker speaker(*inventory_);
    return speaker.Phones({"_", "b", "O", "Z", "u", "R", "_", "m", "a", "d",
                           "a", "m", "_", "l", "a", "p", "l", "y", "i", "_"});
  }
  // The sentence n times over (one pause between), so that a stream is longer than what lip
  // contact reaches.
  static PhoneSequence Sentences(int n) {
    PhoneSequence out = Sentence();
    const PhoneSequence one = out;
    for (int i = 1; i < n; ++i) {
      const double shift = out.phones.back().end_s - one.phones.front().end_s;
      for (std::size_t k = 1; k < one.phones.size(); ++k) {
        Phone p = one.phones[k];
        p.start_s += shift;
        p.end_s += shift;
        out.phones.push_back(p);
      }
    }
    return out;
  }
  static Inventory* inventory_;
  static ReferenceSet* refset_;
};
Inventory* IncrementalTest::inventory_ = nullptr;
ReferenceSet* IncrementalTest::refset_ = nullptr;

TEST_F(IncrementalTest, EqualsOfflineOnceLookaheadReachesThePhraseEnd) {
  // The set knows its speaker's lip contact, so that the sentence's bilabials are held at contact
  // in both syntheses.
  ASSERT_FALSE(refset_->closure.timing.empty());
  // As synthesis defaults, and with the widest cross-fade given to the incoming sigmoid (whose
  // reach before a pause must not depend on the pause's anchor, which moves once the next phone
  // is known), its sigmoids re-levelled to meet (within the phrase).
  SynthesisOptions wide;
  wide.junction_incoming_weight = 1.0;
  wide.junction_blend = 2.0;
  wide.junction_relevel = 1.0;
  for (const auto& [repeats, options] :
       std::vector<std::pair<int, SynthesisOptions>>{{1, {}}, {4, {}}, {1, wide}, {4, wide}}) {
    SCOPED_TRACE(::testing::Message()
                 << repeats << " x, junction weight " << options.junction_incoming_weight
                 << ", width " << options.junction_blend << ", re-levelled "
                 << options.junction_relevel);
    const Synthesizer synth(*refset_, *inventory_, options);
    const PhoneSequence seq = Sentences(repeats);
    const SynthesisResult offline = synth.Synthesize(seq);
    IncrementalSynthesizer live(synth, *inventory_, ModelRequest::kPaper);
    std::size_t pushed = 0;
    Eigen::MatrixXd emitted(0, kNumLabialParams);
    // The head's clock advances by 25 ms; before each call the phones known reach past the next
    // phrase-boundary pause after the clock (the look-ahead covers the phrase's transitions).
    for (double clock = 0.0; clock < seq.phones.back().end_s + 0.05; clock += 0.025) {
      while (pushed < seq.phones.size()) {
        bool covered = false;
        for (std::size_t k = 0; k < pushed; ++k) {
          const Phone& p = seq.phones[k];
          covered = covered || (p.pause && k > 0 && 0.5 * (p.start_s + p.end_s) - 0.03 > clock);
        }
        if (covered) break;
        live.Push(seq.phones[pushed++]);
      }
      if (pushed == seq.phones.size()) live.Finish();
      ASSERT_LE(clock, live.FinalUntil());
      const ParamTracks chunk = live.EmitUntil(clock);
      const Eigen::Index old = emitted.rows();
      emitted.conservativeResize(old + chunk.values.rows(), kNumLabialParams);
      if (chunk.values.rows() > 0) emitted.bottomRows(chunk.values.rows()) = chunk.values;
    }
    ASSERT_EQ(emitted.rows(), offline.tracks.values.rows());
    EXPECT_LT((emitted - offline.tracks.values).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// A long vowel before a short phrase-boundary pause: the cross-fade at the vowel, as wide as it
// may be and given to the incoming sigmoid, reaches towards the pause. While the pause ends the
// phones known its anchor is its end, once the next phrase arrives its centre; the frames final
// before that must not move (the cross-fade is bounded by the pause's start, not its anchor).
TEST_F(IncrementalTest, TheJunctionBeforeAPhrasePauseIsFinalBeforeTheNextPhraseArrives) {
  SynthesisOptions wide;
  wide.junction_incoming_weight = 1.0;
  wide.junction_blend = 2.0;
  wide.use_reference_set_settings = false;
  const Synthesizer synth(*refset_, *inventory_, wide);
  PhoneSequence seq;
  seq.language = "fr";
  double t = 0.0;
  for (const auto& [symbol, duration] : std::vector<std::pair<std::string, double>>{
           {"_", 0.2}, {"p", 0.08}, {"a", 0.3}, {"_", 0.16}, {"p", 0.08}, {"a", 0.3}, {"_", 0.2}}) {
    Phone p;
    p.symbol = symbol;
    p.pause = symbol == "_";
    p.start_s = t;
    p.end_s = t += duration;
    seq.phones.push_back(p);
  }
  const SynthesisResult offline = synth.Synthesize(seq);
  IncrementalSynthesizer live(synth, *inventory_, ModelRequest::kPaper);
  for (std::size_t k = 0; k < 4; ++k) live.Push(seq.phones[k]);  // up to the short pause
  // Final well past the vowel's centre (0.43 s), into the cross-fade.
  ASSERT_GT(live.FinalUntil(), 0.5);
  const ParamTracks first = live.EmitUntil(live.FinalUntil());
  ASSERT_GT(first.values.rows(), 60);
  for (std::size_t k = 4; k < seq.phones.size(); ++k) live.Push(seq.phones[k]);
  live.Finish();
  const ParamTracks rest = live.EmitUntil(1e9);
  Eigen::MatrixXd emitted(first.values.rows() + rest.values.rows(), kNumLabialParams);
  emitted << first.values, rest.values;
  ASSERT_EQ(emitted.rows(), offline.tracks.values.rows());
  EXPECT_EQ((emitted - offline.tracks.values).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(IncrementalTest, ShortLookaheadGivesFiniteProvisionalFrames) {
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Sentence();
  const SynthesisResult offline = synth.Synthesize(seq);
  IncrementalSynthesizer live(synth, *inventory_, ModelRequest::kPaper);
  Eigen::MatrixXd emitted(0, kNumLabialParams);
  for (const Phone& p : seq.phones) {
    live.Push(p);
    const ParamTracks chunk = live.EmitUntil(p.end_s - 0.05);  // 50 ms behind the last phone
    const Eigen::Index old = emitted.rows();
    emitted.conservativeResize(old + chunk.values.rows(), kNumLabialParams);
    if (chunk.values.rows() > 0) emitted.bottomRows(chunk.values.rows()) = chunk.values;
  }
  live.Finish();
  const ParamTracks rest = live.EmitUntil(1e9);
  const Eigen::Index old = emitted.rows();
  emitted.conservativeResize(old + rest.values.rows(), kNumLabialParams);
  emitted.bottomRows(rest.values.rows()) = rest.values;
  ASSERT_EQ(emitted.rows(), offline.tracks.values.rows());
  EXPECT_TRUE(emitted.allFinite());
  // Provisional frames differ (the phrase was not known yet), but stay within the range.
  EXPECT_LT((emitted - offline.tracks.values).cwiseAbs().maxCoeff(), 20.0);
  EXPECT_THROW(live.Push(seq.phones.back()), DataError);
}

}  // namespace
}  // namespace labial
