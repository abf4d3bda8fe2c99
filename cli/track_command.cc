// labial capture MANIFEST --out DIR: every stereo item of the manifest, in parallel and resumably,
// from its recording to 3D marker tracks in the head frame (one track file per item).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/command.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "tracking/capture_pipeline.h"

namespace labial::cli {
namespace {

struct CaptureFlags {
  std::string manifest;
  std::string out;
  int threads = 0;
  bool force = false;
  long max_frames = 0;
  // Overrides of the manifest's detection settings (negative: keep the manifest's).
  double marker_size_px = -1;
  double contrast = -1;
  double max_epipolar_px = 2.0;
  double max_reprojection_px = 2.5;
  double gate_mm = 6.0;
  double template_gate_mm = 10.0;
  double max_fill_gap_s = 0.1;
  bool no_head_motion = false;
  bool no_sha256 = false;
};

void SetupCapture(CLI::App& app) {
  auto flags = std::make_shared<CaptureFlags>();
  CLI::App* sub = app.add_subcommand(
      "capture",
      "Stereo recordings of a manifest -> 3D marker tracks (detection, epipolar matching, "
      "triangulation, identities, gaps, head motion removed), one DIR/<item>.h5 per item");
  sub->add_option("manifest", flags->manifest, "Corpus manifest (YAML)")->required();
  sub->add_option("--out", flags->out, "Output folder")->required();
  sub->add_option("--threads", flags->threads, "Items in parallel (0: one per core)")
      ->capture_default_str();
  sub->add_flag("--force", flags->force, "Recompute items whose output is up to date");
  sub->add_option("--max-frames", flags->max_frames, "Frames per item at most (0: all)")
      ->capture_default_str();
  sub->add_option("--marker-size", flags->marker_size_px,
                  "Expected marker diameter, px (default: the manifest's)");
  sub->add_option(
      "--contrast", flags->contrast,
      "Expected marker/skin contrast, 0..1 of full intensity (default: the manifest's)");
  sub->add_option("--max-epipolar", flags->max_epipolar_px, "Epipolar gate, px")
      ->capture_default_str();
  sub->add_option("--max-reprojection", flags->max_reprojection_px, "Reprojection gate, px")
      ->capture_default_str();
  sub->add_option("--gate", flags->gate_mm, "Frame-to-frame tracking gate, mm")
      ->capture_default_str();
  sub->add_option("--template-gate", flags->template_gate_mm,
                  "Labelling tolerance against the marker template, mm")
      ->capture_default_str();
  sub->add_option("--max-fill-gap", flags->max_fill_gap_s,
                  "Fill gaps up to this long with the smoothing spline, s")
      ->capture_default_str();
  sub->add_flag("--no-head-motion", flags->no_head_motion, "Keep tracks in the camera frame");
  sub->add_flag("--no-sha256", flags->no_sha256, "Skip the manifest's SHA-256 checks");
  DeferOn(sub, [flags] {
    ManifestLoadOptions load;
    load.check_sha256 = !flags->no_sha256;
    const Manifest manifest = LoadManifest(flags->manifest, load);
    DetectionSettings detection = manifest.detection;
    if (flags->marker_size_px > 0) detection.marker_size_px = flags->marker_size_px;
    if (flags->contrast > 0) detection.contrast = flags->contrast;
    CaptureRunOptions options;
    options.threads = flags->threads;
    options.force = flags->force;
    options.capture.max_frames = flags->max_frames;
    options.capture.detection = DetectionOptionsFromManifest(detection);
    options.capture.recording.rate_hz = manifest.rate_hz;
    options.capture.correspondence.max_epipolar_px = flags->max_epipolar_px;
    options.capture.correspondence.max_reprojection_px = flags->max_reprojection_px;
    options.capture.tracker.gate_mm = flags->gate_mm;
    options.capture.tracker.max_gate_mm =
        std::max(options.capture.tracker.max_gate_mm, flags->gate_mm);
    options.capture.tracker.template_gate_mm = flags->template_gate_mm;
    options.capture.tracker.max_fill_gap_s = flags->max_fill_gap_s;
    options.capture.remove_head_motion = !flags->no_head_motion;
    if (!options.Check()) {
      throw UsageError("capture: invalid options (sizes, gates and contrast must be positive)");
    }
    std::unique_ptr<Progress> progress = MakeProgressBar();
    const CaptureRunSummary summary = RunCapture(manifest, flags->out, options, progress.get());
    std::fputs(summary.FullReport().c_str(), stdout);
    if (summary.failed > 0) {
      throw DataError(flags->manifest, "", std::to_string(summary.failed) + " item(s) failed");
    }
  });
}

}  // namespace

LABIAL_REGISTER_COMMAND(45, SetupCapture);

}  // namespace labial::cli
