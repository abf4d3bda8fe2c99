#include "faces/face_map.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/data_dir.h"
#include "core/error.h"

namespace labial::faces {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormatNames[] = {"arkit", "fap", "rhubarb", "gltf"};

// The merged document of one format and where its entries came from.
class MapDocument {
 public:
  MapDocument(FaceFormat format, const fs::path& user_file)
      : builtin_(DataFile(fs::path("faces") / (std::string(FaceFormatName(format)) + ".yaml"))),
        user_(user_file) {
    root_ = Load(builtin_);
    if (!user_.empty()) {
      const YAML::Node over = Load(user_);
      if (!over.IsMap()) throw DataError(user_, "", "expected a YAML map of mapping entries");
      MergeInto(root_, over, "");
    }
    if (!root_.IsMap()) throw DataError(builtin_, "", "expected a YAML map of mapping entries");
  }

  const YAML::Node& root() const { return root_; }

  // The file a key path ("blendshapes.JawOpen") came from.
  const fs::path& FileOf(const std::string& path) const {
    for (const std::string& prefix : overridden_) {
      if (path == prefix || path.rfind(prefix + ".", 0) == 0 || path.rfind(prefix + "[", 0) == 0) {
        return user_;
      }
    }
    return builtin_;
  }
  // For an entry whose parts may come from both files: the user's file, noting the built-in one,
  // when the user's file sets any part of it.
  std::string WhereOf(const std::string& path) const {
    for (const std::string& prefix : overridden_) {
      if (prefix == path || prefix.rfind(path + ".", 0) == 0 || path.rfind(prefix + ".", 0) == 0) {
        return fmt::format("{} (over {}): {}", user_.string(), builtin_.string(), path);
      }
    }
    return builtin_.string() + ": " + path;
  }
  [[noreturn]] void Fail(const std::string& path, const YAML::Node& node,
                         const std::string& message) const {
    std::string place = path;
    if (node.IsDefined() && node.Mark().line >= 0) {
      place = fmt::format("line {}: {}", node.Mark().line + 1, path);
    }
    throw DataError(FileOf(path), place, message);
  }

  double Number(const YAML::Node& node, const std::string& path) const {
    try {
      return node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(path, node, "expected a number");
    }
  }
  std::string String(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar()) Fail(path, node, "expected a text value");
    return node.as<std::string>();
  }
  LabialParam Param(const YAML::Node& node, const std::string& path) const {
    LabialParam param;
    if (!node.IsScalar() || !ParseLabialParam(node.as<std::string>(), &param)) {
      Fail(path, node, "expected one of LA, PR, ST, JA");
    }
    return param;
  }

  // "closure", "rest+2.5", "max-1", or a number of mm.
  Anchor ParseAnchor(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar())
      Fail(path, node, "expected a speaker value (min, max, rest, closure) or mm");
    const std::string text = node.as<std::string>();
    Anchor anchor;
    char* end = nullptr;
    const double number = std::strtod(text.c_str(), &end);
    if (end != text.c_str() && *end == '\0') {
      anchor.mm = number;
      return anchor;
    }
    const std::size_t sign = text.find_first_of("+-");
    anchor.name = text.substr(0, sign);
    static const std::set<std::string> kNames = {"min", "max", "rest", "closure"};
    if (!kNames.count(anchor.name)) {
      Fail(path, node,
           "expected min, max, rest or closure (optionally +/- mm), or a number of mm; found '" +
               text + "'");
    }
    if (sign != std::string::npos) {
      const std::string offset = text.substr(sign);
      anchor.mm = std::strtod(offset.c_str(), &end);
      if (*end != '\0') Fail(path, node, "expected NAME+MM or NAME-MM; found '" + text + "'");
    }
    return anchor;
  }

  Term ParseTerm(const YAML::Node& node, const std::string& path) const {
    if (!node.IsMap()) Fail(path, node, "expected a term {param, from, to, gain}");
    Term term;
    term.param = Param(node["param"], path + ".param");
    if (!node["from"]) Fail(path, node, "a term needs `from`");
    term.from = ParseAnchor(node["from"], path + ".from");
    if (node["to"]) term.to = ParseAnchor(node["to"], path + ".to");
    if (node["gain"]) term.gain = Number(node["gain"], path + ".gain");
    return term;
  }

  Channel ParseChannel(const std::string& name, const YAML::Node& node,
                       const std::string& path) const {
    if (!node.IsMap()) Fail(path, node, "expected a channel {terms, offset, min, max}");
    Channel channel;
    channel.name = name;
    channel.where = WhereOf(path);
    const YAML::Node terms = node["terms"];
    if (!terms || !terms.IsSequence() || terms.size() == 0) {
      Fail(path, node, "a channel needs a non-empty list `terms`");
    }
    for (std::size_t i = 0; i < terms.size(); ++i) {
      channel.terms.push_back(ParseTerm(terms[i], fmt::format("{}.terms[{}]", path, i)));
    }
    if (node["offset"]) channel.offset = Number(node["offset"], path + ".offset");
    if (node["min"]) channel.min = Number(node["min"], path + ".min");
    if (node["max"]) channel.max = Number(node["max"], path + ".max");
    if (channel.min > channel.max) Fail(path, node, "min is above max");
    return channel;
  }

  std::vector<std::string> StringList(const YAML::Node& node, const std::string& path) const {
    std::vector<std::string> out;
    if (node.IsScalar()) return {node.as<std::string>()};
    if (!node.IsSequence()) Fail(path, node, "expected a list of names");
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(String(node[i], fmt::format("{}[{}]", path, i)));
    }
    return out;
  }

  // A map's value that must be there.
  YAML::Node Required(const YAML::Node& parent, const std::string& key,
                      const std::string& path) const {
    const YAML::Node node = parent[key];
    if (!node) Fail(path.empty() ? key : path + "." + key, parent, "missing `" + key + "`");
    return node;
  }

 private:
  static YAML::Node Load(const fs::path& file) {
    try {
      return YAML::LoadFile(file.string());
    } catch (const YAML::BadFile&) {
      throw DataError(file, "", "cannot be read");
    } catch (const YAML::Exception& e) {
      throw DataError(file, LinePlace(static_cast<std::size_t>(e.mark.line + 1)),
                      "not valid YAML: " + e.msg);
    }
  }

  // Maps merge key by key; anything else from `over` replaces the base value.
  void MergeInto(YAML::Node base, const YAML::Node& over, const std::string& path) {
    for (const auto& entry : over) {
      const std::string key = entry.first.as<std::string>();
      const std::string child = path.empty() ? key : path + "." + key;
      YAML::Node target = base[key];
      if (target.IsMap() && entry.second.IsMap()) {
        MergeInto(target, entry.second, child);
      } else {
        base[key] = entry.second;
        overridden_.push_back(child);
      }
    }
  }

  fs::path builtin_, user_;
  YAML::Node root_;
  std::vector<std::string> overridden_;
};

}  // namespace

const char* FaceFormatName(FaceFormat format) { return kFormatNames[static_cast<int>(format)]; }

bool ParseFaceFormat(const std::string& name, FaceFormat* format) {
  for (int i = 0; i < 4; ++i) {
    if (name == kFormatNames[i]) {
      *format = static_cast<FaceFormat>(i);
      return true;
    }
  }
  return false;
}

double SpeakerValues::Value(LabialParam param, const std::string& name,
                            const std::string& where) const {
  const int p = static_cast<int>(param);
  if (name == "min") return min_mm[p];
  if (name == "max") return max_mm[p];
  if (name == "rest") return rest_mm[p];
  if (name == "closure") return closure_mm;
  throw DataError(where, "", "unknown speaker value '" + name + "' (min, max, rest, closure)");
}

SpeakerValues SpeakerValuesFromReferenceSet(const ReferenceSet& refset,
                                            const Inventory& inventory) {
  SpeakerValues s;
  for (LabialParam param : kAllLabialParams) {
    const int p = static_cast<int>(param);
    const ParamRange& range = refset.ranges[p];
    s.available[p] = range.available && range.span_mm() > 0.0;
    s.min_mm[p] = range.min_mm;
    s.max_mm[p] = range.max_mm;
    const PhonemeStats* pause = refset.FindStats(std::string(kPauseSymbol), param);
    if (pause != nullptr && pause->all.count > 0 && std::isfinite(pause->all.centre_mean_mm)) {
      s.rest_mm[p] = pause->all.centre_mean_mm;
      s.notes.push_back(fmt::format("{} rest {:.2f} mm: centre of {} pauses",
                                    LabialParamName(param), s.rest_mm[p], pause->all.count));
      continue;
    }
    double sum = 0.0, count = 0.0;
    for (const PhonemeStats& stats : refset.phoneme_stats) {
      if (stats.param != param || stats.all.count == 0 || !std::isfinite(stats.all.mean_mm))
        continue;
      sum += stats.all.mean_mm * static_cast<double>(stats.all.count);
      count += static_cast<double>(stats.all.count);
    }
    s.rest_mm[p] = count > 0 ? sum / count : 0.5 * (range.min_mm + range.max_mm);
    s.notes.push_back(fmt::format("{} rest {:.2f} mm: {}", LabialParamName(param), s.rest_mm[p],
                                  count > 0 ? "mean over the phonemes (no pause statistics)"
                                            : "middle of the range (no statistics)"));
  }
  double sum = 0.0, count = 0.0;
  for (const std::string& symbol : inventory.SelectSymbols(FeatureQuery().At(Place::kBilabial))) {
    const PhonemeStats* stats = refset.FindStats(symbol, LabialParam::kLA);
    if (stats == nullptr || stats->all.count == 0 || !std::isfinite(stats->all.centre_mean_mm))
      continue;
    sum += stats->all.centre_mean_mm * static_cast<double>(stats->all.count);
    count += static_cast<double>(stats->all.count);
  }
  s.closure_mm = count > 0 ? sum / count : s.min_mm[0];
  s.notes.push_back(count > 0
                        ? fmt::format("LA closure {:.2f} mm: centre of {} bilabial segments",
                                      s.closure_mm, static_cast<int>(count))
                        : fmt::format("LA closure {:.2f} mm: LA's minimum (no bilabial statistics)",
                                      s.closure_mm));
  return s;
}

double Anchor::Resolve(LabialParam param, const SpeakerValues& speaker,
                       const std::string& where) const {
  return name.empty() ? mm : speaker.Value(param, name, where) + mm;
}

ResolvedChannel::ResolvedChannel(const Channel& channel, const SpeakerValues& speaker)
    : name_(channel.name), offset_(channel.offset), min_(channel.min), max_(channel.max) {
  for (const Term& term : channel.terms) {
    const double from = term.from.Resolve(term.param, speaker, channel.where);
    double scale = term.gain;
    if (term.to) {
      const double span = term.to->Resolve(term.param, speaker, channel.where) - from;
      if (!(std::abs(span) > 1e-9)) {
        throw DataError(channel.where, "",
                        fmt::format("the span from `from` to `to` of {} is {:.3g} mm for this "
                                    "speaker: set other anchors or the speaker's values",
                                    LabialParamName(term.param), span));
      }
      scale /= span;
    }
    terms_.push_back({static_cast<int>(term.param), from, scale});
  }
}

double ResolvedChannel::Eval(const double* params) const {
  double value = offset_;
  for (const Linear& t : terms_) {
    const double p = params[t.param];
    if (std::isfinite(p)) value += (p - t.from) * t.scale;
  }
  return std::clamp(value, min_, max_);
}

ArkitMap LoadArkitMap(const fs::path& user_file) {
  const MapDocument doc(FaceFormat::kArkit, user_file);
  ArkitMap map;
  if (doc.root()["timecode_fps"]) {
    map.timecode_fps = doc.Number(doc.root()["timecode_fps"], "timecode_fps");
    if (!(map.timecode_fps > 0))
      doc.Fail("timecode_fps", doc.root()["timecode_fps"], "must be > 0");
  }
  const YAML::Node shapes = doc.Required(doc.root(), "blendshapes", "");
  if (!shapes.IsMap()) doc.Fail("blendshapes", shapes, "expected a map NAME: channel");
  for (const auto& entry : shapes) {
    const std::string name = entry.first.as<std::string>();
    if (entry.second.IsNull()) continue;  // a user's `Name: ~` removes a built-in channel
    map.blendshapes.push_back(doc.ParseChannel(name, entry.second, "blendshapes." + name));
  }
  return map;
}

FapMap LoadFapMap(const fs::path& user_file) {
  const MapDocument doc(FaceFormat::kFap, user_file);
  const YAML::Node& root = doc.root();
  FapMap map;
  if (root["name"]) map.name = doc.String(root["name"], "name");
  if (map.name.empty() || map.name.find_first_of(" \t\n") != std::string::npos) {
    doc.Fail("name", root["name"], "the header's NAME must be one word");
  }
  if (const YAML::Node fapu = root["fapu"]) {
    const auto number_or_null = [&](const char* key, double* out) {
      if (fapu[key] && !fapu[key].IsNull())
        *out = doc.Number(fapu[key], std::string("fapu.") + key);
    };
    number_or_null("mns_mm", &map.mns_mm);
    number_or_null("mw_mm", &map.mw_mm);
    number_or_null("mns_over_mw", &map.mns_over_mw);
    if (fapu["mouth_corners"]) {
      map.mouth_corners = doc.StringList(fapu["mouth_corners"], "fapu.mouth_corners");
      if (map.mouth_corners.size() != 2) {
        doc.Fail("fapu.mouth_corners", fapu["mouth_corners"], "expected two marker names");
      }
    }
    if (fapu["upper_lip"]) map.upper_lip = doc.String(fapu["upper_lip"], "fapu.upper_lip");
    if (fapu["nose_base"]) map.nose_base = doc.StringList(fapu["nose_base"], "fapu.nose_base");
  }
  const YAML::Node faps = doc.Required(root, "faps", "");
  if (!faps.IsMap()) doc.Fail("faps", faps, "expected a map NUMBER: {unit, terms, ...}");
  for (const auto& entry : faps) {
    const std::string key = entry.first.as<std::string>();
    const std::string path = "faps." + key;
    if (entry.second.IsNull()) continue;
    FapMap::Fap fap;
    char* end = nullptr;
    fap.number = static_cast<int>(std::strtol(key.c_str(), &end, 10));
    if (*end != '\0' || fap.number < 3 || fap.number > 68) {
      doc.Fail(path, entry.second, "FAP numbers run from 3 to 68 (1 and 2 are not low-level)");
    }
    fap.unit = doc.String(doc.Required(entry.second, "unit", path), path + ".unit");
    if (fap.unit != "MNS" && fap.unit != "MW") {
      doc.Fail(path + ".unit", entry.second["unit"], "expected MNS or MW");
    }
    fap.channel = doc.ParseChannel(key, entry.second, path);
    map.faps.push_back(fap);
  }
  std::sort(map.faps.begin(), map.faps.end(),
            [](const FapMap::Fap& a, const FapMap::Fap& b) { return a.number < b.number; });
  return map;
}

RhubarbMap LoadRhubarbMap(const fs::path& user_file) {
  const MapDocument doc(FaceFormat::kRhubarb, user_file);
  const YAML::Node& root = doc.root();
  static const std::set<std::string> kShapes = {"A", "B", "C", "D", "E", "F", "G", "H", "X"};
  const auto shape = [&](const YAML::Node& node, const std::string& path) {
    const std::string s = doc.String(node, path);
    if (!kShapes.count(s)) doc.Fail(path, node, "expected one of Rhubarb's shapes A to H or X");
    return s;
  };
  RhubarbMap map;
  const YAML::Node phones = doc.Required(root, "phones", "");
  if (!phones.IsSequence()) doc.Fail("phones", phones, "expected a list of {shape, features}");
  for (std::size_t i = 0; i < phones.size(); ++i) {
    const std::string path = fmt::format("phones[{}]", i);
    RhubarbMap::PhoneRule rule;
    rule.where = doc.WhereOf(path);
    rule.shape = shape(doc.Required(phones[i], "shape", path), path + ".shape");
    rule.features = doc.String(doc.Required(phones[i], "features", path), path + ".features");
    try {
      FeatureQuery::Parse(rule.features);
    } catch (const DataError& e) {
      doc.Fail(path + ".features", phones[i]["features"], e.message());
    }
    if (phones[i]["min_duration_s"]) {
      rule.min_duration_s = doc.Number(phones[i]["min_duration_s"], path + ".min_duration_s");
    }
    map.phone_rules.push_back(rule);
  }
  if (const YAML::Node pause = root["pause"]) {
    if (pause["shape"]) map.pause_shape = shape(pause["shape"], "pause.shape");
    if (pause["min_duration_s"]) {
      map.rest_pause_s = doc.Number(pause["min_duration_s"], "pause.min_duration_s");
    }
  }
  map.openness = doc.ParseChannel("openness", doc.Required(root, "openness", ""), "openness");
  map.rounding = doc.ParseChannel("rounding", doc.Required(root, "rounding", ""), "rounding");
  const YAML::Node shapes = doc.Required(root, "shapes", "");
  if (!shapes.IsSequence()) doc.Fail("shapes", shapes, "expected a list of {shape, bounds}");
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const std::string path = fmt::format("shapes[{}]", i);
    RhubarbMap::ShapeRule rule;
    rule.shape = shape(doc.Required(shapes[i], "shape", path), path + ".shape");
    const auto bound = [&](const char* key, double* out) {
      if (shapes[i][key]) *out = doc.Number(shapes[i][key], path + "." + key);
    };
    bound("openness_min", &rule.openness_min);
    bound("openness_max", &rule.openness_max);
    bound("rounding_min", &rule.rounding_min);
    bound("rounding_max", &rule.rounding_max);
    map.shape_rules.push_back(rule);
  }
  if (root["default_shape"]) map.default_shape = shape(root["default_shape"], "default_shape");
  return map;
}

GltfMap LoadGltfMap(const fs::path& user_file) {
  const MapDocument doc(FaceFormat::kGltf, user_file);
  const YAML::Node& root = doc.root();
  GltfMap map;
  if (const YAML::Node mesh = root["mesh"]) {
    const auto positive = [&](const char* key, double* out) {
      if (!mesh[key]) return;
      *out = doc.Number(mesh[key], std::string("mesh.") + key);
      if (!(*out > 0)) doc.Fail(std::string("mesh.") + key, mesh[key], "must be > 0");
    };
    positive("mouth_width_mm", &map.mouth_width_mm);
    positive("upper_lip_height_mm", &map.upper_lip_height_mm);
    positive("lower_lip_height_mm", &map.lower_lip_height_mm);
    positive("chin_height_mm", &map.chin_height_mm);
    if (mesh["contour_points"]) {
      map.contour_points =
          static_cast<int>(doc.Number(mesh["contour_points"], "mesh.contour_points"));
      if (map.contour_points < 8 || map.contour_points % 2 != 0 || map.contour_points > 256) {
        doc.Fail("mesh.contour_points", mesh["contour_points"],
                 "expected an even number, 8 to 256");
      }
    }
  }
  const YAML::Node targets = doc.Required(root, "targets", "");
  if (!targets.IsMap()) doc.Fail("targets", targets, "expected a map NAME: {param, from, to}");
  std::set<LabialParam> seen;
  for (const auto& entry : targets) {
    const std::string name = entry.first.as<std::string>();
    const std::string path = "targets." + name;
    if (entry.second.IsNull()) continue;
    GltfMap::Target target;
    target.name = name;
    target.param = doc.Param(doc.Required(entry.second, "param", path), path + ".param");
    target.from = doc.ParseAnchor(doc.Required(entry.second, "from", path), path + ".from");
    target.to = doc.ParseAnchor(doc.Required(entry.second, "to", path), path + ".to");
    if (!seen.insert(target.param).second) {
      doc.Fail(path, entry.second, "one morph target per parameter");
    }
    map.targets.push_back(target);
  }
  std::sort(map.targets.begin(), map.targets.end(),
            [](const GltfMap::Target& a, const GltfMap::Target& b) { return a.param < b.param; });
  if (map.targets.empty()) doc.Fail("targets", targets, "at least one morph target is needed");
  return map;
}

void ApplySpeakerOverrides(const fs::path& user_file, SpeakerValues* speaker) {
  if (user_file.empty()) return;
  YAML::Node root;
  try {
    root = YAML::LoadFile(user_file.string());
  } catch (const YAML::Exception& e) {
    throw DataError(user_file, "", std::string("not valid YAML: ") + e.what());
  }
  const YAML::Node section = root["speaker"];
  if (!section) return;
  if (!section.IsMap()) throw DataError(user_file, "speaker", "expected a map");
  const auto number = [&](const YAML::Node& node, const std::string& path) {
    try {
      return node.as<double>();
    } catch (const YAML::Exception&) {
      throw DataError(user_file, LinePlace(static_cast<std::size_t>(node.Mark().line + 1)),
                      path + ": expected a number of mm");
    }
  };
  for (const auto& entry : section) {
    const std::string key = entry.first.as<std::string>();
    if (key == "closure") {
      speaker->closure_mm = number(entry.second, "speaker.closure");
      speaker->notes.push_back(
          fmt::format("LA closure {:.2f} mm: from {}", speaker->closure_mm, user_file.string()));
      continue;
    }
    LabialParam param;
    if (!ParseLabialParam(key, &param) || !entry.second.IsMap()) {
      throw DataError(user_file, LinePlace(static_cast<std::size_t>(entry.first.Mark().line + 1)),
                      "speaker." + key + ": expected closure, or LA/PR/ST/JA: {min, max, rest}");
    }
    const int p = static_cast<int>(param);
    for (const auto& value : entry.second) {
      const std::string name = value.first.as<std::string>();
      double* target = name == "min"    ? &speaker->min_mm[p]
                       : name == "max"  ? &speaker->max_mm[p]
                       : name == "rest" ? &speaker->rest_mm[p]
                                        : nullptr;
      if (target == nullptr) {
        throw DataError(user_file, LinePlace(static_cast<std::size_t>(value.first.Mark().line + 1)),
                        "speaker." + key + "." + name + ": expected min, max or rest");
      }
      *target = number(value.second, "speaker." + key + "." + name);
      speaker->available[p] = true;
      speaker->notes.push_back(
          fmt::format("{} {} {:.2f} mm: from {}", key, name, *target, user_file.string()));
    }
  }
}

}  // namespace labial::faces
