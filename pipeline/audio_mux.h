#ifndef LABIAL_PIPELINE_AUDIO_MUX_H_
#define LABIAL_PIPELINE_AUDIO_MUX_H_

// A video with a sound track added (libavformat, libavcodec): the video stream is copied as it is
// (no re-encoding), the audio is encoded with Vorbis (libvorbis) and interleaved by time, so that
// a player shows the lips and plays the speech together. The container follows the output's
// extension: .webm or .mkv (Matroska; VP8 and Vorbis are what WebM allows, and browsers play it).

#include <filesystem>

#include "core/phonetics/speech_audio.h"

namespace labial::pipeline {

// Writes `out` (not atomically: the caller writes to a temporary) from the video of `video_in`
// and `audio`, whose sample 0 is at time `audio_start_s` on the video's clock (the video's first
// frame is at 0; samples before 0 are dropped). `name` is the file named in errors. Throws
// DataError when the input cannot be read or the output written, UsageError for an extension
// other than .webm or .mkv or for empty audio.
void MuxAudio(const std::filesystem::path& video_in, const SpeechAudio& audio, double audio_start_s,
              const std::filesystem::path& out, const std::filesystem::path& name);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_AUDIO_MUX_H_
