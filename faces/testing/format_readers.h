#ifndef LABIAL_FACES_TESTING_FORMAT_READERS_H_
#define LABIAL_FACES_TESTING_FORMAT_READERS_H_

// Readers of the four export formats, written from each format's documentation (not from
// labial's writers), for the tests to parse every export back. Each throws std::runtime_error
// with what it expected when the file breaks its format.
//   - Live Link Face CSV: the app's header and timecodes (faces/arkit.h says what they are);
//   - MPEG-4 FAP 2.1 text: as Greta's and Xface's players read it (header, 68-bit masks, frame
//     numbers, the values of the set FAPs);
//   - Rhubarb Lip Sync JSON and TSV, as Rhubarb's exporters write them;
//   - binary glTF 2.0 (header, chunks, accessors) after the Khronos specification.

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace labial::faces::testing {

struct LiveLinkTake {
  std::vector<std::string> header;
  std::vector<double> times_s;  // from the timecodes at `fps`
  std::map<std::string, std::vector<double>> columns;
};
LiveLinkTake ReadLiveLinkCsv(const std::filesystem::path& path, double fps);

struct FapFile {
  std::string version, name;
  double fps = 0.0;
  int num_frames = 0;
  std::vector<std::array<bool, 68>> masks;     // per frame
  std::vector<std::array<double, 68>> values;  // per frame, FAP k at index k - 1 (0 when unset)
};
FapFile ReadFapFile(const std::filesystem::path& path);

struct RhubarbCue {
  double start_s, end_s;
  std::string value;
};
struct RhubarbCues {
  std::string sound_file;
  double duration_s = 0.0;
  std::vector<RhubarbCue> cues;
};
RhubarbCues ReadRhubarbJson(const std::filesystem::path& path);
RhubarbCues ReadRhubarbTsv(const std::filesystem::path& path);

struct GlbMorphAnimation {
  std::vector<std::string> target_names;        // mesh.extras.targetNames
  std::vector<std::array<float, 3>> positions;  // the base mesh, m
  std::vector<std::vector<std::array<float, 3>>> target_offsets;
  std::vector<std::uint32_t> indices;
  std::vector<float> times_s;               // the weights sampler's input
  std::vector<std::vector<float>> weights;  // per target, per key
  std::string interpolation;
};
GlbMorphAnimation ReadGlb(const std::filesystem::path& path);

}  // namespace labial::faces::testing

#endif  // LABIAL_FACES_TESTING_FORMAT_READERS_H_
