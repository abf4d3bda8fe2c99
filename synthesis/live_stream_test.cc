#include "synthesis/live_stream.h"

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "synthesis/testing/synthetic_speaker.h"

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
}

}  // namespace
}  // namespace labial
