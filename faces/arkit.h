#ifndef LABIAL_FACES_ARKIT_H_
#define LABIAL_FACES_ARKIT_H_

// ARKit blendshape weights in [0, 1], as the CSV that Epic's Live Link Face app records (and
// Unreal's MetaHuman tools and Blender add-ons import): a `Timecode` column HH:MM:SS:FF.mmm (FF
// the frame at ArkitMap::timecode_fps, .mmm the sub-frame in thousandths), `BlendShapeCount` (61:
// the 52 blendshapes and 9 rotations), the 52 blendshapes with the app's capitalised names in its
// order, then HeadYaw, HeadPitch, HeadRoll, LeftEyeYaw, LeftEyePitch, LeftEyeRoll, RightEyeYaw,
// RightEyePitch, RightEyeRoll, all at rest (0). One row per frame of the trajectories.

#include <array>
#include <string>
#include <string_view>

#include "core/tracks.h"
#include "faces/face_map.h"

namespace labial::faces {

// The 52 blendshapes in Live Link Face's column order, and the 9 rotation columns.
extern const std::array<std::string_view, 52> kLiveLinkBlendshapes;
extern const std::array<std::string_view, 9> kLiveLinkRotations;

// "HH:MM:SS:FF.mmm" of time t (s, >= 0) at `fps` timecode frames per second.
std::string LiveLinkTimecode(double t, double fps);

// The CSV of `tracks` (time from tracks.start_s). Throws DataError naming the map entry of a
// blendshape that is not one of the 52.
std::string ArkitCsv(const ParamTracks& tracks, const ArkitMap& map, const SpeakerValues& speaker);

}  // namespace labial::faces

#endif  // LABIAL_FACES_ARKIT_H_
