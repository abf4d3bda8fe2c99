// labial manifest check FILE: validates a corpus manifest (every file, checksum, marker name) and
// prints a summary, or every problem (one line each: FILE: line N: problem) and exits with 1.
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/command.h"
#include "core/error.h"
#include "core/io/manifest.h"

namespace labial::cli {
namespace {

struct ManifestCheckFlags {
  std::string file;
  bool no_files = false;
  bool no_sha256 = false;
  bool require_annotations = false;
};

std::string MappingText(const ParamMapping& m) {
  static const char* kAxes[3] = {"x", "y", "z"};
  std::string text = m.kind == MappingKind::kDistance ? "distance(" : "mean_of(";
  for (std::size_t i = 0; i < m.markers.size(); ++i) text += (i ? "," : "") + m.markers[i];
  text += ")";
  if (m.axis >= 0) text += std::string(" along ") + (m.axis_sign < 0 ? "-" : "") + kAxes[m.axis];
  if (m.deviation) text += ", deviation";
  return text;
}

void PrintSummary(const Manifest& m) {
  std::printf("manifest: %s\n", m.path.c_str());
  std::printf("sha256:   %s\n", m.sha256.c_str());
  std::printf("speaker:  %s (language %s), %g Hz\n", m.speaker.id.c_str(),
              m.speaker.language.c_str(), m.rate_hz);
  if (!m.rig) {
    std::printf("rig:      none (tracks only)\n");
  } else if (m.rig->has_calibration_file()) {
    std::printf("rig:      calibration file %s\n", m.rig->calibration.path.c_str());
  } else if (m.rig->calibration_images) {
    const CalibrationImages& ci = *m.rig->calibration_images;
    std::printf("rig:      calibration images, %zu left / %zu right, board %dx%d, %g mm squares\n",
                ci.left_files.size(), ci.right_files.size(), ci.board_cols, ci.board_rows,
                ci.square_mm);
  }
  std::string rigid;
  for (const std::string& name : m.markers.rigid) rigid += " " + name;
  std::printf("markers:  template %zu%s, rigid:%s\n", m.markers.template_markers.size(),
              m.markers.template_file.empty()
                  ? ""
                  : (" from " + m.markers.template_file.path.string()).c_str(),
              rigid.empty() ? " none" : rigid.c_str());
  for (LabialParam p : kAllLabialParams) {
    const auto& mapping = m.markers.mapping(p);
    std::printf("  %s: %s\n", LabialParamName(p),
                mapping ? MappingText(*mapping).c_str() : "not mapped");
  }
  std::size_t train = 0, test = 0, stereo = 0, annotated = 0, frames = 0;
  std::map<std::string, std::size_t> formats;
  for (const ManifestItem& item : m.items) {
    (item.split == Split::kTrain ? train : test)++;
    if (item.annotation) ++annotated;
    if (item.recording_kind == RecordingKind::kStereo) {
      ++stereo;
      frames += item.stereo.left_frames;
    } else {
      ++formats[TracksFormatName(item.tracks.format)];
    }
  }
  std::printf("items:    %zu (train %zu, test %zu)\n", m.items.size(), train, test);
  std::printf("  %-9s %6s %6s\n", "category", "train", "test");
  for (int c = 0; c < kNumItemCategories; ++c) {
    const auto category = static_cast<ItemCategory>(c);
    std::printf("  %-9s %6zu %6zu\n", ItemCategoryName(category),
                m.CountItems(category, Split::kTrain), m.CountItems(category, Split::kTest));
  }
  std::string tracks;
  for (const auto& [format, count] : formats) {
    tracks += " " + format + " " + std::to_string(count);
  }
  std::printf("recordings: %zu stereo (%zu left frames found), %zu tracks%s%s%s\n", stereo, frames,
              m.items.size() - stereo, tracks.empty() ? "" : " (",
              tracks.c_str() + (tracks.empty() ? 0 : 1), tracks.empty() ? "" : ")");
  std::printf("annotations: %zu of %zu items (%zu read and valid)\n", annotated, m.items.size(),
              m.stats.annotations_read);
  std::printf("files checked: %zu (%zu images), SHA-256 verified: %zu\n", m.stats.files_checked,
              m.stats.frames_found, m.stats.sha256_checked);
  std::printf("OK\n");
}

void RunCheck(const ManifestCheckFlags& flags) {
  ManifestLoadOptions options;
  options.check_files = !flags.no_files;
  options.check_sha256 = !flags.no_sha256;
  options.require_annotations = flags.require_annotations;
  try {
    PrintSummary(LoadManifest(flags.file, options));
  } catch (const ManifestError& e) {
    for (const ManifestProblem& problem : e.problems()) {
      std::fprintf(stderr, "%s\n", problem.ToString().c_str());
    }
    throw DataError(flags.file, "",
                    std::to_string(e.problems().size()) +
                        (e.problems().size() == 1 ? " problem" : " problems") +
                        "; the manifest is not usable");
  }
}

void SetupManifest(CLI::App& app) {
  CLI::App* manifest =
      app.add_subcommand("manifest", "Corpus manifests (corpus_manifest/MANIFEST.md)");
  manifest->require_subcommand(1);
  auto flags = std::make_shared<ManifestCheckFlags>();
  CLI::App* check = manifest->add_subcommand(
      "check",
      "Check a manifest before any work: YAML, keys, files, image sequences, SHA-256, marker "
      "names. Prints a summary, or every problem and exits with 1");
  check->add_option("FILE", flags->file, "The manifest (YAML)")->required();
  check->add_flag("--no-files", flags->no_files, "Check the YAML only, not the files it names");
  check->add_flag("--no-sha256", flags->no_sha256, "Do not compute checksums");
  check->add_flag("--require-annotations", flags->require_annotations,
                  "Every item must name an annotation (training needs them)");
  DeferOn(check, [flags] { RunCheck(*flags); });
}

}  // namespace

LABIAL_REGISTER_COMMAND(20, SetupManifest);

}  // namespace labial::cli
