#include "synthesis/live_stream.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/model_choice.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "synthesis/window_model.h"

namespace labial {
namespace {

class LiveStreamTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    inventory_ = new Inventory(Inventory::Load("fr"));
    testing::SyntheticSpeaker speaker(*inventory_);
    std::mt19937 rng(11);
    refset_ = new ReferenceSet(speaker.Train(speaker.Corpus(6, 0, &rng)));
  }
  static void TearDownTestSuite() {
    delete refset_;
    delete inventory_;
  }
  // Three phrases, separated by phrase-boundary pauses.
  static PhoneSequence Sentences() {
    testing::SyntheticSpeaker speaker(*inventory_);
    return speaker.Phones({"_", "b", "O", "Z", "u", "R", "_", "m", "a", "d", "a", "m",
                           "_", "l", "a", "p", "l", "y", "i", "_", "p", "a", "p", "a"});
  }
  static std::string Line(const Phone& p) {
    return fmt::format("{{\"phone\": \"{}\", \"start\": {}, \"end\": {}}}", p.symbol, p.start_s,
                       p.end_s);
  }
  static Inventory* inventory_;
  static ReferenceSet* refset_;
};
Inventory* LiveStreamTest::inventory_ = nullptr;
ReferenceSet* LiveStreamTest::refset_ = nullptr;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

TEST_F(LiveStreamTest, FinalFramesEqualOfflineSynthesisBitForBit) {
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Sentences();
  const SynthesisResult offline = synth.Synthesize(seq);
  LiveStream live(synth, *inventory_);
  std::string out;
  std::size_t n = 0;
  for (const Phone& p : seq.phones) {
    live.ReadLine(Line(p), ++n);
    live.WriteDue(&out);
  }
  live.ReadLine("{\"end_of_input\": true}", ++n);
  live.WriteDue(&out);

  // Every frame of the offline grid is written final exactly once, with the same bits.
  std::map<std::size_t, nlohmann::json> finals;
  std::size_t provisional = 0;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const nlohmann::json j = nlohmann::json::parse(line);
    const double t = j["time_s"].get<double>();
    const auto k = static_cast<std::size_t>(std::lround((t - offline.tracks.start_s) * 120.0));
    ASSERT_LT(k, offline.tracks.num_frames()) << line;
    ASSERT_TRUE(SameBits(t, offline.tracks.time(k))) << line;
    if (!j["final"].get<bool>()) {
      ++provisional;
      continue;
    }
    ASSERT_EQ(finals.count(k), 0u) << "frame " << k << " written final twice";
    finals[k] = j;
  }
  ASSERT_EQ(finals.size(), offline.tracks.num_frames());
  for (const auto& [k, j] : finals) {
    for (const LabialParam param : kAllLabialParams) {
      const double offline_value =
          offline.tracks.values(static_cast<Eigen::Index>(k), static_cast<int>(param));
      ASSERT_TRUE(SameBits(j[LabialParamName(param)].get<double>(), offline_value))
          << "frame " << k << " " << LabialParamName(param) << ": live "
          << j[LabialParamName(param)].dump() << ", offline " << offline_value;
    }
  }
  // Frames were written ahead of their phrase's end, marked provisional.
  EXPECT_GT(provisional, 0u);
  EXPECT_EQ(live.final_frames(), offline.tracks.num_frames());
  EXPECT_EQ(live.provisional_frames(), provisional);
}

TEST_F(LiveStreamTest, FramesAreProvisionalUntilThePhraseEndsAndFinalAfterThePause) {
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Sentences();
  LiveStream live(synth, *inventory_);
  std::size_t n = 0;
  std::string out;
  // The first phrase, up to its last phoneme: every frame provisional.
  for (std::size_t k = 0; k < 6; ++k) live.ReadLine(Line(seq.phones[k]), ++n);
  live.WriteDue(&out);
  EXPECT_GT(live.provisional_frames(), 0u);
  EXPECT_EQ(live.final_frames(), 0u);
  EXPECT_EQ(out.find("\"final\": true"), std::string::npos);
  // The phrase-boundary pause after it makes the phrase's frames final.
  live.ReadLine(Line(seq.phones[6]), ++n);
  out.clear();
  live.WriteDue(&out);
  EXPECT_GT(live.final_frames(), 0u);
  EXPECT_NE(out.find("\"final\": true"), std::string::npos);
  // Nothing new: nothing written.
  out.clear();
  EXPECT_EQ(live.WriteDue(&out), 0u);
  EXPECT_TRUE(out.empty());
}

// The message of the DataError that `line` raises as line `n` after `before`.
std::string ErrorOf(LiveStream* live, const std::string& line, std::size_t n) {
  try {
    live->ReadLine(line, n);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST_F(LiveStreamTest, BadLinesNameTheLineAndWhatWasExpected) {
  const Synthesizer synth(*refset_, *inventory_);
  LiveStream live(synth, *inventory_);
  live.ReadLine("{\"phone\": \"_\", \"start\": 0, \"end\": 0.3}", 1);
  live.ReadLine("", 2);  // blank lines are skipped
  std::string e = ErrorOf(&live, "{\"phone\": \"p\", \"start\": 0.3", 3);
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("not JSON"), std::string::npos) << e;
  EXPECT_NE(e.find("stdin"), std::string::npos) << e;
  e = ErrorOf(&live, "{\"phone\": \"p\", \"start\": \"0.3\", \"end\": 0.4}", 4);
  EXPECT_NE(e.find("line 4"), std::string::npos) << e;
  EXPECT_NE(e.find("expected {\"phone\""), std::string::npos) << e;
  e = ErrorOf(&live, "{\"phone\": \"qq\", \"start\": 0.3, \"end\": 0.4}", 5);
  EXPECT_NE(e.find("unknown phone 'qq'"), std::string::npos) << e;
  e = ErrorOf(&live, "{\"phone\": \"p\", \"start\": 0.1, \"end\": 0.2}", 6);
  EXPECT_NE(e.find("before the previous phone ends"), std::string::npos) << e;
  e = ErrorOf(&live, "{\"phone\": \"p\", \"start\": 0.5, \"end\": 0.4}", 7);
  EXPECT_NE(e.find("start <= end"), std::string::npos) << e;
  e = ErrorOf(&live, "{\"phone\": \"p\", \"start\": 0.3, \"end\": 0.4, \"stop\": 1}", 8);
  EXPECT_NE(e.find("unknown key 'stop'"), std::string::npos) << e;
  e = ErrorOf(&live, "{\"end_of_input\": false}", 9);
  EXPECT_NE(e.find("line 9"), std::string::npos) << e;
  e = ErrorOf(&live, "[1, 2]", 10);
  EXPECT_NE(e.find("not an object"), std::string::npos) << e;
  live.ReadLine("{\"phone\": \"p\", \"start\": 0.3, \"end\": 0.4}", 11);
  live.ReadLine("{\"end_of_input\": true}", 12);
  EXPECT_TRUE(live.ended());
  e = ErrorOf(&live, "{\"phone\": \"a\", \"start\": 0.4, \"end\": 0.5}", 13);
  EXPECT_NE(e.find("after {\"end_of_input\": true}"), std::string::npos) << e;
  // Within the 1 us overlap a phone may start before the previous one ends, but not end before
  // it: the next phone's earliest start, on which finality rests, never goes back.
  LiveStream other(synth, *inventory_);
  other.ReadLine("{\"phone\": \"a\", \"start\": 0.3, \"end\": 0.5}", 1);
  e = ErrorOf(&other, "{\"phone\": \"p\", \"start\": 0.4999995, \"end\": 0.4999996}", 2);
  EXPECT_NE(e.find("before the previous phone ends"), std::string::npos) << e;
  other.ReadLine("{\"phone\": \"p\", \"start\": 0.4999995, \"end\": 0.6}", 3);
}

// ---- Every model: a reference set with the paper's, the dominance and the window models, and
// an auto choice that mixes them. ---------------------------------------------------------------

class LiveModelsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    inventory_ = new Inventory(Inventory::Load("fr"));
    testing::SyntheticSpeaker speaker(*inventory_);
    std::mt19937 rng(11);
    const std::vector<TrainingItem> items = speaker.Corpus(6, 0, &rng);
    refset_ = new ReferenceSet(speaker.Train(items));
    CohenMassaroOptions dominance;
    dominance.max_iterations = 10;
    refset_->dominance = CohenMassaroModel::Fit(items, *refset_, *inventory_, dominance).ToData();
    std::vector<const TrainingItem*> pointers;
    for (const TrainingItem& item : items) pointers.push_back(&item);
    refset_->window = FitWindowModel(pointers, std::vector<int>(pointers.size(), -1), 0,
                                     *inventory_, WindowModelOptions{});
    refset_->choice.decided = true;
    // JA a blend, so that the live stream's mixtures are checked against offline synthesis too.
    refset_->choice.mix = ModelMix::Single({SynthesisModel::kWindow, SynthesisModel::kPaper,
                                            SynthesisModel::kDominance, SynthesisModel::kPaper});
    refset_->choice.mix.weight[3] = {0.6, 0.0, 0.4};
  }
  static void TearDownTestSuite() {
    delete refset_;
    delete inventory_;
  }
  // Four phrases between phrase-boundary pauses, from `offset` s on (a stream that does not start
  // at 0: the grid's origin is the first phone's start).
  static PhoneSequence Phrases(double offset,
                               std::vector<std::string> symbols = {
                                   "_", "b", "O", "Z", "u", "R", "_", "m", "a", "d", "a", "m",
                                   "_", "l", "a", "p", "l", "y", "i", "_", "p", "a", "p", "a"}) {
    testing::SyntheticSpeaker speaker(*inventory_);
    PhoneSequence seq = speaker.Phones(symbols);
    for (Phone& p : seq.phones) p.start_s += offset, p.end_s += offset;
    return seq;
  }
  // What `labial synth --model` writes for `phones`.
  static ParamTracks Offline(const PhoneSequence& phones, ModelRequest request) {
    const Synthesizer synth(*refset_, *inventory_);
    const ModelPredictor predictor(*refset_, *inventory_, synth.options());
    return SynthesizeWithModel(predictor, request, synth.options(), phones,
                               synth.Synthesize(phones), nullptr);
  }
  static Inventory* inventory_;
  static ReferenceSet* refset_;
};
Inventory* LiveModelsTest::inventory_ = nullptr;
ReferenceSet* LiveModelsTest::refset_ = nullptr;

struct LiveFrame {
  std::size_t index = 0;  // grid index
  bool final = false;
  std::size_t batch = 0;  // the WriteDue call that wrote it
  nlohmann::json json;
};

// Streams `phones` through a LiveStream in batches of 1 to `max_batch` lines (seeded), a WriteDue
// after each; with `end`, then end_of_input. The frames in the order written.
std::vector<LiveFrame> Stream(LiveStream* live, const PhoneSequence& phones, std::size_t first,
                              std::size_t last, bool end, unsigned seed, std::size_t max_batch,
                              std::size_t* batches) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> batch(1, max_batch);
  std::vector<LiveFrame> frames;
  const double origin = phones.phones.front().start_s;
  std::size_t line = first;
  const auto write = [&] {
    std::string out;
    live->WriteDue(&out);
    ++*batches;
    std::istringstream lines(out);
    for (std::string l; std::getline(lines, l);) {
      LiveFrame f;
      f.json = nlohmann::json::parse(l);
      f.index =
          static_cast<std::size_t>(std::lround((f.json["time_s"].get<double>() - origin) * 120.0));
      f.final = f.json["final"].get<bool>();
      f.batch = *batches;
      frames.push_back(std::move(f));
    }
  };
  for (std::size_t k = first; k < last;) {
    const std::size_t n = std::min(last - k, batch(rng));
    for (std::size_t i = 0; i < n; ++i, ++k) {
      const Phone& p = phones.phones[k];
      live->ReadLine(fmt::format("{{\"phone\": \"{}\", \"start\": {}, \"end\": {}}}",
                                 p.pause ? "_" : p.symbol, p.start_s, p.end_s),
                     ++line);
    }
    write();
  }
  if (end) {
    live->ReadLine("{\"end_of_input\": true}", ++line);
    write();
  }
  return frames;
}

// Every final frame equals `expected` (time_s and the four values, bit for bit); with `all`,
// every frame of `expected` is final exactly once, after any provisional writing of it.
void ExpectFinalsEqual(const std::vector<LiveFrame>& frames, const ParamTracks& expected, bool all,
                       const std::string& what) {
  std::map<std::size_t, std::size_t> finals, provisional;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const LiveFrame& f = frames[i];
    ASSERT_LT(f.index, expected.num_frames()) << what << ": " << f.json.dump();
    const double t = f.json["time_s"].get<double>();
    ASSERT_TRUE(SameBits(t, expected.time(f.index))) << what << ": " << f.json.dump();
    if (!f.final) {
      ASSERT_EQ(finals.count(f.index), 0u)
          << what << ": frame " << f.index << " provisional after its final";
      ASSERT_EQ(provisional.count(f.index), 0u)
          << what << ": frame " << f.index << " provisional twice";
      provisional[f.index] = i;
      continue;
    }
    ASSERT_EQ(finals.count(f.index), 0u) << what << ": frame " << f.index << " final twice";
    finals[f.index] = i;
    for (const LabialParam param : kAllLabialParams) {
      const int p = static_cast<int>(param);
      const nlohmann::json& v = f.json[LabialParamName(param)];
      if (!expected.available[p]) {
        ASSERT_TRUE(v.is_null()) << what;
        continue;
      }
      const double e = expected.values(static_cast<Eigen::Index>(f.index), p);
      ASSERT_TRUE(SameBits(v.get<double>(), e))
          << what << ": frame " << f.index << " " << LabialParamName(param) << ": live " << v.dump()
          << ", offline " << e;
    }
  }
  if (all) {
    EXPECT_EQ(finals.size(), expected.num_frames()) << what;
  }
}

constexpr ModelRequest kEveryRequest[] = {ModelRequest::kPaper, ModelRequest::kDominance,
                                          ModelRequest::kWindow, ModelRequest::kAuto};

TEST_F(LiveModelsTest, AutoMixesTheThreeModels) {
  const Synthesizer synth(*refset_, *inventory_);
  const LiveStream live(synth, *inventory_, ModelRequest::kAuto);
  EXPECT_EQ(live.models().Describe(),
            "LA window, PR paper, ST dominance, JA 0.60 paper + 0.40 window");
  EXPECT_EQ(LiveStream(synth, *inventory_).models().Describe(),
            "LA window, PR paper, ST dominance, JA 0.60 paper + 0.40 window")
      << "the default is auto, as labial synth's";
}

TEST_F(LiveModelsTest, FinalFramesEqualOfflineSynthesisUnderEveryModel) {
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Phrases(12.345);
  for (const ModelRequest request : kEveryRequest) {
    for (const std::size_t max_batch : {std::size_t{1}, std::size_t{4}}) {
      const std::string what = fmt::format("--model {}, batches of up to {} lines",
                                           ModelRequestName(request), max_batch);
      LiveStream live(synth, *inventory_, request);
      std::size_t batches = 0;
      const std::vector<LiveFrame> frames =
          Stream(&live, seq, 0, seq.phones.size(), true, 3, max_batch, &batches);
      ExpectFinalsEqual(frames, Offline(seq, request), true, what);
      // Frames were written ahead of the phones they need, marked provisional, and frames became
      // final before the end of the input, not only at end_of_input.
      std::size_t provisional = 0, final_before_end = 0;
      for (const LiveFrame& f : frames) {
        provisional += f.final ? 0 : 1;
        final_before_end += f.final && f.batch < batches ? 1 : 0;
      }
      EXPECT_GT(provisional, 0u) << what;
      EXPECT_GT(final_before_end, (seq.phones.back().end_s - seq.phones.front().start_s) * 60.0)
          << what;
      EXPECT_EQ(live.provisional_frames(), provisional) << what;
    }
  }
}

TEST_F(LiveModelsTest, FramesFinalBeforeAContinuationHoldForAnyContinuation) {
  // The same first 15 phones, then two different continuations: a frame written final while only
  // the common phones were known must equal the offline synthesis of either whole stream.
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence a = Phrases(0.5);
  PhoneSequence b = Phrases(0.5, {"_", "b", "O", "Z", "u", "R", "_", "m", "a", "d", "a", "m",
                                  "_", "l", "a", "u", "m", "f", "u", "_", "y", "v", "i"});
  for (std::size_t k = 15; k < b.phones.size(); ++k) {
    b.phones[k].end_s = b.phones[k].start_s + 0.6 * (b.phones[k].end_s - b.phones[k].start_s);
    if (k + 1 < b.phones.size()) {
      const double d = b.phones[k + 1].end_s - b.phones[k + 1].start_s;
      b.phones[k + 1].start_s = b.phones[k].end_s;
      b.phones[k + 1].end_s = b.phones[k].end_s + d;
    }
  }
  for (const ModelRequest request : kEveryRequest) {
    for (const PhoneSequence* seq : {&a, static_cast<const PhoneSequence*>(&b)}) {
      const std::string what = fmt::format("--model {}, continuation {}", ModelRequestName(request),
                                           seq == &a ? "a" : "b");
      LiveStream live(synth, *inventory_, request);
      std::size_t batches = 0;
      const std::vector<LiveFrame> prefix = Stream(&live, *seq, 0, 15, false, 5, 1, &batches);
      std::size_t finals = 0;
      for (const LiveFrame& f : prefix) finals += f.final ? 1 : 0;
      EXPECT_GT(finals, 60u) << what;
      ExpectFinalsEqual(prefix, Offline(*seq, request), false, what);
    }
  }
}

TEST_F(LiveModelsTest, AContactsMarginKeepsFinalFramesEqualToOfflineSynthesis) {
  // A set whose contacts are held 40 ms longer on each side (the margin, larger than any the
  // selection chooses): the frames final before a continuation is known, and every frame at the
  // end, still equal the offline synthesis of the whole stream under every model.
  ASSERT_FALSE(refset_->closure.timing.empty());
  const double kept = refset_->closure.timing.margin_s;
  refset_->closure.timing.margin_s = 0.04;
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Phrases(2.5);
  for (const ModelRequest request : kEveryRequest) {
    const std::string what = fmt::format("--model {}, margin 40 ms", ModelRequestName(request));
    const ParamTracks offline = Offline(seq, request);
    LiveStream prefix(synth, *inventory_, request);
    std::size_t batches = 0;
    ExpectFinalsEqual(Stream(&prefix, seq, 0, 15, false, 5, 1, &batches), offline, false, what);
    LiveStream whole(synth, *inventory_, request);
    ExpectFinalsEqual(Stream(&whole, seq, 0, seq.phones.size(), true, 3, 2, &batches), offline,
                      true, what);
  }
  // The margin moved the output: LA differs from the set without it somewhere.
  const ParamTracks with = Offline(seq, ModelRequest::kPaper);
  refset_->closure.timing.margin_s = kept;
  const ParamTracks without = Offline(seq, ModelRequest::kPaper);
  EXPECT_GT((with.values.col(0) - without.values.col(0)).cwiseAbs().maxCoeff(), 0.1);
}

TEST_F(LiveModelsTest, GridFramesEqualTheWholeGridBitForBit) {
  // The pieces the live stream is made of: frames k..k+n of a grid, asked for alone, equal the
  // whole grid's (the grid's origin and the spline's knots indexed from the grid's start).
  const Synthesizer synth(*refset_, *inventory_);
  const PhoneSequence seq = Phrases(7.77);
  const SynthesisResult whole = synth.Synthesize(seq);
  const ParamTracks& w = whole.tracks;
  const CohenMassaroModel dominance = CohenMassaroModel::FromData(refset_->dominance);
  const WindowModel window(refset_->window, *inventory_);
  const ParamTracks dw = dominance.Predict(seq, w.start_s, w.num_frames(), w.rate_hz);
  const ParamTracks ww = window.Predict(seq, w.start_s, w.num_frames(), w.rate_hz);
  for (const std::size_t first :
       {std::size_t{0}, std::size_t{1}, std::size_t{77}, std::size_t{301}, w.num_frames() - 5}) {
    const std::size_t n = std::min<std::size_t>(40, w.num_frames() - first);
    const ParamTracks paper = synth.SynthesizeGridFrames(seq, w.start_s, first, n).tracks;
    const ParamTracks d = dominance.PredictFrames(seq, w.start_s, first, n, w.rate_hz);
    const ParamTracks v = window.PredictFrames(seq, w.start_s, first, n, w.rate_hz);
    ASSERT_EQ(paper.num_frames(), n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        const auto r = static_cast<Eigen::Index>(first + i), c = static_cast<Eigen::Index>(i);
        ASSERT_TRUE(SameBits(paper.values(c, p), w.values(r, p))) << "paper frame " << first + i;
        ASSERT_TRUE(SameBits(d.values(c, p), dw.values(r, p))) << "dominance frame " << first + i;
        ASSERT_TRUE(SameBits(v.values(c, p), ww.values(r, p))) << "window frame " << first + i;
      }
    }
  }
}

}  // namespace
}  // namespace labial
