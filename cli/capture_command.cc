// labial calibrate: stereo calibration from chessboard image pairs.
// labial import tdf|c3d|trc FILE --out tracks.h5: a mocap file into our track file.
// labial export c3d|trc tracks.h5 --out FILE [--item ID]: our tracks to C3D or TRC.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "capture/c3d.h"
#include "capture/calibration.h"
#include "capture/tdf.h"
#include "capture/trc.h"
#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"

namespace labial::cli {
namespace {

// "9x6" -> 9, 6.
void ParseBoard(const std::string& text, int* cols, int* rows) {
  static const std::regex kBoard(R"((\d+)\s*[xX]\s*(\d+))");
  std::smatch m;
  if (!std::regex_match(text, m, kBoard)) {
    throw UsageError("--board expects COLSxROWS inner corners, e.g. 9x6, not '" + text + "'");
  }
  *cols = std::stoi(m[1].str());
  *rows = std::stoi(m[2].str());
}

struct CalibrateFlags {
  std::string left;
  std::string right;
  std::string manifest;
  std::string board = "9x6";
  double square_mm = 0.0;
  std::string out;
  std::string report;
  std::string intrinsics = "refined";
  double max_view_rms_px = 2.0;
};

void SetupCalibrate(CLI::App& app) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Stereo calibration from chessboard image pairs (left and right images pair up by sorted "
      "name); writes OpenCV YAML and prints a report");
  sub->add_option("--left", flags->left,
                  "Glob of the left camera's images, e.g. 'calib/left*.png'");
  sub->add_option("--right", flags->right, "Glob of the right camera's images");
  sub->add_option("--manifest", flags->manifest,
                  "Take the images, board and square from this manifest's rig.calibration_images")
      ->check(CLI::ExistingFile);
  sub->add_option("--board", flags->board, "Inner corners COLSxROWS")->capture_default_str();
  sub->add_option("--square", flags->square_mm, "Square side, mm (sets the unit of T)");
  sub->add_option("--out", flags->out, "Calibration file to write (OpenCV YAML)")->required();
  sub->add_option("--report", flags->report, "Also write the readable report to this file");
  sub->add_option("--intrinsics", flags->intrinsics,
                  "refined (per camera, then refined jointly), fixed (per camera, then fixed), "
                  "opencv-sample (stereo_calib.cpp's flags)")
      ->check(CLI::IsMember({"refined", "fixed", "opencv-sample"}))
      ->capture_default_str();
  sub->add_option("--max-view-rms", flags->max_view_rms_px,
                  "Reject views whose per-camera RMS exceeds this, px (0: keep all)")
      ->capture_default_str();
  DeferOn(sub, [flags] {
    capture::CalibrationOptions options;
    std::vector<std::filesystem::path> left, right;
    if (!flags->manifest.empty()) {
      if (!flags->left.empty() || !flags->right.empty()) {
        throw UsageError("give either --manifest or --left/--right, not both");
      }
      const Manifest manifest = LoadManifest(flags->manifest);
      if (!manifest.rig || !manifest.rig->calibration_images) {
        throw DataError(flags->manifest, "rig", "no calibration_images to calibrate from");
      }
      const CalibrationImages& images = *manifest.rig->calibration_images;
      left = images.left_files;
      right = images.right_files;
      options.board_cols = images.board_cols;
      options.board_rows = images.board_rows;
      options.square_mm = images.square_mm;
    } else {
      if (flags->left.empty() || flags->right.empty()) {
        throw UsageError("--left and --right (or --manifest) are required");
      }
      if (!(flags->square_mm > 0)) throw UsageError("--square SIZE (mm, > 0) is required");
      ParseBoard(flags->board, &options.board_cols, &options.board_rows);
      options.square_mm = flags->square_mm;
      left = capture::ExpandGlob(flags->left);
      right = capture::ExpandGlob(flags->right);
    }
    options.max_view_rms_px = flags->max_view_rms_px;
    options.intrinsics = flags->intrinsics == "fixed"
                             ? capture::CalibrationOptions::Intrinsics::kFixed
                         : flags->intrinsics == "opencv-sample"
                             ? capture::CalibrationOptions::Intrinsics::kOpenCvSample
                             : capture::CalibrationOptions::Intrinsics::kRefined;
    if (!options.Check()) {
      throw UsageError("invalid board or square (board COLSxROWS with COLS != ROWS, both >= 2)");
    }
    std::unique_ptr<Progress> progress = MakeProgressBar();
    capture::CalibrationSummary summary;
    const capture::StereoCalibration calib =
        capture::CalibrateStereo(left, right, options, &summary, progress.get());
    capture::WriteStereoCalibration(flags->out, calib);
    const std::string report = summary.FullReport();
    if (!flags->report.empty()) WriteFileAtomically(flags->report, report);
    std::fputs(report.c_str(), stdout);
    std::printf("Wrote %s\n", flags->out.c_str());
  });
}

struct ImportFlags {
  std::string file;
  std::string out;
  std::string item;
};

std::string CountGaps(const MarkerTracks& t) {
  const Eigen::Index total = t.positions.size() / 3;
  Eigen::Index gaps = 0;
  for (Eigen::Index f = 0; f < t.positions.rows(); ++f) {
    for (std::size_t m = 0; m < t.num_markers(); ++m) {
      if (!t.Position(static_cast<std::size_t>(f), m).allFinite()) ++gaps;
    }
  }
  return std::to_string(gaps) + " of " + std::to_string(total) + " marker-frames are gaps";
}

void AddImport(CLI::App* parent, const std::string& format) {
  auto flags = std::make_shared<ImportFlags>();
  CLI::App* sub = parent->add_subcommand(
      format, format == "tdf"   ? "BTS TDF: the vendor's 3D tracks (calibration and 2D centroids "
                                  "are summarised)"
              : format == "c3d" ? "C3D 3D points (residuals stored as the extra 'residuals')"
                                : "TRC marker file");
  sub->add_option("FILE", flags->file, "File to import")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", flags->out, "Track file to write (HDF5)")->required();
  sub->add_option("--item", flags->item, "Item id in the track file (default: the file's stem)");
  DeferOn(sub, [flags, format] {
    const std::string item =
        flags->item.empty() ? std::filesystem::path(flags->file).stem().string() : flags->item;
    TrackFileWriter writer(flags->out);
    MarkerTracks tracks;
    std::vector<std::string> notes;
    if (format == "c3d") {
      capture::C3dFile c = capture::ReadC3d(flags->file);
      tracks = std::move(c.tracks);
      ExtraTrack residuals;
      residuals.rate_hz = tracks.rate_hz;
      residuals.start_s = tracks.start_s;
      residuals.unit = "mm";
      residuals.columns = tracks.names;
      residuals.values = c.residuals;
      writer.AddExtra(item, "residuals", residuals);
      notes = c.warnings;
    } else if (format == "trc") {
      capture::TrcFile t = capture::ReadTrc(flags->file);
      tracks = std::move(t.tracks);
      notes = t.warnings;
    } else {
      capture::TdfFile t = capture::ReadTdf(flags->file);
      if (!t.tracks) {
        throw DataError(flags->file, "",
                        "no 3D block: triangulate its 2D centroids with `labial capture`");
      }
      tracks = std::move(*t.tracks);
      if (t.calibration)
        notes.push_back(std::to_string(t.calibration->cameras.size()) + " calibrated cameras");
      if (t.centroids)
        notes.push_back(std::to_string(t.centroids->num_frames()) + " frames of 2D centroids");
    }
    writer.AddMarkers(item, tracks);
    writer.Commit();
    std::printf("%s: %zu frames at %g Hz, %zu markers, %s\n", flags->file.c_str(),
                tracks.num_frames(), tracks.rate_hz, tracks.num_markers(),
                CountGaps(tracks).c_str());
    for (const std::string& n : notes) std::printf("  %s\n", n.c_str());
    std::printf("Wrote item %s to %s\n", item.c_str(), flags->out.c_str());
  });
}

void SetupImport(CLI::App& app) {
  // `import` is shared with params (import ema): reuse it when it is already there.
  CLI::App* sub = nullptr;
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; })) {
    if (s->get_name() == "import") sub = s;
  }
  if (sub == nullptr) {
    sub = app.add_subcommand("import", "Convert recordings into labial track files");
    sub->require_subcommand(1);
  }
  for (const char* format : {"tdf", "c3d", "trc"}) AddImport(sub, format);
}

struct ExportFlags {
  std::string tracks;
  std::string out;
  std::string item;
};

void AddExport(CLI::App* parent, const std::string& format) {
  auto flags = std::make_shared<ExportFlags>();
  CLI::App* sub = parent->add_subcommand(
      format, format == "c3d" ? "C3D (Intel, float storage, mm)" : "TRC (mm)");
  sub->add_option("TRACKS", flags->tracks, "Track file (HDF5)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", flags->out, format == "c3d" ? "C3D file to write" : "TRC file to write")
      ->required();
  sub->add_option("--item", flags->item, "Item to export (needed when the file holds several)");
  DeferOn(sub, [flags, format] {
    TrackFileReader reader(flags->tracks);
    std::string item = flags->item;
    if (item.empty()) {
      std::vector<std::string> with_markers;
      for (const std::string& id : reader.ItemIds()) {
        if (reader.HasMarkers(id)) with_markers.push_back(id);
      }
      if (with_markers.size() != 1) {
        std::string ids;
        for (const std::string& id : with_markers) ids += " " + id;
        throw UsageError(flags->tracks + " holds " + std::to_string(with_markers.size()) +
                         " items with markers; choose one with --item:" + ids);
      }
      item = with_markers[0];
    }
    if (!reader.HasMarkers(item))
      throw DataError(flags->tracks, "item " + item, "no marker tracks");
    const MarkerTracks tracks = reader.ReadMarkers(item);
    if (format == "c3d") {
      capture::WriteC3d(flags->out, tracks);
    } else {
      capture::WriteTrc(flags->out, tracks);
    }
    std::printf("Wrote %s: item %s, %zu frames at %g Hz, %zu markers\n", flags->out.c_str(),
                item.c_str(), tracks.num_frames(), tracks.rate_hz, tracks.num_markers());
  });
}

void SetupExport(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("export", "Export an item's marker tracks to C3D or TRC");
  sub->require_subcommand(1);
  for (const char* format : {"c3d", "trc"}) AddExport(sub, format);
}

}  // namespace

LABIAL_REGISTER_COMMAND(30, SetupCalibrate);
LABIAL_REGISTER_COMMAND(32, SetupImport);
LABIAL_REGISTER_COMMAND(34, SetupExport);

}  // namespace labial::cli
