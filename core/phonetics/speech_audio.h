#ifndef LABIAL_CORE_PHONETICS_SPEECH_AUDIO_H_
#define LABIAL_CORE_PHONETICS_SPEECH_AUDIO_H_

// Text spoken by espeak-ng with its timed phonemes: one synthesis through libespeak-ng's C API
// (synchronous mode, a synth callback collecting the samples and the phoneme and word events
// with their sample positions; core/phonetics/phonemize.h maps the events onto the inventory), so
// that the phones' times are those of the audio, sample for sample. Lips synthesised from these
// phones move in sync with the sound.
//
//   SpokenText spoken = Speak("Bonjour", inventory, options);
//   WriteWav("speech.wav", spoken.audio);

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/phonetics/phonemize.h"

namespace labial {

// Mono 16-bit PCM audio.
struct SpeechAudio {
  std::vector<std::int16_t> samples;
  int sample_rate = 0;  // Hz
  double duration_s() const {
    return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0.0;
  }
};

struct SpokenText {
  PhoneSequence phones;  // times in s from the audio's first sample
  SpeechAudio audio;
  PhonemizeSummary summary;  // without its copy of the audio
};

// Speaks `text` (UTF-8) with espeak-ng. Throws as Phonemize does (DataError for an espeak-ng
// failure, a missing voice or an unmapped phoneme; UsageError for bad options).
SpokenText Speak(std::string_view text, const Inventory& inventory, PhonemizeOptions options,
                 const PronunciationLexicon* lexicon = nullptr);

// Writes the audio as a WAV file (RIFF, PCM 16-bit, mono) through libsndfile, atomically.
// Throws DataError naming the file when it cannot be written, UsageError for empty audio.
void WriteWav(const std::filesystem::path& path, const SpeechAudio& audio);

}  // namespace labial

#endif  // LABIAL_CORE_PHONETICS_SPEECH_AUDIO_H_
