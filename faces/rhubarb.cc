#include "faces/rhubarb.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace labial::faces {
namespace {

// Centiseconds, Rhubarb's time unit.
long long Centis(double t) { return std::llround(t * 100.0); }
std::string Seconds(long long centis) {
  return fmt::format("{}.{:02d}", centis / 100, centis % 100);
}

// Mean of a channel over the frames of [start, end] (the nearest frame when none falls inside).
double MeanOver(const ParamTracks& tracks, const ResolvedChannel& channel, double start,
                double end) {
  const auto frame_at = [&](double t) {
    return std::clamp<long long>(std::llround((t - tracks.start_s) * tracks.rate_hz), 0,
                                 static_cast<long long>(tracks.num_frames()) - 1);
  };
  const long long first = frame_at(start), last = std::max(first, frame_at(end));
  double sum = 0.0;
  for (long long f = first; f <= last; ++f) {
    double params[kNumLabialParams];
    for (int p = 0; p < kNumLabialParams; ++p) params[p] = tracks.values(f, p);
    sum += channel.Eval(params);
  }
  return sum / static_cast<double>(last - first + 1);
}

struct RawCue {
  double start_s, end_s;
  std::string shape;
};

}  // namespace

std::vector<MouthCue> DecideMouthCues(const ParamTracks& tracks, const PhoneSequence& phones,
                                      const Inventory& inventory, const RhubarbMap& map,
                                      const SpeakerValues& speaker) {
  std::vector<FeatureQuery> queries;
  for (const RhubarbMap::PhoneRule& rule : map.phone_rules) {
    try {
      queries.push_back(FeatureQuery::Parse(rule.features));
    } catch (const DataError& e) {
      throw DataError(rule.where + " (" + rule.features + "): " + e.message());
    }
  }
  const ResolvedChannel openness(map.openness, speaker);
  const ResolvedChannel rounding(map.rounding, speaker);
  const auto decide = [&](const Phone& phone) -> std::string {
    if (phone.pause) {
      if (phone.duration_s() >= map.rest_pause_s) return map.pause_shape;
    } else if (const Phoneme* phoneme = inventory.Find(phone.symbol)) {
      for (std::size_t i = 0; i < queries.size(); ++i) {
        if (queries[i].Matches(*phoneme) &&
            phone.duration_s() >= map.phone_rules[i].min_duration_s) {
          return map.phone_rules[i].shape;
        }
      }
    }
    const double third = phone.duration_s() / 3.0;
    const double open = MeanOver(tracks, openness, phone.start_s + third, phone.end_s - third);
    const double round = MeanOver(tracks, rounding, phone.start_s + third, phone.end_s - third);
    for (const RhubarbMap::ShapeRule& rule : map.shape_rules) {
      if (open >= rule.openness_min && open <= rule.openness_max && round >= rule.rounding_min &&
          round <= rule.rounding_max) {
        return rule.shape;
      }
    }
    return map.default_shape;
  };

  const double end = tracks.start_s + tracks.duration_s();
  std::vector<RawCue> raw;
  const auto add = [&](double start_s, double end_s, const std::string& shape) {
    if (!raw.empty() && raw.back().shape == shape) {
      raw.back().end_s = end_s;
    } else {
      raw.push_back({start_s, end_s, shape});
    }
  };
  double t = 0.0;
  for (const Phone& phone : phones.phones) {
    if (phone.start_s > t) add(t, phone.start_s, map.pause_shape);
    add(std::max(t, phone.start_s), phone.end_s, decide(phone));
    t = std::max(t, phone.end_s);
  }
  if (end > t) add(t, end, map.pause_shape);

  // Whole centiseconds, contiguous, none empty.
  std::vector<MouthCue> cues;
  long long previous = 0;
  for (const RawCue& cue : raw) {
    const long long stop = std::max(Centis(cue.end_s), previous + 1);
    if (!cues.empty() && cues.back().shape == cue.shape) {
      cues.back().end_s = static_cast<double>(stop) / 100.0;
    } else {
      cues.push_back(
          {static_cast<double>(previous) / 100.0, static_cast<double>(stop) / 100.0, cue.shape});
    }
    previous = stop;
  }
  return cues;
}

std::string RhubarbJson(const std::vector<MouthCue>& cues, const std::string& sound_file) {
  const long long duration = cues.empty() ? 0 : Centis(cues.back().end_s);
  std::string out = "{\n  \"metadata\": {\n";
  fmt::format_to(std::back_inserter(out), "    \"soundFile\": {},\n    \"duration\": {}\n  }},\n",
                 nlohmann::json(sound_file).dump(), Seconds(duration));
  out += "  \"mouthCues\": [\n";
  for (std::size_t i = 0; i < cues.size(); ++i) {
    fmt::format_to(std::back_inserter(out),
                   "    {{ \"start\": {}, \"end\": {}, \"value\": \"{}\" }}{}\n",
                   Seconds(Centis(cues[i].start_s)), Seconds(Centis(cues[i].end_s)), cues[i].shape,
                   i + 1 < cues.size() ? "," : "");
  }
  out += "  ]\n}\n";
  return out;
}

std::string RhubarbTsv(const std::vector<MouthCue>& cues) {
  std::string out;
  for (const MouthCue& cue : cues) {
    fmt::format_to(std::back_inserter(out), "{}\t{}\n", Seconds(Centis(cue.start_s)), cue.shape);
  }
  fmt::format_to(std::back_inserter(out), "{}\tX\n",
                 Seconds(cues.empty() ? 0 : Centis(cues.back().end_s)));
  return out;
}

}  // namespace labial::faces
