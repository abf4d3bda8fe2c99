#ifndef LABIAL_PARAMS_EMA_IMPORT_H_
#define LABIAL_PARAMS_EMA_IMPORT_H_

// Readers of electromagnetic articulography (EMA) recordings: sensor positions become
// MarkerTracks (one "marker" per sensor, mm, already head-corrected), the phone segmentation a
// Tier.
//
//   .mat   MATLAB v5 struct arrays as the Haskins IEEE corpus ships them (libmatio): one variable,
//          a 1 x K struct with fields NAME, SRATE, SIGNAL (frames x >= 3: x, y, z [, angles]),
//          SOURCE, SENTENCE, WORDS, PHONES, LABELS. The entry with a 1-column SIGNAL is the audio;
//          every entry with >= 3 columns is a sensor (UL, LL, ML, JAW, ... whatever the lab used).
//          PHONES (struct array LABEL, OFFS = [start end] s) is the annotation (ARPAbet).
//   .json  EMU-webApp bundles: base64 SSFF tracks (one per sensor, columns *_posx, *_posy,
//          *_posz, ...); the sensor is named by the track's file extension (upper_lip,
//          lower_lip, jaw, ...). A frame whose values are all exactly zero is a sensor dropout and
//          becomes a gap (NaN), never data. The SEGMENT level "Segment" (or the first SEGMENT
//          level) gives the phones (SAMPA), times from sample offsets at the annotation's rate.
//
// Labels are kept exactly as the file has them (pauses such as "sp" or "<p:>" included); mapping
// them onto the phoneme inventory is core/phonetics' job.

#include <cstddef>
#include <filesystem>
#include <string>

#include "core/annotation/annotation.h"
#include "core/tracks.h"

namespace labial {

struct EmaRecording {
  std::string format;              // "mat" or "json" (the TracksFormatName of the file)
  std::string name;                // the trial's name (Haskins variable name, EMU bundle name)
  std::string sentence;            // orthographic text when the file carries it
  MarkerTracks sensors;            // frame kHead; NaN = gap (dropout)
  Tier phones;                     // empty intervals when the file has no segmentation
  std::string phone_set;           // "arpabet" (Haskins), "sampa" (EMU)
  std::size_t dropout_frames = 0;  // sensor frames turned into gaps (all-zero or NaN)
};

// Throws DataError naming the file and the place (variable, field, track, byte) on anything
// malformed: not a MAT v5 file, missing fields, sensors of different rates or lengths, bad
// base64, SSFF header errors, truncated data.
EmaRecording ReadHaskinsMat(const std::filesystem::path& path);
EmaRecording ReadEmuBundle(const std::filesystem::path& path);
// By extension: .mat or .json.
EmaRecording ReadEmaFile(const std::filesystem::path& path);

}  // namespace labial

#endif  // LABIAL_PARAMS_EMA_IMPORT_H_
