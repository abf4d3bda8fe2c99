#include "core/phonetics/speech_audio.h"

#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

TEST(Speak, AudioSpansThePhonesOfTheSameSynthesis) {
  const Inventory inventory = Inventory::Load("fr");
  PhonemizeOptions options;
  options.language = "fr";
  const SpokenText spoken = Speak("Papa a bu du bon vin.", inventory, options);
  ASSERT_GT(spoken.audio.sample_rate, 0);
  ASSERT_FALSE(spoken.audio.samples.empty());
  ASSERT_FALSE(spoken.phones.phones.empty());
  // The phones' times are the audio's: they start at its first sample and end with its last.
  EXPECT_DOUBLE_EQ(spoken.phones.phones.front().start_s, 0.0);
  EXPECT_NEAR(spoken.phones.phones.back().end_s, spoken.audio.duration_s(),
              1.0 / spoken.audio.sample_rate);
  EXPECT_NEAR(spoken.summary.duration_s, spoken.audio.duration_s(), 1e-9);
  EXPECT_TRUE(spoken.summary.audio.empty());
  // The same phonemes as the phonemizer without audio. (Not always the same times to the
  // sample: two syntheses of one text by libespeak-ng can differ by a few samples, which is why
  // the audio and its phones come from one synthesis.)
  const PhoneSequence plain = Phonemize("Papa a bu du bon vin.", inventory, options);
  ASSERT_EQ(plain.phones.size(), spoken.phones.phones.size());
  for (std::size_t k = 0; k < plain.phones.size(); ++k) {
    EXPECT_EQ(plain.phones[k].symbol, spoken.phones.phones[k].symbol);
    EXPECT_NEAR(plain.phones[k].start_s, spoken.phones.phones[k].start_s, 0.005);
  }
  // Speech, not silence: the loudest sample is well above the quantisation noise.
  int peak = 0;
  for (const std::int16_t s : spoken.audio.samples) peak = std::max(peak, std::abs(int{s}));
  EXPECT_GT(peak, 3000);
}

// `sox --i -X FILE` prints one figure.
std::string SoxInfo(const std::string& flag, const std::filesystem::path& file) {
  std::string out;
  EXPECT_EQ(testing::RunCommand("sox --i " + flag + " '" + file.string() + "'", &out), 0) << out;
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

TEST(WriteWav, SoxReadsTheRateChannelsAndDuration) {
  std::string version;
  if (testing::RunCommand("sox --version", &version) != 0) GTEST_SKIP() << "sox not installed";
  const Inventory inventory = Inventory::Load("fr");
  PhonemizeOptions options;
  options.language = "fr";
  const SpokenText spoken = Speak("Maman mange une pomme.", inventory, options);
  testing::TempDir dir;
  const std::filesystem::path wav = dir / "speech.wav";
  WriteWav(wav, spoken.audio);
  EXPECT_EQ(SoxInfo("-r", wav), std::to_string(spoken.audio.sample_rate));
  EXPECT_EQ(SoxInfo("-c", wav), "1");
  EXPECT_EQ(SoxInfo("-b", wav), "16");
  EXPECT_EQ(SoxInfo("-s", wav), std::to_string(spoken.audio.samples.size()));
  EXPECT_NEAR(std::stod(SoxInfo("-D", wav)), spoken.audio.duration_s(), 1e-4);
  EXPECT_NEAR(std::stod(SoxInfo("-D", wav)), spoken.phones.phones.back().end_s, 1e-3);
  // No temporary left beside it.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);
}

TEST(WriteWav, UnwritablePlaceIsADataErrorNamingTheFile) {
  SpeechAudio audio;
  audio.sample_rate = 22050;
  audio.samples.assign(100, 0);
  testing::TempDir dir;
  const std::filesystem::path path = dir / "not_a_dir" / "x.wav";
  WriteWav(dir / "not_a_dir", audio);  // a regular file where the parent directory should be
  try {
    WriteWav(path, audio);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("x.wav"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WriteWav(dir / "empty.wav", SpeechAudio{}), UsageError);
}

}  // namespace
}  // namespace labial
