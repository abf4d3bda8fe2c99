#include "pipeline/run_report.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capture/calibration.h"
#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/track_file.h"
#include "core/log.h"
#include "pipeline/lip_animation.h"
#include "pipeline/report.h"
#include "pipeline/stamp.h"
#include "plot/plot.h"
#include "training/reference_set.h"

namespace labial::pipeline {
namespace {

namespace fs = std::filesystem;

// At most this many items per category get a parameter plot.
constexpr int kPlotsPerCategory = 2;

std::vector<plot::PhoneMark> PhoneMarks(const ManifestItem& item) {
  std::vector<plot::PhoneMark> marks;
  if (!item.annotation) return marks;
  try {
    const Tier tier =
        ReadPhoneTier(item.annotation->file.path, item.annotation->tier, item.annotation->read);
    for (const Interval& interval : tier.intervals) {
      marks.push_back({interval.start_s, interval.end_s, interval.label});
    }
  } catch (const DataError& e) {
    Log().warn("report: {}", e.what());
  }
  return marks;
}

std::string Fixed(double value, int digits) {
  return std::isfinite(value) ? fmt::format("{:.{}f}", value, digits) : "-";
}

void CalibrationSection(const RunOptions& options, Report* report) {
  const fs::path file = options.out_dir / "capture" / "calibration.yml";
  if (!fs::exists(file)) return;
  report->Heading("Calibration");
  report->Preformatted(capture::CalibrationReport(capture::ReadStereoCalibration(file)));
}

void CaptureSection(const RunSummary& summary, Report* report) {
  if (summary.capture.items.empty()) return;
  report->Heading("Capture quality per item");
  std::vector<std::vector<std::string>> rows;
  for (const auto& item : summary.capture.items) {
    rows.push_back(
        {item.item_id, item.failed ? "failed" : (item.skipped ? "up to date" : "captured"),
         std::to_string(item.frames), Fixed(item.mean_left_detections, 1),
         Fixed(item.mean_right_detections, 1), Fixed(item.mean_points, 1),
         Fixed(item.reprojection_rms_px, 3), item.failed ? item.error : item.BriefReport()});
  }
  report->Table({"item", "status", "frames", "left detections", "right detections", "3D points",
                 "reprojection RMS px", "summary"},
                rows);
}

void ParamsSection(const Manifest& manifest, const RunOptions& options, const RunSummary& summary,
                   const fs::path& figures, Report* report) {
  report->Heading("Parameter tracks");
  std::map<ItemCategory, int> plotted;
  for (std::size_t i = 0; i < manifest.items.size(); ++i) {
    const ManifestItem& item = manifest.items[i];
    const ItemStatus status = summary.items[i].status;
    if (status != ItemStatus::kDone && status != ItemStatus::kReused) continue;
    if (plotted[item.category]++ >= kPlotsPerCategory) continue;
    const ParamTracks params =
        TrackFileReader(options.out_dir / "items" / (item.id + ".h5")).ReadParams(item.id);
    const plot::Figure figure = plot::ParamFigure(
        fmt::format("{} ({}, {})", item.id, ItemCategoryName(item.category), SplitName(item.split)),
        {{"smoothed", params.rate_hz, params.start_s, params.values, false}}, PhoneMarks(item));
    const fs::path png = figures / ("params_" + item.id + ".png");
    plot::WritePng(png, figure, 1100, 800);
    report->Image(png, item.id + ": LA, PR, ST, JA with the phone segmentation");
  }
}

void SigmoidsSection(const RunSummary& summary, const fs::path& figures, Report* report) {
  if (summary.reference_set.empty() || !fs::exists(summary.reference_set)) return;
  const ReferenceSet set = ReadReferenceSet(summary.reference_set);
  report->Heading("Learnt sigmoids");
  if (summary.trained) report->Preformatted(summary.training.BriefReport());
  std::vector<std::vector<std::string>> rows;
  plot::Figure figure;
  figure.title = "Reference sigmoids, centred on t0";
  figure.x_label = "t - t0";
  for (const LabialParam param : kAllLabialParams) {
    const auto sigmoids = set.SigmoidsOf(param);
    std::vector<double> c;
    std::vector<double> error;
    for (const ReferenceSigmoid* s : sigmoids) {
      c.push_back(s->c);
      error.push_back(s->rms_percent);
    }
    const auto median = [](std::vector<double> v) {
      if (v.empty()) return std::nan("");
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const ParamRange& range = set.ranges[static_cast<int>(param)];
    rows.push_back({LabialParamName(param), range.available ? "yes" : "no",
                    Fixed(range.min_mm, 1) + " .. " + Fixed(range.max_mm, 1),
                    std::to_string(sigmoids.size()), Fixed(median(c), 1), Fixed(median(error), 2)});
    if (sigmoids.empty()) continue;
    plot::Panel& panel = figure.panels.emplace_back();
    panel.y_label = LabialParamName(param);
    panel.y_unit = "mm";
    panel.legend = false;
    constexpr int kSamples = 61;
    for (const ReferenceSigmoid* s : sigmoids) {
      plot::Series series;
      series.x.resize(kSamples);
      series.y.resize(kSamples);
      for (int k = 0; k < kSamples; ++k) {
        const double t = -0.15 + 0.3 * k / (kSamples - 1);
        series.x[k] = t;
        series.y[k] = Sigmoid{s->vi, s->vf, s->c, 0.0}.Eval(t);
      }
      series.line_width = 1.0;
      panel.series.push_back(std::move(series));
    }
  }
  report->Table({"parameter", "available", "range mm", "references", "median c (1/s)",
                 "median fit error % of range"},
                rows);
  if (!figure.panels.empty()) {
    const fs::path png = figures / "sigmoids.png";
    plot::WritePng(png, figure, 1100, 220 * static_cast<int>(figure.panels.size()) + 120);
    report->Image(png, "Every reference sigmoid of the speaker, per parameter, centred on its t0");
  }
}

void EvaluationSection(const Manifest& manifest, const RunOptions& options, const fs::path& figures,
                       Report* report) {
  const fs::path dir = options.out_dir / "evaluation";
  const fs::path file = dir / "summary.json";
  if (!fs::exists(file)) return;
  report->Heading("Evaluation on the test split");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadFile(file));
  } catch (const nlohmann::json::exception& e) {
    throw DataError(file, "", std::string("not valid JSON: ") + e.what());
  }
  std::vector<std::vector<std::string>> rows;
  const auto figure = [](const nlohmann::json& node, const char* key) {
    return node.contains(key) && node[key].is_number() ? node[key].get<double>() : std::nan("");
  };
  if (json.contains("overall")) {
    rows.push_back({"overall", Fixed(figure(json["overall"], "rmse_percent"), 2),
                    Fixed(figure(json["overall"], "r"), 3)});
  }
  if (json.contains("parameters")) {
    for (const auto& [name, node] : json["parameters"].items()) {
      rows.push_back({name, Fixed(figure(node, "rmse_percent"), 2), Fixed(figure(node, "r"), 3)});
    }
  }
  rows.push_back({"paper (Robert et al. 2007)", "11.66", "0.67"});
  report->Table({"", "RMSE % of range", "r"}, rows);
  if (json.contains("comparison") && json["comparison"].is_array()) {
    std::vector<std::vector<std::string>> comparison;
    for (const auto& model : json["comparison"]) {
      comparison.push_back({model.value("model", "?"), Fixed(figure(model, "rmse_percent"), 2),
                            Fixed(figure(model, "r"), 3)});
    }
    report->Subheading("Against the baseline and the ablation");
    report->Table({"model", "RMSE % of range", "r"}, comparison);
  }
  // The evaluation's plots, one per sentence, in name order.
  std::vector<fs::path> plots;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() == ".png") plots.push_back(entry.path());
  }
  std::sort(plots.begin(), plots.end());
  for (const auto& png : plots)
    report->Image(png, png.stem().string() + ": predicted against measured");

  // The lip animation of the first test item whose predicted trajectory the evaluation kept.
  for (const ManifestItem& item : manifest.items) {
    if (item.split != Split::kTest) continue;
    const fs::path predicted = dir / "trajectories.h5";
    if (!fs::exists(predicted)) break;
    TrackFileReader reader(predicted);
    if (!reader.HasParams(item.id)) continue;
    const ParamTracks measured =
        TrackFileReader(options.out_dir / "items" / (item.id + ".h5")).ReadParams(item.id);
    std::vector<TimedLabel> phones;
    for (const auto& mark : PhoneMarks(item))
      phones.push_back({mark.start_s, mark.end_s, mark.label});
    const fs::path video = figures / ("lips_" + item.id + ".webm");
    WriteLipAnimation(video, {{"measured", measured}, {"predicted", reader.ReadParams(item.id)}},
                      phones);
    report->Video(video, item.id +
                             ": lip outline from the measured (left) and predicted (right) "
                             "parameters");
    break;
  }
}

}  // namespace

namespace {

fs::path WriteRunReportOrThrow(const Manifest& manifest, const RunOptions& options,
                               const RunSummary& summary) {
  Report report(fmt::format("{}: labial run", manifest.speaker.id));
  report.Paragraph(fmt::format("Manifest {} ({} items, language {}).", manifest.path.string(),
                               manifest.items.size(), manifest.speaker.language));
  report.Preformatted(summary.BriefReport());
  // The figures go to a staging folder that replaces DIR/report/figures once the page is written:
  // a failure (a full disk) leaves the previous report and its figures as they were.
  StagingDir figures(options.out_dir / "report" / "figures");
  CalibrationSection(options, &report);
  CaptureSection(summary, &report);
  ParamsSection(manifest, options, summary, figures.path(), &report);
  SigmoidsSection(summary, figures.path(), &report);
  EvaluationSection(manifest, options, figures.path(), &report);
  const fs::path path = options.out_dir / "report" / "index.html";
  report.Write(path);
  figures.Commit();
  return path;
}

}  // namespace

fs::path WriteRunReport(const Manifest& manifest, const RunOptions& options,
                        const RunSummary& summary) {
  try {
    return WriteRunReportOrThrow(manifest, options, summary);
  } catch (const DataError& e) {
    // Named by the report's folder: the file that failed may be a staging one, gone by now.
    throw DataError(
        options.out_dir / "report", "",
        std::string("the report could not be written, the previous one is kept: ") + e.what());
  }
}

}  // namespace labial::pipeline
