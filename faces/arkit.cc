#include "faces/arkit.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"

namespace labial::faces {

// Checked against Live Link Face CSV readers (the header as recorded by the app: Timecode,
// BlendShapeCount, then these names in this order, then the rotations).
const std::array<std::string_view, 52> kLiveLinkBlendshapes = {
    "EyeBlinkLeft",
    "EyeLookDownLeft",
    "EyeLookInLeft",
    "EyeLookOutLeft",
    "EyeLookUpLeft",
    "EyeSquintLeft",
    "EyeWideLeft",
    "EyeBlinkRight",
    "EyeLookDownRight",
    "EyeLookInRight",
    "EyeLookOutRight",
    "EyeLookUpRight",
    "EyeSquintRight",
    "EyeWideRight",
    "JawForward",
    "JawRight",
    "JawLeft",
    "JawOpen",
    "MouthClose",
    "MouthFunnel",
    "MouthPucker",
    "MouthRight",
    "MouthLeft",
    "MouthSmileLeft",
    "MouthSmileRight",
    "MouthFrownLeft",
    "MouthFrownRight",
    "MouthDimpleLeft",
    "MouthDimpleRight",
    "MouthStretchLeft",
    "MouthStretchRight",
    "MouthRollLower",
    "MouthRollUpper",
    "MouthShrugLower",
    "MouthShrugUpper",
    "MouthPressLeft",
    "MouthPressRight",
    "MouthLowerDownLeft",
    "MouthLowerDownRight",
    "MouthUpperUpLeft",
    "MouthUpperUpRight",
    "BrowDownLeft",
    "BrowDownRight",
    "BrowInnerUp",
    "BrowOuterUpLeft",
    "BrowOuterUpRight",
    "CheekPuff",
    "CheekSquintLeft",
    "CheekSquintRight",
    "NoseSneerLeft",
    "NoseSneerRight",
    "TongueOut",
};
const std::array<std::string_view, 9> kLiveLinkRotations = {
    "HeadYaw",     "HeadPitch",   "HeadRoll",      "LeftEyeYaw",   "LeftEyePitch",
    "LeftEyeRoll", "RightEyeYaw", "RightEyePitch", "RightEyeRoll",
};

std::string LiveLinkTimecode(double t, double fps) {
  const double frames = std::max(0.0, t) * fps;
  // Sub-frames in thousandths, rounded once so that .999.5 carries into the next frame.
  const auto thousandths = static_cast<long long>(std::llround(frames * 1000.0));
  const long long whole = thousandths / 1000;
  const int fps_whole = static_cast<int>(std::lround(fps));
  const long long seconds = whole / fps_whole;
  return fmt::format("{:02d}:{:02d}:{:02d}:{:02d}.{:03d}", seconds / 3600, (seconds / 60) % 60,
                     seconds % 60, whole % fps_whole, thousandths % 1000);
}

std::string ArkitCsv(const ParamTracks& tracks, const ArkitMap& map, const SpeakerValues& speaker) {
  // Column of each mapped blendshape.
  std::vector<std::pair<int, ResolvedChannel>> channels;
  for (const Channel& channel : map.blendshapes) {
    int column = -1;
    for (std::size_t i = 0; i < kLiveLinkBlendshapes.size(); ++i) {
      if (kLiveLinkBlendshapes[i] == channel.name) column = static_cast<int>(i);
    }
    if (column < 0) {
      throw DataError(channel.where, "",
                      "'" + channel.name +
                          "' is not one of ARKit's 52 blendshapes as Live Link Face names them "
                          "(EyeBlinkLeft ... TongueOut, data/faces/README.md)");
    }
    channels.emplace_back(column, ResolvedChannel(channel, speaker));
  }
  std::string out = "Timecode,BlendShapeCount";
  for (std::string_view name : kLiveLinkBlendshapes)
    fmt::format_to(std::back_inserter(out), ",{}", name);
  for (std::string_view name : kLiveLinkRotations)
    fmt::format_to(std::back_inserter(out), ",{}", name);
  out += '\n';
  const int count = static_cast<int>(kLiveLinkBlendshapes.size() + kLiveLinkRotations.size());
  std::array<double, 52> weights{};
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    double params[kNumLabialParams];
    for (int p = 0; p < kNumLabialParams; ++p)
      params[p] = tracks.values(static_cast<Eigen::Index>(f), p);
    weights.fill(0.0);
    for (const auto& [column, channel] : channels)
      weights[column] = std::clamp(channel.Eval(params), 0.0, 1.0);  // ARKit's range
    fmt::format_to(std::back_inserter(out), "{},{}",
                   LiveLinkTimecode(tracks.time(f) - tracks.start_s, map.timecode_fps), count);
    for (double w : weights) fmt::format_to(std::back_inserter(out), ",{:.6f}", w);
    for (std::size_t r = 0; r < kLiveLinkRotations.size(); ++r) out += ",0.000000";
    out += '\n';
  }
  return out;
}

}  // namespace labial::faces
