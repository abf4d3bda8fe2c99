#include "faces/export.h"

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "faces/arkit.h"
#include "faces/fap.h"
#include "faces/gltf.h"
#include "faces/lip_mesh.h"
#include "faces/rhubarb.h"

namespace labial::faces {

std::string FaceExportSummary::BriefReport() const {
  std::string out = fmt::format("{} export: {} ({} {})", FaceFormatName(format), path.string(),
                                frames, format == FaceFormat::kRhubarb ? "cues" : "frames");
  for (const std::string& note : notes) out += "\n  " + note;
  return out;
}

void CheckFaceExportPath(const std::filesystem::path& path, FaceFormat format) {
  const std::string ext = path.extension().string();
  const char* expected = "";
  bool ok = false;
  switch (format) {
    case FaceFormat::kArkit:
      ok = ext == ".csv", expected = ".csv";
      break;
    case FaceFormat::kFap:
      ok = ext == ".fap", expected = ".fap";
      break;
    case FaceFormat::kRhubarb:
      ok = ext == ".json" || ext == ".tsv", expected = ".json or .tsv";
      break;
    case FaceFormat::kGltf:
      ok = ext == ".glb", expected = ".glb (binary glTF)";
      break;
  }
  if (!ok) {
    throw UsageError(fmt::format("--out {}: the {} export writes {}", path.string(),
                                 FaceFormatName(format), expected));
  }
}

FaceExportSummary WriteFaceExport(const std::filesystem::path& path, const ParamTracks& tracks,
                                  const PhoneSequence& phones, const ReferenceSet& refset,
                                  const Inventory& inventory, const FaceExportOptions& options) {
  CheckFaceExportPath(path, options.format);
  SpeakerValues speaker = SpeakerValuesFromReferenceSet(refset, inventory);
  ApplySpeakerOverrides(options.map_file, &speaker);
  FaceExportSummary summary;
  summary.format = options.format;
  summary.path = path;
  summary.frames = tracks.num_frames();
  summary.notes = speaker.notes;
  switch (options.format) {
    case FaceFormat::kArkit:
      WriteFileAtomically(path, ArkitCsv(tracks, LoadArkitMap(options.map_file), speaker));
      break;
    case FaceFormat::kFap: {
      const FapMap map = LoadFapMap(options.map_file);
      const FapUnits units =
          ResolveFapUnits(map, options.template_markers, options.template_source);
      summary.notes.push_back("FAP units: " + units.source);
      WriteFileAtomically(path, FapText(tracks, map, speaker, units));
      break;
    }
    case FaceFormat::kRhubarb: {
      const std::vector<MouthCue> cues =
          DecideMouthCues(tracks, phones, inventory, LoadRhubarbMap(options.map_file), speaker);
      summary.frames = cues.size();
      WriteFileAtomically(path, path.extension() == ".tsv" ? RhubarbTsv(cues)
                                                           : RhubarbJson(cues, options.sound_file));
      break;
    }
    case FaceFormat::kGltf: {
      const LipMesh mesh = BuildLipMesh(LoadGltfMap(options.map_file), speaker);
      WriteFileAtomically(path, GltfBinary(mesh, tracks, options.name));
      break;
    }
  }
  return summary;
}

}  // namespace labial::faces
