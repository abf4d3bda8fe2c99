#ifndef LABIAL_FACES_FACE_MAP_H_
#define LABIAL_FACES_FACE_MAP_H_

// The mapping layer of the face exports: how labial's four parameters (LA, PR, ST, JA in mm) become
// the values of a talking-head format. Every mapping is data, one YAML file per format in
// data/faces/ (documented field by field in data/faces/README.md), overridable by a user's file
// (`labial synth --face-map FILE.yaml`) that replaces only the entries it names.
//
// A mapping never holds a speaker's millimetres: its terms refer to the speaker's values by name
// ("closure", "rest", "min", "max" of a parameter), which SpeakerValues takes from the reference
// set (its ParamRange per parameter and its phoneme statistics), so that one mapping fits every
// speaker.

#include <array>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "training/reference_set.h"

namespace labial::faces {

enum class FaceFormat { kArkit, kFap, kRhubarb, kGltf };
// "arkit", "fap", "rhubarb", "gltf".
const char* FaceFormatName(FaceFormat format);
// Parses a name of FaceFormatName; false for anything else.
bool ParseFaceFormat(const std::string& name, FaceFormat* format);

// The speaker's values the mappings refer to, mm, per parameter (LabialParam order).
struct SpeakerValues {
  // The reference set's ParamRange: min and max over the training data.
  std::array<double, kNumLabialParams> min_mm{};
  std::array<double, kNumLabialParams> max_mm{};
  std::array<bool, kNumLabialParams> available = {true, true, true, true};
  // The rest posture: the mean at the centre of the pauses ("_" statistics), else the mean over
  // every phoneme's samples, else the middle of the range.
  std::array<double, kNumLabialParams> rest_mm{};
  // LA at a bilabial closure: the mean at the centre of the bilabials (place=bilabial), weighted
  // by their occurrences; else LA's minimum. The same value for every parameter's "closure".
  double closure_mm = 0.0;
  // Where each value came from, for the log ("LA closure: 12 bilabial segments").
  std::vector<std::string> notes;

  // The value named `name` of `param`: "min", "max", "rest", "closure". Throws DataError naming
  // `where` for any other name.
  double Value(LabialParam param, const std::string& name, const std::string& where) const;
};

// The values of `refset` (bilabials selected in `inventory`).
SpeakerValues SpeakerValuesFromReferenceSet(const ReferenceSet& refset, const Inventory& inventory);

// A point on a parameter's axis: a speaker value by name plus an offset, or a number of mm.
struct Anchor {
  std::string name;  // "min", "max", "rest", "closure"; empty: `mm` alone
  double mm = 0.0;   // the offset added to the named value, or the value itself
  double Resolve(LabialParam param, const SpeakerValues& speaker, const std::string& where) const;
};

// One linear term of a channel: gain * (p - from) / (to - from) when `to` is set (a fraction of
// the span between two anchors), else gain * (p - from) in mm.
struct Term {
  LabialParam param = LabialParam::kLA;
  Anchor from;
  std::optional<Anchor> to;
  double gain = 1.0;
};

// One output value: the sum of its terms plus `offset`, clamped to [min, max]. A term on a
// parameter that is NaN (not available, a gap) contributes 0.
struct Channel {
  std::string name;
  std::vector<Term> terms;
  double offset = 0.0;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string where;  // "data/faces/arkit.yaml: blendshapes.JawOpen", for messages
};

// A channel with its anchors resolved for one speaker: fast per frame.
class ResolvedChannel {
 public:
  ResolvedChannel(const Channel& channel, const SpeakerValues& speaker);
  // The channel's value for one frame of the four parameters (mm).
  double Eval(const double* params) const;
  const std::string& name() const { return name_; }

 private:
  struct Linear {
    int param;
    double from, scale;  // contribution = (p - from) * scale
  };
  std::string name_;
  std::vector<Linear> terms_;
  double offset_, min_, max_;
};

struct ArkitMap {
  // Live Link Face's timecode rate (frames per second of the HH:MM:SS:FF part).
  double timecode_fps = 60.0;
  std::vector<Channel> blendshapes;  // by their Live Link Face names; the others are 0
};

// FAP units from the speaker's neutral face, mm (each FAPU is the distance / 1024).
struct FapUnits {
  double mns_mm = 0.0;  // mouth-nose separation
  double mw_mm = 0.0;   // mouth width
  std::string source;   // how they were obtained, for the log
};

struct FapMap {
  std::string name = "labial";  // the NAME of the file's header line
  // Explicit FAP units (NaN: from the template).
  double mns_mm = std::numeric_limits<double>::quiet_NaN();
  double mw_mm = std::numeric_limits<double>::quiet_NaN();
  // The template's markers: MW = |corners[0] - corners[1]|, MNS = |nose_base - upper_lip| with
  // the first of `nose_base` the template has (feature points 8.3/8.4, 9.15 and 2.2).
  std::vector<std::string> mouth_corners = {"LC", "RC"};
  std::string upper_lip = "UL";
  std::vector<std::string> nose_base = {"SN", "NS", "NBASE"};
  // MNS / MW when the template has no nose-base marker (NaN: then it is an error).
  double mns_over_mw = std::numeric_limits<double>::quiet_NaN();
  struct Fap {
    int number = 0;    // 3..68
    std::string unit;  // "MNS" or "MW"
    Channel channel;   // in mm; divided by unit / 1024 and rounded
  };
  std::vector<Fap> faps;
};

struct RhubarbMap {
  // Phones that decide their shape outright, first match wins (FeatureQuery over the inventory).
  struct PhoneRule {
    std::string shape;
    std::string features;  // "place=bilabial"
    double min_duration_s = 0.0;
    std::string where;  // "data/faces/rhubarb.yaml: phones[0]", for messages
  };
  std::vector<PhoneRule> phone_rules;
  std::string pause_shape = "X";
  double rest_pause_s = 0.15;  // pauses at least this long are the rest shape
  Channel openness;            // 0 closed .. 1 wide open
  Channel rounding;            // 0 spread/neutral .. 1 fully protruded
  // Shapes decided from the trajectories, first match wins; an unset bound does not apply.
  struct ShapeRule {
    std::string shape;
    double openness_min = -std::numeric_limits<double>::infinity();
    double openness_max = std::numeric_limits<double>::infinity();
    double rounding_min = -std::numeric_limits<double>::infinity();
    double rounding_max = std::numeric_limits<double>::infinity();
  };
  std::vector<ShapeRule> shape_rules;
  std::string default_shape = "B";
};

struct GltfMap {
  // The mesh's neutral mouth, mm: width at the corners, lip heights (vermilion), chin depth below
  // the lower lip.
  double mouth_width_mm = 50.0;
  double upper_lip_height_mm = 8.0;
  double lower_lip_height_mm = 10.0;
  double chin_height_mm = 30.0;
  int contour_points = 24;  // points per lip contour (even, >= 8)
  // One morph target per entry: its weight runs from 0 at `from` to 1 at `to` (the mesh's base is
  // every parameter at its `from`).
  struct Target {
    std::string name;
    LabialParam param = LabialParam::kLA;
    Anchor from, to;
  };
  std::vector<Target> targets;
};

// The mapping of `format`: data/faces/<format>.yaml, with `user_file` (when not empty) merged on
// top (its maps replace the built-in entries they name, recursively; anything else it sets
// replaces the built-in value). Throws DataError naming the file and line of a bad entry.
ArkitMap LoadArkitMap(const std::filesystem::path& user_file = {});
FapMap LoadFapMap(const std::filesystem::path& user_file = {});
RhubarbMap LoadRhubarbMap(const std::filesystem::path& user_file = {});
GltfMap LoadGltfMap(const std::filesystem::path& user_file = {});

// A user file's `speaker:` section (any of LA/PR/ST/JA: {min, max, rest} and closure, mm)
// overrides the reference set's values; a no-op without a user file or section.
void ApplySpeakerOverrides(const std::filesystem::path& user_file, SpeakerValues* speaker);

}  // namespace labial::faces

#endif  // LABIAL_FACES_FACE_MAP_H_
