// labial smooth IN.csv --out OUT.csv [--lam X]: GCV (or given-lam) smoothing splines over the
//   channels of a CSV.
// labial import ema FILE --out tracks.h5: an EMA recording (Haskins .mat, EMU .json) into our
//   track file (sensors as markers, and the smoothed parameters), phones to an annotation file.
// labial params [TRACKS] --out params.h5|.csv [--manifest M] [--plot params.png]: LA, PR, ST, JA
//   of a track file, a mocap file (C3D, TRC, TDF), an EMA recording, or every item of a manifest,
//   each read as `labial run` reads it (LoadItemParams).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/command.h"
#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "params/ema_import.h"
#include "params/item_params.h"
#include "params/smooth_csv.h"
#include "plot/plot.h"

namespace labial::cli {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Flags shared by `import ema` and `params`.
struct SmoothingFlags {
  double lam = -1.0;
  int degree = 3;
  double max_gap_s = 0.25;
  bool no_smooth = false;
  std::string sensor_sets;
  std::string sensor_set;
};

void AddSmoothingFlags(CLI::App* sub, SmoothingFlags* f) {
  sub->add_option("--lam", f->lam,
                  "Smoothing weight (mm^2 s^3 for cubic); default: chosen by GCV per parameter");
  sub->add_option("--degree", f->degree, "Spline degree: 3 (cubic) or 5 (quintic)")
      ->check(CLI::IsMember({3, 5}))
      ->capture_default_str();
  sub->add_option("--max-gap", f->max_gap_s, "Fill gaps up to this long, s; longer stay NaN")
      ->capture_default_str();
  sub->add_flag("--no-smooth", f->no_smooth, "Write the raw parameters");
  sub->add_option("--sensor-sets", f->sensor_sets,
                  "EMA sensor-set file (default: the installed data/ema/sensor_sets.yaml)");
  sub->add_option("--sensor-set", f->sensor_set, "EMA sensor set by name (default: automatic)");
}

ItemParamsOptions ToOptions(const SmoothingFlags& f) {
  ItemParamsOptions o;
  o.smooth = !f.no_smooth;
  o.smoothing.spline.lam = f.lam;
  o.smoothing.spline.degree = f.degree;
  o.smoothing.max_gap_s = f.max_gap_s;
  o.ema_sensor_sets_file = f.sensor_sets;
  o.ema_sensor_set = f.sensor_set;
  if (!o.Check()) throw UsageError("invalid smoothing options (--degree 3|5, --max-gap >= 0)");
  return o;
}

void PrintItem(const ItemParams& ip) {
  std::printf("%s: %zu frames at %g Hz (%s; %s)\n", ip.item_id.c_str(), ip.params.num_frames(),
              ip.params.rate_hz, ip.source_format.c_str(), ip.definitions_source.c_str());
  for (LabialParam p : kAllLabialParams) {
    const int c = static_cast<int>(p);
    if (!ip.params.available[c]) {
      std::printf("  %s: unavailable\n", LabialParamName(p));
      continue;
    }
    const Eigen::VectorXd v = ip.params.values.col(c);
    double lo = INFINITY, hi = -INFINITY;
    std::size_t gaps = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        ++gaps;
        continue;
      }
      lo = std::min(lo, v[i]);
      hi = std::max(hi, v[i]);
    }
    std::string def = ip.definitions[c] ? ip.definitions[c]->ToString() : "track file";
    std::string smooth;
    if (c < static_cast<int>(ip.smoothing.size()) && ip.smoothing[c].num_used > 0) {
      const SmoothingSplineSummary& sm = ip.smoothing[c];
      smooth =
          fmt::format(", lam {:.4g}{}", sm.lam,
                      sm.gcv_interpolates ? " (GCV: no noise found, interpolated; --lam smooths)"
                      : sm.lam_from_gcv   ? " (GCV)"
                                          : "");
    }
    std::printf("  %s: %s: %.2f .. %.2f mm, %zu gap frames%s\n", LabialParamName(p), def.c_str(),
                lo, hi, gaps, smooth.c_str());
  }
  for (const std::string& u : ip.unavailable) std::printf("  (%s)\n", u.c_str());
  if (ip.dropout_frames) {
    std::printf("  %zu sensor samples were dropouts (all zero) -> gaps\n", ip.dropout_frames);
  }
  if (ip.phones) {
    std::printf("  %zu phones (%s)\n", ip.phones->intervals.size(),
                ip.phone_set.empty() ? "manifest annotation" : ip.phone_set.c_str());
  }
}

std::string ParamsCsv(const ParamTracks& p) {
  std::string out = "time_s,LA,PR,ST,JA\n";
  for (std::size_t f = 0; f < p.num_frames(); ++f) {
    out += fmt::format("{}", p.time(f));
    for (int c = 0; c < kNumLabialParams; ++c) {
      const double v = p.values(static_cast<Eigen::Index>(f), c);
      out += std::isfinite(v) ? fmt::format(",{}", v) : std::string(",nan");
    }
    out += "\n";
  }
  return out;
}

void WritePlot(const std::filesystem::path& path, const ItemParams& ip) {
  std::vector<plot::NamedTrack> tracks;
  tracks.push_back({"smoothed", ip.params.rate_hz, ip.params.start_s, ip.params.values, false});
  tracks.push_back({"raw", ip.raw.rate_hz, ip.raw.start_s, ip.raw.values, true});
  std::vector<plot::PhoneMark> phones;
  if (ip.phones) {
    for (const Interval& iv : ip.phones->intervals)
      phones.push_back({iv.start_s, iv.end_s, iv.label});
  }
  const plot::Figure figure = plot::ParamFigure(
      fmt::format("{}: labial parameters ({})", ip.item_id, ip.definitions_source), tracks, phones);
  plot::WritePng(path, figure, 1400, 1000);
}

// ---------------------------------------------------------------- smooth

struct SmoothFlags {
  std::string in, out;
  double lam = -1.0;
  int degree = 3;
};

void SetupSmooth(CLI::App& app) {
  auto f = std::make_shared<SmoothFlags>();
  CLI::App* sub = app.add_subcommand(
      "smooth",
      "Smoothing splines over the channels of a CSV (first column time in s, the rest channels; "
      "empty or nan = gap); the smoothing is chosen by generalised cross-validation unless --lam");
  sub->add_option("IN", f->in, "Input CSV")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", f->out, "CSV to write (same times and header)")->required();
  sub->add_option("--lam", f->lam,
                  "Smoothing weight lam of sum (y - f)^2 + lam * integral f''^2 (as scipy's "
                  "make_smoothing_spline); default: GCV");
  sub->add_option("--degree", f->degree, "3 (cubic) or 5 (quintic, penalty on f''')")
      ->check(CLI::IsMember({3, 5}))
      ->capture_default_str();
  DeferOn(sub, [f] {
    SmoothingSplineOptions options;
    options.lam = f->lam;
    options.degree = f->degree;
    if (!options.Check()) throw UsageError("invalid --lam or --degree");
    const CsvSmoothing r = SmoothCsvFile(f->in, f->out, options);
    for (std::size_t c = 0; c < r.channels.size(); ++c) {
      std::printf("%s: %s\n", r.channels[c].c_str(), r.summaries[c].BriefReport().c_str());
    }
    std::printf("Wrote %s (%zu rows)\n", f->out.c_str(), r.rows);
  });
}

// ---------------------------------------------------------------- import ema

struct ImportEmaFlags {
  std::string file, out, item, phones;
  SmoothingFlags smoothing;
};

CLI::App* ImportCommand(CLI::App& app) {
  // `import` is shared with capture (import tdf|c3d|trc): reuse it when it is already there.
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; })) {
    if (s->get_name() == "import") return s;
  }
  CLI::App* sub = app.add_subcommand("import", "Convert recordings into labial track files");
  sub->require_subcommand(1);
  return sub;
}

void SetupImportEma(CLI::App& app) {
  auto f = std::make_shared<ImportEmaFlags>();
  CLI::App* sub = ImportCommand(app)->add_subcommand(
      "ema",
      "An EMA recording (Haskins IEEE .mat, EMU-webApp .json bundle) into a track file: the "
      "sensors as markers (dropouts as gaps) and the smoothed LA, PR, ST, JA");
  sub->add_option("FILE", f->file, "The .mat or .json recording")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", f->out, "Track file to write (.h5)")->required();
  sub->add_option("--item", f->item, "Item id in the track file (default: the recording's name)");
  sub->add_option("--phones", f->phones,
                  "Also write the recording's phones to this annotation file "
                  "(.TextGrid, .lab, .pho, .json)");
  AddSmoothingFlags(sub, &f->smoothing);
  DeferOn(sub, [f] {
    const ItemParamsOptions options = ToOptions(f->smoothing);
    ItemParams ip = ParamsFromEma(f->file, options);
    if (!f->item.empty()) ip.item_id = f->item;
    TrackFileWriter writer(f->out);
    writer.AddMarkers(ip.item_id, ip.markers);
    writer.AddParams(ip.item_id, ip.params);
    writer.SetRootAttribute("source", std::filesystem::path(f->file).filename().string());
    writer.Commit();
    PrintItem(ip);
    if (!f->phones.empty()) {
      if (!ip.phones) throw DataError(f->file, "", "the recording carries no phones");
      Annotation ann;
      ann.tiers.push_back(*ip.phones);
      ann.tiers.back().name = "phones";
      ann.xmin = 0.0;
      ann.xmax = std::max(ip.phones->intervals.back().end_s, ip.params.duration_s());
      WriteAnnotation(ann, f->phones);
      std::printf("Wrote %s\n", f->phones.c_str());
    }
    std::printf("Wrote %s\n", f->out.c_str());
  });
}

// ---------------------------------------------------------------- params

struct ParamsFlags {
  std::string tracks, manifest, out, plot, item;
  SmoothingFlags smoothing;
};

// Every tracks item of the manifest (or only --item), as the main job reads it.
std::vector<ItemParams> ManifestItemsParams(const Manifest& manifest, const std::string& only,
                                            const ItemParamsOptions& options) {
  std::vector<ItemParams> items;
  for (const ManifestItem& item : manifest.items) {
    if (!only.empty() && item.id != only) continue;
    if (item.recording_kind != RecordingKind::kTracks && only.empty()) continue;  // stereo
    items.push_back(LoadItemParams(manifest, item, options));
  }
  if (items.empty()) {
    throw DataError(manifest.path, "",
                    only.empty() ? "no item recorded as tracks (stereo items: `labial capture`)"
                                 : "no item " + only);
  }
  return items;
}

// The items of one tracks file: every item with markers of a track file, or the one recording of
// a mocap file or EMA recording (its id --item or the file's stem).
std::vector<ItemParams> FileParams(const ParamsFlags& f, const std::optional<Manifest>& manifest,
                                   const ItemParamsOptions& options) {
  TracksFormat format;
  if (!TracksFormatFromPath(f.tracks, &format)) {
    throw UsageError(f.tracks +
                     ": unknown tracks format (expected .h5, .hdf5, .c3d, .trc, .tdf, "
                     ".mat or .json)");
  }
  std::vector<ItemParams> items;
  if (format == TracksFormat::kEmaMat || format == TracksFormat::kEmuJson) {
    items.push_back(ParamsFromEma(f.tracks, options));
    if (!f.item.empty()) items.back().item_id = f.item;
    return items;
  }
  if (!manifest) throw UsageError("marker tracks need --manifest (its marker map)");
  ManifestItem item;
  item.recording_kind = RecordingKind::kTracks;
  item.tracks.file.path = f.tracks;
  item.tracks.format = format;
  if (format != TracksFormat::kLabialHdf5) {
    item.id = f.item.empty() ? std::filesystem::path(f.tracks).stem().string() : f.item;
    items.push_back(LoadItemParams(*manifest, item, options));
    return items;
  }
  const TrackFileReader reader(f.tracks);
  std::vector<std::string> ids = reader.ItemIds();
  if (!f.item.empty()) {
    if (!reader.HasItem(f.item)) throw DataError(f.tracks, "", "no item " + f.item);
    ids = {f.item};
  }
  for (const std::string& id : ids) {
    if (!reader.HasMarkers(id)) continue;
    item.id = id;
    items.push_back(LoadItemParams(*manifest, item, options));
  }
  if (items.empty()) throw DataError(f.tracks, "", "no item with marker tracks");
  return items;
}

void SetupParams(CLI::App& app) {
  auto f = std::make_shared<ParamsFlags>();
  CLI::App* sub = app.add_subcommand(
      "params",
      "LA, PR, ST, JA (mm) from marker tracks with the manifest's marker map, or from an EMA "
      "recording with its sensor set, smoothed with GCV splines");
  sub->add_option("TRACKS", f->tracks,
                  "Track file (.h5), mocap file (.c3d, .trc, .tdf) or EMA recording (.mat, "
                  ".json); without it, every item of --manifest recorded as tracks")
      ->check(CLI::ExistingFile);
  sub->add_option("--manifest", f->manifest,
                  "Corpus manifest: its marker map (required for marker tracks) and annotations")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", f->out, "Output: .h5 (all items) or .csv (one item)")->required();
  sub->add_option("--item", f->item, "Only this item");
  sub->add_option("--plot", f->plot, "PNG of the four parameters with the phone labels (one item)");
  AddSmoothingFlags(sub, &f->smoothing);
  DeferOn(sub, [f] {
    const ItemParamsOptions options = ToOptions(f->smoothing);
    const std::string out_ext = Lower(std::filesystem::path(f->out).extension().string());
    if (out_ext != ".h5" && out_ext != ".hdf5" && out_ext != ".csv") {
      throw UsageError("--out must end in .h5, .hdf5 or .csv");
    }
    std::optional<Manifest> manifest;
    if (!f->manifest.empty()) {
      ManifestLoadOptions lo;
      lo.check_sha256 = false;
      manifest = LoadManifest(f->manifest, lo);
    }
    if (f->tracks.empty() && !manifest) {
      throw UsageError("give TRACKS, or --manifest to compute the parameters of its items");
    }
    std::vector<ItemParams> items = f->tracks.empty()
                                        ? ManifestItemsParams(*manifest, f->item, options)
                                        : FileParams(*f, manifest, options);
    // Phones from the manifest's annotation when the recording carries none.
    if (manifest) {
      for (ItemParams& ip : items) {
        const ManifestItem* mi = manifest->FindItem(ip.item_id);
        if (!ip.phones && mi && mi->annotation) {
          ip.phones =
              ReadPhoneTier(mi->annotation->file.path, mi->annotation->tier, mi->annotation->read);
        }
      }
    }
    if (out_ext == ".csv") {
      if (items.size() != 1) throw UsageError("a CSV holds one item: give --item or write .h5");
      WriteFileAtomically(f->out, ParamsCsv(items.front().params));
    } else {
      TrackFileWriter writer(f->out);
      for (const ItemParams& ip : items) writer.AddParams(ip.item_id, ip.params);
      if (manifest) writer.SetRootAttribute("source_manifest_sha256", manifest->sha256);
      writer.Commit();
    }
    for (const ItemParams& ip : items) PrintItem(ip);
    if (!f->plot.empty()) {
      if (items.size() != 1) throw UsageError("--plot draws one item: give --item");
      WritePlot(f->plot, items.front());
      std::printf("Wrote %s\n", f->plot.c_str());
    }
    std::printf("Wrote %s\n", f->out.c_str());
  });
}

}  // namespace

LABIAL_REGISTER_COMMAND(50, SetupImportEma);
LABIAL_REGISTER_COMMAND(51, SetupParams);
LABIAL_REGISTER_COMMAND(52, SetupSmooth);

}  // namespace labial::cli
