#ifndef LABIAL_PIPELINE_LIP_ANIMATION_H_
#define LABIAL_PIPELINE_LIP_ANIMATION_H_

// A short video of a 2D lip outline driven by the four labial parameters: a front view (mouth
// width from ST, opening from LA, chin from JA) and a profile (lips forward by PR), one face per
// track side by side (e.g. measured beside predicted), with the current phone and time written
// under them. For the report: a reader sees at once whether closures close and rounding rounds.

#include <filesystem>
#include <string>
#include <vector>

#include "core/phonetics/speech_audio.h"
#include "core/tracks.h"

namespace labial::pipeline {

struct LipAnimationOptions {
  double fps = 30.0;               // video frame rate, Hz (the tracks are interpolated to it)
  int face_width_px = 360;         // width of one face panel
  int height_px = 400;             // video height
  double px_per_mm = 5.0;          // drawing scale
  double neutral_width_mm = 50.0;  // mouth width at ST = 0 deviation
  bool Check() const;
};

struct AnimatedTrack {
  std::string label;  // "measured", "predicted"
  ParamTracks params;
};

struct TimedLabel {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string label;
};

// Writes a WebM (VP8) video of the tracks' common time span, atomically. Parameters that a track
// lacks (unavailable or gap) are drawn at their neutral value. With `audio` (not owned; sample 0
// at time 0 of the tracks' clock, e.g. espeak-ng's speech of the phones), the video carries it as
// a Vorbis sound track in sync with the lips (pipeline/audio_mux.h; .webm or .mkv). Throws
// DataError naming the file when the video cannot be written, UsageError for no tracks or bad
// options.
void WriteLipAnimation(const std::filesystem::path& path, const std::vector<AnimatedTrack>& tracks,
                       const std::vector<TimedLabel>& phones,
                       const LipAnimationOptions& options = LipAnimationOptions(),
                       const SpeechAudio* audio = nullptr);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_LIP_ANIMATION_H_
