#include "core/phonetics/speech_audio.h"

#include <fmt/format.h>
#include <sndfile.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial {

SpokenText Speak(std::string_view text, const Inventory& inventory, PhonemizeOptions options,
                 const PronunciationLexicon* lexicon) {
  options.keep_audio = true;
  SpokenText spoken;
  spoken.phones = Phonemize(text, inventory, options, lexicon, &spoken.summary);
  spoken.audio.samples = std::move(spoken.summary.audio);
  spoken.audio.sample_rate = spoken.summary.sample_rate;
  spoken.summary.audio.clear();
  return spoken;
}

void WriteWav(const std::filesystem::path& path, const SpeechAudio& audio) {
  if (audio.samples.empty() || audio.sample_rate <= 0) {
    throw UsageError(fmt::format("{}: no audio to write", path.string()));
  }
  AtomicFile out(path);
  SF_INFO info{};
  info.samplerate = audio.sample_rate;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* file = sf_open(out.temp_path().c_str(), SFM_WRITE, &info);
  if (file == nullptr) {
    throw DataError(path, "", fmt::format("cannot open for writing: {}", sf_strerror(nullptr)));
  }
  const auto count = static_cast<sf_count_t>(audio.samples.size());
  const sf_count_t written = sf_write_short(file, audio.samples.data(), count);
  const std::string error = sf_strerror(file);
  if (sf_close(file) != 0 || written != count) {
    throw DataError(path, "", fmt::format("wrote {} of {} samples: {}", written, count, error));
  }
  out.Commit();
}

}  // namespace labial
