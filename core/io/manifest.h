#ifndef LABIAL_CORE_IO_MANIFEST_H_
#define LABIAL_CORE_IO_MANIFEST_H_

// The corpus manifest (YAML): one speaker's recordings, rig, marker map and items. The schema,
// every key, its defaults and the error messages are documented in corpus_manifest/MANIFEST.md;
// corpus_manifest/example.yaml is a valid example.
//
// LoadManifest checks everything before any work starts and reports ALL problems at once in one
// ManifestError (a DataError), one line per problem: "FILE: line N: problem".
//
// Paths: in a loaded Manifest every path is absolute (resolved against the manifest's folder).
// When a Manifest is built in memory (the simulator), paths may be relative: they are then taken
// relative to the folder of the manifest file WriteManifest writes; absolute paths are written
// relative to that folder.

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/annotation/annotation.h"
#include "core/error.h"
#include "core/tracks.h"

namespace labial {

// The `labial_manifest:` version this code reads and writes.
inline constexpr int kManifestVersion = 1;

// Item categories of the training corpus (corpus_manifest/MANIFEST.md): isolated vowels, CV, VCV,
// VCCV (and VCCCV) logatoms, sentences.
enum class ItemCategory { kVowel, kCv, kVcv, kVccv, kSentence };
inline constexpr int kNumItemCategories = 5;
// "vowel", "cv", "vcv", "vccv", "sentence".
const char* ItemCategoryName(ItemCategory category);
bool ParseItemCategory(std::string_view name, ItemCategory* category);

enum class Split { kTrain, kTest };
// "train", "test".
const char* SplitName(Split split);
bool ParseSplit(std::string_view name, Split* split);

// A file named by the manifest, with its optional checksum.
struct ManifestFile {
  std::filesystem::path path;
  std::string sha256;  // 64 lowercase hex digits, or empty (not checked)
  bool empty() const { return path.empty(); }
};

struct Speaker {
  std::string id;               // required, e.g. "spk01"
  std::string language = "fr";  // inventory language code (data/phonetics/<language>...)
};

// Chessboard images for `labial calibrate`.
struct CalibrationImages {
  // Glob patterns (`*` and `?` in the file name only), e.g. "calib/left*.png".
  std::filesystem::path left_pattern;
  std::filesystem::path right_pattern;
  int board_cols = 0;      // inner corners along the board's width  ("9x6": 9)
  int board_rows = 0;      // inner corners along its height          ("9x6": 6)
  double square_mm = 0.0;  // side of one square, mm
  // Filled by LoadManifest: the matching files, sorted by name; left and right pair up by rank.
  std::vector<std::filesystem::path> left_files;
  std::vector<std::filesystem::path> right_files;
};

// The stereo rig: an existing calibration file, or chessboard images to calibrate from.
struct Rig {
  ManifestFile calibration;  // `rig: {calibration: FILE}` (from `labial calibrate`), or empty
  std::optional<CalibrationImages> calibration_images;
  bool has_calibration_file() const { return !calibration.empty(); }
};

// One marker of the speaker's template: its mean position in the head frame.
struct TemplateMarker {
  std::string name;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
};

// How one labial parameter is computed from markers (the marker map: data, not code).
enum class MappingKind {
  // Distance between two markers: Euclidean, or, with an axis, the signed component of
  // (second - first) along it.
  kDistance,
  // Coordinate of the markers' mean position along an axis (axis required).
  kMeanOf,
};

struct ParamMapping {
  MappingKind kind = MappingKind::kDistance;
  std::vector<std::string> markers;  // distance: exactly 2; mean_of: 1 or more
  int axis = -1;                     // 0 x, 1 y, 2 z of the head frame; -1 none
  int axis_sign = 1;                 // -1 for "-x", "-y", "-z"
  // Deviation from the value at the mean marker positions (the template, or the item mean) instead
  // of the absolute value. Default: false for distance (closure is 0), true for mean_of.
  bool deviation = false;
  std::size_t line = 0;  // manifest line, for messages
};

struct MarkerSetup {
  // Optional template: inline list or a file (`template: {file: markers.yaml}`).
  std::vector<TemplateMarker> template_markers;
  ManifestFile template_file;  // empty when inline or absent
  // Head-motion reference markers (forehead, nose); at least 3 for a rigid alignment.
  std::vector<std::string> rigid;
  // Per LabialParam (LA, PR, ST, JA); nullopt when the manifest does not map it.
  std::array<std::optional<ParamMapping>, kNumLabialParams> params;

  bool has_template() const { return !template_markers.empty(); }
  bool IsRigid(const std::string& name) const;
  const std::optional<ParamMapping>& mapping(LabialParam p) const {
    return params[static_cast<int>(p)];
  }
};

// 2D marker detection settings for stereo recordings.
struct DetectionSettings {
  double marker_size_px = 10.0;  // expected marker diameter in image pixels
  double contrast = 0.15;        // minimum marker/skin contrast, fraction of full intensity (0..1)
  bool dark_markers = true;      // markers darker than the skin (`polarity: dark|bright`)
};

// A stereo recording: per camera an image sequence (a pattern with a printf integer field such as
// %05d, numbered from 0) or a video file.
struct StereoRecording {
  ManifestFile left;
  ManifestFile right;
  bool left_is_sequence() const { return IsImageSequencePattern(left.path); }
  bool right_is_sequence() const { return IsImageSequencePattern(right.path); }
  // Filled by LoadManifest for image sequences: consecutive frames found from 0 (per camera).
  std::size_t left_frames = 0;
  std::size_t right_frames = 0;
  static bool IsImageSequencePattern(const std::filesystem::path& path);
};

// Formats of already-measured tracks, by file extension.
enum class TracksFormat {
  kLabialHdf5,  // .h5 / .hdf5: our track file (core/io/track_file.h)
  kC3d,         // .c3d
  kTrc,         // .trc
  kTdf,         // .tdf (BTS: 2D centroids + calibration)
  kEmaMat,      // .mat (Haskins EMA)
  kEmuJson,     // .json (EMU bundle)
};
const char* TracksFormatName(TracksFormat format);  // "h5", "c3d", "trc", "tdf", "mat", "json"
// From the extension (case-insensitive); false when unknown.
bool TracksFormatFromPath(const std::filesystem::path& path, TracksFormat* format);

struct TracksRecording {
  ManifestFile file;
  // The item (or trial) inside a file holding several; empty: the manifest item's own id for .h5,
  // the whole file otherwise.
  std::string item;
  TracksFormat format = TracksFormat::kLabialHdf5;
};

struct ItemAnnotation {
  ManifestFile file;
  std::string tier;  // TextGrid tier name; empty: the first interval tier
  // How to read it: `units: seconds|htk` imposes the time units of a .lab file (default: decided
  // from the file, core/annotation/annotation.h). Pass it to ReadPhoneTier.
  AnnotationReadOptions read = {};
};

enum class RecordingKind { kStereo, kTracks };

struct ManifestItem {
  std::string id;  // unique; letters, digits, '_', '-', '.'
  ItemCategory category = ItemCategory::kSentence;
  Split split = Split::kTrain;
  RecordingKind recording_kind = RecordingKind::kStereo;
  StereoRecording stereo;  // when recording_kind == kStereo
  TracksRecording tracks;  // when recording_kind == kTracks
  std::optional<ItemAnnotation> annotation;
  std::string text;      // optional orthographic text (sentences)
  std::size_t line = 0;  // manifest line of the item, for messages (0 when built in memory)
};

// What LoadManifest checked.
struct ManifestCheckStats {
  std::size_t files_checked = 0;     // files found on disk (each image sequence counts once)
  std::size_t frames_found = 0;      // images found across all image sequences
  std::size_t sha256_checked = 0;    // checksums computed and matched
  std::size_t annotations_read = 0;  // annotations read and valid (check_annotations)
};

struct Manifest {
  std::filesystem::path path;  // the manifest file (absolute); empty when built in memory
  std::filesystem::path dir;   // its folder: relative paths resolve against it
  std::string sha256;          // of the manifest file's bytes (for reference sets)
  int version = kManifestVersion;
  Speaker speaker;
  double rate_hz = 120.0;  // capture rate of stereo recordings, Hz
  std::optional<Rig> rig;  // required when any item is a stereo recording
  MarkerSetup markers;
  DetectionSettings detection;
  std::vector<ManifestItem> items;
  ManifestCheckStats stats;  // filled by LoadManifest

  // The item with this id, or nullptr.
  const ManifestItem* FindItem(const std::string& id) const;
  std::size_t CountItems(ItemCategory category, Split split) const;
};

struct ManifestLoadOptions {
  // Check that every named file exists (image sequences: at least frame 0).
  bool check_files = true;
  // Compute and compare the SHA-256 of every file that carries one (can be slow on videos).
  bool check_sha256 = true;
  // Read every annotation (core/annotation) and check that its tier exists and its intervals are
  // valid (only with check_files).
  bool check_annotations = true;
  // Every item must have an annotation (training needs them).
  bool require_annotations = false;
  bool Check() const { return true; }
};

// One problem found in a manifest.
struct ManifestProblem {
  std::filesystem::path file;  // the manifest, or the template file
  std::size_t line = 0;        // 1-based; 0 when the whole file is concerned
  std::string message;
  // "FILE: line N: message"
  std::string ToString() const;
};

// All problems of a manifest at once. what() has one line per problem ("FILE: line N: message");
// file() is the manifest; place() is the first problem's line.
class ManifestError : public DataError {
 public:
  explicit ManifestError(std::vector<ManifestProblem> problems);
  const std::vector<ManifestProblem>& problems() const { return problems_; }

 private:
  std::vector<ManifestProblem> problems_;
};

// Reads, validates and resolves a manifest. Throws ManifestError listing every problem: YAML
// syntax (with its line), unknown or missing keys, wrong types, duplicate item ids, unknown
// categories or splits, missing files, SHA-256 mismatches, a marker map or rigid list naming a
// marker the template lacks, a stereo item without a rig, ...
Manifest LoadManifest(const std::filesystem::path& path,
                      const ManifestLoadOptions& options = ManifestLoadOptions());

// The same from YAML text; `path` names it in messages and its folder resolves relative paths
// (it need not exist). Used by tests and the fuzzer.
Manifest ParseManifest(std::string_view yaml, const std::filesystem::path& path,
                       const ManifestLoadOptions& options = ManifestLoadOptions());

// The YAML text of a manifest, paths written relative to `dir` (see the note at the top).
// Deterministic: the same Manifest gives the same bytes.
std::string ManifestToYaml(const Manifest& manifest, const std::filesystem::path& dir);

// Writes ManifestToYaml(manifest, path's folder) atomically.
void WriteManifest(const std::filesystem::path& path, const Manifest& manifest);

}  // namespace labial

#endif  // LABIAL_CORE_IO_MANIFEST_H_
