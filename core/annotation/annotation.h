#ifndef LABIAL_CORE_ANNOTATION_ANNOTATION_H_
#define LABIAL_CORE_ANNOTATION_ANNOTATION_H_

// Time-aligned annotations (phone segmentations) and their file formats:
//   .TextGrid  Praat TextGrid, long and short text forms; UTF-8, or UTF-16 LE/BE with a BOM (as
//              Praat writes files that hold non-ASCII text). Written in the long form, UTF-8
//              without BOM by default (Praat reads it), or UTF-16 BE with a BOM on request (what
//              Praat writes for non-ASCII text, for tools that expect it).
//   .lab       HTK/HTS label file: "start end label" per line. One tier. Written in HTK's 100 ns
//              units (integers); read in 100 ns units or in seconds (as WaveSurfer, Audacity and
//              many scripts write them), decided from the file (LabUnits) or given. Empty (pause)
//              intervals are not written: they are gaps, which readers of a tier accept; the
//              TextGrid writer fills gaps with empty intervals.
//   .pho       MBROLA: "phoneme duration_ms [position_% pitch_Hz]..." per line, ';' comments; one
//              tier starting at 0 s; pauses and gaps are written "_" and read back as empty labels.
//   .json      {"xmin":0,"xmax":2.3,"tiers":[{"name":"phones","intervals":
//              [{"start":0.0,"end":0.12,"label":"y"}, ...]}]}
// The format is chosen by the file's extension (case-insensitive).
//
// Errors in files are DataError naming the file and the line (or byte) and what was expected.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace labial {

// One labelled stretch of time. An empty label is a pause (silence, unlabelled stretch).
struct Interval {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string label;
  // Pitch targets of MBROLA .pho lines: (position in % of the interval, F0 in Hz). Empty for the
  // other formats (TextGrid, lab and JSON do not store them; JSON keeps them when present).
  std::vector<std::pair<double, double>> pitch;
  // The line of the source file this interval was read from (its text/label line), 0 when unknown.
  std::size_t line = 0;

  double duration_s() const { return end_s - start_s; }
  bool is_pause() const { return label.empty(); }
};

// A named interval tier. Point tiers (Praat TextTier) are read with start_s == end_s.
struct Tier {
  std::string name;
  std::filesystem::path source_file;  // the file it was read from, for errors; empty otherwise
  bool is_point_tier = false;
  std::vector<Interval> intervals;
};

struct Annotation {
  double xmin = 0.0;  // s
  double xmax = 0.0;  // s
  std::vector<Tier> tiers;

  // The tier of that name, or nullptr.
  const Tier* FindTier(std::string_view name) const;
  // The first interval tier, or nullptr.
  const Tier* FirstIntervalTier() const;
};

enum class AnnotationFormat { kTextGrid, kLab, kPho, kJson };

// By extension: .TextGrid, .lab, .pho, .json (case-insensitive). Throws DataError naming the file
// for any other extension.
AnnotationFormat FormatFromPath(const std::filesystem::path& path);
const char* AnnotationFormatName(AnnotationFormat format);

// Checks that intervals of each interval tier are ordered, non-overlapping, non-negative and of
// positive duration (start_s < end_s: a zero-length or reversed interval is an error), with a
// tolerance of 1e-9 s. Gaps between intervals are allowed. Throws DataError naming `file` and the
// interval's source line (Interval::line), or "interval N of tier NAME" when the line is unknown.
void ValidateTier(const Tier& tier, const std::filesystem::path& file);
void ValidateAnnotation(const Annotation& annotation, const std::filesystem::path& file);

// The time units of a .lab file. kAuto decides from the file:
//   - a time with a fraction ("0.125") anywhere: seconds;
//   - integers only, all below 10 000: seconds too ("0 1 a" is 1 s, not 100 ns: in 100 ns units the
//     whole file would last under 1 ms, less than one HTK frame of 50 000 or 100 000 units);
//   - other integers: HTK 100 ns units.
// The decision is logged (info), naming the file and the reason; kSeconds or kHtk impose a unit
// (`--lab-units seconds|htk`, the manifest's annotation `units`).
enum class LabUnits { kAuto, kSeconds, kHtk };
// "auto", "seconds", "htk" -> units; false for anything else.
bool ParseLabUnits(std::string_view name, LabUnits* units);
const char* LabUnitsName(LabUnits units);
// The units kAuto chooses for these time fields, and why ("they have fractions").
LabUnits DecideLabUnits(const std::vector<std::string_view>& times, std::string* reason = nullptr);

// How annotation files are read (the options that apply to their format).
struct AnnotationReadOptions {
  LabUnits lab_units = LabUnits::kAuto;
};

// Parsers of in-memory text. `file` names the source in errors. Each validates what it reads.
// TextGrid text may be UTF-8 (with or without BOM) or UTF-16 LE/BE with a BOM; other bytes that are
// not valid UTF-8 give a DataError naming the line and byte.
Annotation ParseTextGrid(std::string_view bytes, const std::filesystem::path& file);
Annotation ParseLab(std::string_view text, const std::filesystem::path& file,
                    LabUnits units = LabUnits::kAuto);
Annotation ParsePho(std::string_view text, const std::filesystem::path& file);
Annotation ParseJson(std::string_view text, const std::filesystem::path& file);

enum class TextEncoding { kUtf8, kUtf16BigEndian };

// Serialisers. Lab and Pho write one tier (`tier_name` or, when empty, the first interval tier);
// pho fills gaps between intervals with "_" pauses so that times survive. TextGridToBytes returns
// the encoded long-form file; gaps between intervals become empty intervals, and times are written
// with 17 significant digits (exact round trip).
std::string TextGridToBytes(const Annotation& annotation,
                            TextEncoding encoding = TextEncoding::kUtf8);
std::string LabToText(const Annotation& annotation, std::string_view tier_name = {});
std::string PhoToText(const Annotation& annotation, std::string_view tier_name = {});
std::string JsonToText(const Annotation& annotation);

// Reads a file in the format of its extension (FormatFromPath). Throws DataError naming the file:
// missing, empty, malformed, wrong encoding, invalid intervals.
Annotation ReadAnnotation(const std::filesystem::path& path,
                          const AnnotationReadOptions& options = {});
// Writes atomically (AtomicFile) in the format of the extension (TextGrids in `encoding`).
void WriteAnnotation(const Annotation& annotation, const std::filesystem::path& path,
                     TextEncoding encoding = TextEncoding::kUtf8);

// Reads a file and returns the tier named `tier_name`, or the first interval tier when it is
// empty. Throws DataError naming the file when the tier is absent (listing the tiers present).
Tier ReadPhoneTier(const std::filesystem::path& path, std::string_view tier_name = {},
                   const AnnotationReadOptions& options = {});

// UTF-16 (with BOM) or UTF-8 (BOM stripped) bytes -> UTF-8. Throws DataError naming `file` and the
// byte offset of the first invalid sequence. Exposed for tests and other text readers.
std::string DecodeTextToUtf8(std::string_view bytes, const std::filesystem::path& file);

}  // namespace labial

#endif  // LABIAL_CORE_ANNOTATION_ANNOTATION_H_
