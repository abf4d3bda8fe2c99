#include "faces/fap.h"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"

namespace labial::faces {
namespace {

const TemplateMarker* FindMarker(const std::vector<TemplateMarker>& markers,
                                 const std::string& name) {
  for (const TemplateMarker& m : markers) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace

FapUnits ResolveFapUnits(const FapMap& map, const std::vector<TemplateMarker>& template_markers,
                         const std::string& template_source) {
  FapUnits units{map.mns_mm, map.mw_mm, ""};
  std::vector<std::string> how;
  if (std::isfinite(units.mw_mm)) {
    how.push_back(fmt::format("MW {:.2f} mm from the mapping", units.mw_mm));
  } else if (!template_markers.empty()) {
    const TemplateMarker* a = FindMarker(template_markers, map.mouth_corners[0]);
    const TemplateMarker* b = FindMarker(template_markers, map.mouth_corners[1]);
    if (a == nullptr || b == nullptr) {
      throw DataError(
          template_source, "markers.template",
          fmt::format("the FAP units need the mouth corners {} and {} (fapu.mouth_corners "
                      "of the fap mapping), or fapu.mw_mm in --face-map",
                      map.mouth_corners[0], map.mouth_corners[1]));
    }
    units.mw_mm = (a->position_mm - b->position_mm).norm();
    how.push_back(
        fmt::format("MW {:.2f} mm = |{} - {}| of the template", units.mw_mm, a->name, b->name));
  }
  if (std::isfinite(units.mns_mm)) {
    how.push_back(fmt::format("MNS {:.2f} mm from the mapping", units.mns_mm));
  } else if (!template_markers.empty()) {
    const TemplateMarker* lip = FindMarker(template_markers, map.upper_lip);
    const TemplateMarker* nose = nullptr;
    for (const std::string& name : map.nose_base) {
      if (nose == nullptr) nose = FindMarker(template_markers, name);
    }
    if (lip != nullptr && nose != nullptr) {
      units.mns_mm = (nose->position_mm - lip->position_mm).norm();
      how.push_back(fmt::format("MNS {:.2f} mm = |{} - {}| of the template", units.mns_mm,
                                nose->name, lip->name));
    } else if (std::isfinite(map.mns_over_mw) && std::isfinite(units.mw_mm)) {
      units.mns_mm = map.mns_over_mw * units.mw_mm;
      how.push_back(fmt::format("MNS {:.2f} mm = {} x MW (the template has no nose-base marker)",
                                units.mns_mm, map.mns_over_mw));
    }
  }
  if (!std::isfinite(units.mw_mm) || !std::isfinite(units.mns_mm)) {
    throw DataError(
        template_source.empty() ? std::string("fap export") : template_source, "",
        "the FAP units (MNS, MW) need the speaker's marker template, which the reference set does "
        "not hold: give --manifest CORPUS/manifest.yaml (its markers.template), or set fapu.mns_mm "
        "and fapu.mw_mm in a --face-map file");
  }
  if (!(units.mw_mm > 0) || !(units.mns_mm > 0)) {
    throw DataError(template_source, "", "the FAP units must be > 0 mm");
  }
  units.source = fmt::format("{}", fmt::join(how, "; "));
  return units;
}

std::string FapText(const ParamTracks& tracks, const FapMap& map, const SpeakerValues& speaker,
                    const FapUnits& units) {
  struct Set {
    int index;  // 0-based FAP index
    double per_mm;
    ResolvedChannel channel;
  };
  std::vector<Set> set;
  std::string mask(68 * 2 - 1, ' ');
  for (int i = 0; i < 68; ++i) mask[2 * static_cast<std::size_t>(i)] = '0';
  for (const FapMap::Fap& fap : map.faps) {
    const double unit = fap.unit == "MW" ? units.mw_mm : units.mns_mm;
    set.push_back({fap.number - 1, 1024.0 / unit, ResolvedChannel(fap.channel, speaker)});
    mask[2 * static_cast<std::size_t>(fap.number - 1)] = '1';
  }
  std::string out = fmt::format("2.1 {} {:g} {}\n", map.name, tracks.rate_hz, tracks.num_frames());
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    double params[kNumLabialParams];
    for (int p = 0; p < kNumLabialParams; ++p)
      params[p] = tracks.values(static_cast<Eigen::Index>(f), p);
    out += mask;
    out += '\n';
    fmt::format_to(std::back_inserter(out), "{}", f);
    for (const Set& s : set) {
      fmt::format_to(std::back_inserter(out), " {}",
                     static_cast<long long>(std::llround(s.channel.Eval(params) * s.per_mm)));
    }
    out += '\n';
  }
  return out;
}

}  // namespace labial::faces
