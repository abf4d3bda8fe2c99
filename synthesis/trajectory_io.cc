#include "synthesis/trajectory_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/track_file.h"
#include "core/phonetics/symbol_map.h"

namespace labial {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

PhoneSequence ReadPhonesFile(const std::filesystem::path& path, const Inventory& inventory,
                             const std::string& tier, const std::filesystem::path& user_map,
                             const AnnotationReadOptions& read) {
  const Tier phones = ReadPhoneTier(path, tier, read);
  SymbolMap map = SymbolMap::AllBuiltin(inventory.language());
  if (!user_map.empty()) map.MergeOverriding(SymbolMap::LoadFile(user_map));
  PhoneSequence seq = MapTier(phones, inventory, map);
  if (seq.phones.empty()) throw DataError(path, "", "the phone tier has no interval");
  return seq;
}

std::string TrajectoryCsv(const ParamTracks& tracks) {
  std::string out = "time_s,LA,PR,ST,JA\n";
  out.reserve(out.size() + tracks.num_frames() * 48);
  for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
    out += fmt::format("{:.6f}", tracks.time(f));
    for (int p = 0; p < kNumLabialParams; ++p) {
      const double v = tracks.values(static_cast<Eigen::Index>(f), p);
      out += std::isfinite(v) ? fmt::format(",{:.6f}", v) : std::string(",nan");
    }
    out += '\n';
  }
  return out;
}

void WriteTrajectory(const std::filesystem::path& path, const ParamTracks& tracks,
                     const std::string& item_id) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".csv") {
    WriteFileAtomically(path, TrajectoryCsv(tracks));
  } else if (ext == ".h5" || ext == ".hdf5") {
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
    TrackFileWriter writer(path);
    writer.AddParams(item_id, tracks);
    writer.SetRootAttribute("producer", "labial synth");
    writer.Commit();
  } else {
    throw UsageError(
        fmt::format("{}: trajectories are written as .csv, .h5 or .hdf5", path.string()));
  }
}

std::string ProvenanceCsv(const SynthesisResult& result) {
  std::string out =
      "param,first_phone,last_phone,key,source,detail,t_min_s,t_max_s,vi,vf,c,t0,shift_mm\n";
  for (const TransitionProvenance& t : result.transitions) {
    out += fmt::format("{},{},{},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.4f},{:.4f}\n",
                       LabialParamName(t.param), t.first_phone, t.last_phone, CsvField(t.key),
                       SigmoidSourceName(t.source), CsvField(t.detail), t.t_min_s, t.t_max_s,
                       t.sigmoid.vi, t.sigmoid.vf, t.sigmoid.c, t.sigmoid.t0, t.shift_mm);
  }
  // The lips' contacts: LA held at the closure over [t_min_s, t_max_s] (no sigmoid).
  for (const ContactHold& h : result.contacts) {
    out += fmt::format("LA,{},{},{},contact,{},{:.4f},{:.4f},{:.4f},{:.4f},,,0.0000\n", h.phone,
                       h.phone, CsvField("LA:" + h.symbol),
                       CsvField(fmt::format("lips in contact; then open at up to {:.0f} mm/s, "
                                            "close at up to {:.0f} mm/s",
                                            h.opening_mm_per_s, h.closing_mm_per_s)),
                       h.start_s, h.end_s, result.closure_mm, result.closure_mm);
  }
  return out;
}

}  // namespace labial
