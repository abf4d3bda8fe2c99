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
#include "core/phonetics/speech_audio.h"
#include "faces/export.h"
#include "faces/lip_mesh.h"
#include "faces/mesh_stills.h"
#include "pipeline/lip_animation.h"
#include "pipeline/report.h"
#include "pipeline/stamp.h"
#include "plot/plot.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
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

std::string Seconds(double seconds) { return fmt::format("{:.1f} s", seconds); }

const char* StatusName(ItemStatus status) {
  switch (status) {
    case ItemStatus::kDone:
      return "ingested";
    case ItemStatus::kReused:
      return "up to date";
    case ItemStatus::kFailed:
      return "failed";
    case ItemStatus::kOtherShard:
      return "other shard";
  }
  return "?";
}

// What each stage did and what it cost, then the items that failed or carry a warning.
void SummarySection(const RunSummary& summary, Report* report) {
  report->Heading("Run summary");
  std::vector<std::vector<std::string>> stages;
  if (!summary.capture.items.empty()) {
    stages.push_back(
        {"capture",
         fmt::format("{} captured, {} up to date, {} failed", summary.capture.processed,
                     summary.capture.skipped, summary.capture.failed),
         Seconds(summary.capture.seconds)});
  }
  std::string ingest =
      fmt::format("{} ingested, {} up to date, {} failed", summary.Count(ItemStatus::kDone),
                  summary.Count(ItemStatus::kReused), summary.Count(ItemStatus::kFailed));
  if (summary.Count(ItemStatus::kOtherShard) > 0) {
    ingest += fmt::format(", {} in other shards", summary.Count(ItemStatus::kOtherShard));
  }
  stages.push_back({"parameters", ingest, Seconds(summary.ingest_s)});
  if (summary.trained || summary.training_reused) {
    stages.push_back({"training",
                      summary.training_reused
                          ? "reference set up to date, reused"
                          : fmt::format("{} items, {} phonemes", summary.training.items_used,
                                        summary.training.phonemes),
                      Seconds(summary.training_s)});
  }
  if (summary.evaluated) {
    stages.push_back(
        {"evaluation",
         fmt::format("RMSE {:.2f} % of range, r {:.3f}{}", summary.overall_rmse_percent,
                     summary.overall_r, summary.evaluation_reused ? " (up to date, reused)" : ""),
         Seconds(summary.evaluation_s)});
  }
  stages.push_back({"total before this report", "", Seconds(summary.seconds)});
  report->Table({"stage", "result", "time"}, stages);

  std::vector<std::vector<std::string>> problems;
  for (const ItemOutcome& item : summary.items) {
    if (item.status == ItemStatus::kFailed) {
      problems.push_back({item.id, StatusName(item.status), item.error});
    }
    for (const std::string& warning : item.warnings) {
      problems.push_back({item.id, std::string(StatusName(item.status)) + ", warning", warning});
    }
  }
  if (!problems.empty()) {
    report->Subheading("Items that failed or carry a warning");
    report->Table({"item", "status", "problem"}, problems);
  }
}

// The training summary (TrainingSummary): per parameter, the transitions met and fitted and the
// fit errors; the ST-on-PR dependency of the set.
void TrainingTable(const RunSummary& summary, const ReferenceSet& set, Report* report) {
  if (summary.trained) {
    const TrainingSummary& t = summary.training;
    report->Paragraph(
        fmt::format("Trained on {} of {} items ({} isolated vowels, {} phonemes) in {:.2f} s.",
                    t.items_used, t.items_given, t.vowel_items, t.phonemes, t.time_s));
    std::vector<std::vector<std::string>> rows;
    for (const LabialParam param : kAllLabialParams) {
      const ParamTrainingSummary& p = t.params[static_cast<int>(param)];
      if (!p.available) {
        rows.push_back({LabialParamName(param), "not available in the recordings", "", "", "", "",
                        "", "", "", ""});
        continue;
      }
      std::string reasons;
      for (const auto& [reason, n] : t.RejectionReasons(param)) {
        reasons += fmt::format("{}{} {}", reasons.empty() ? "" : "; ", n, reason);
      }
      rows.push_back({LabialParamName(param), std::to_string(p.transitions_found),
                      std::to_string(p.transitions_fitted), std::to_string(p.transitions_flat),
                      std::to_string(p.transitions_rejected), std::to_string(p.references),
                      Fixed(p.FitErrorPercentile(50), 2), Fixed(p.FitErrorPercentile(90), 2),
                      Fixed(p.FitErrorPercentile(100), 2), reasons});
    }
    report->Table({"parameter", "transitions", "fitted", "flat", "rejected", "references",
                   "fit error median %", "p90 %", "max %", "rejected because"},
                  rows);
  }
  const StOnPrDependency& d = set.constraints.st_on_pr;
  report->Paragraph(fmt::format("ST on PR: slope {:.3f} mm/mm, r = {:.3f} over {} samples: {}.",
                                d.slope, d.correlation, d.num_samples,
                                d.used ? "used" : "not used"));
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
  report->Heading("Training");
  TrainingTable(summary, set, report);
  report->Subheading("Learnt sigmoids");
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

// One row per model of summary.json's "comparison": overall, per parameter, closures.
template <typename Figure>
std::vector<std::vector<std::string>> ComparisonRows(const nlohmann::json& comparison,
                                                     const Figure& figure) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& model : comparison) {
    std::vector<std::string> row = {model.value("model", "?"),
                                    Fixed(figure(model, "rmse_percent"), 2),
                                    Fixed(figure(model, "r"), 3)};
    for (const LabialParam param : kAllLabialParams) {
      const char* name = LabialParamName(param);
      const bool has = model.contains("parameters") && model["parameters"].contains(name);
      const nlohmann::json node = has ? model["parameters"][name] : nlohmann::json::object();
      row.push_back(Fixed(figure(node, "rmse_percent"), 2));
      row.push_back(Fixed(figure(node, "r"), 3));
    }
    const double closed = figure(model, "bilabials_within_tolerance");
    row.push_back(std::isfinite(closed) ? fmt::format("{:.0f} %", 100 * closed) : "-");
    rows.push_back(std::move(row));
  }
  return rows;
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
    for (const LabialParam param : kAllLabialParams) {
      const char* name = LabialParamName(param);
      if (!json["parameters"].contains(name)) continue;
      const nlohmann::json& node = json["parameters"][name];
      rows.push_back({name, Fixed(figure(node, "rmse_percent"), 2), Fixed(figure(node, "r"), 3)});
    }
  }
  rows.push_back({"paper (Robert et al. 2007)", "11.66", "0.67"});
  report->Table({"", "RMSE % of range", "r"}, rows);
  if (json.contains("bilabial_closure") && json["bilabial_closure"].contains("labial")) {
    const nlohmann::json& closure = json["bilabial_closure"];
    const auto count = [](const nlohmann::json& c) {
      return fmt::format("{} of {}", c.value("within", 0), c.value("bilabials", 0));
    };
    report->Paragraph(fmt::format(
        "Bilabial closures reached (LA within {} mm of the closure value): {} predicted{}.",
        closure.value("tolerance_mm", 0.0), count(closure["labial"]),
        closure.contains("measured") ? ", " + count(closure["measured"]) + " measured" : ""));
  }
  if (json.contains("comparison") && json["comparison"].is_array()) {
    report->Subheading("Against the baseline and the ablation");
    report->Table({"model", "RMSE % of range", "r", "LA RMSE %", "LA r", "PR RMSE %", "PR r",
                   "ST RMSE %", "ST r", "JA RMSE %", "JA r", "bilabials closed"},
                  ComparisonRows(json["comparison"], figure));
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

// The glTF export (faces/) of the first test sentence the evaluation kept: the .glb beside the
// report and stills of its mesh at the sentence's key poses. A failure is logged, never fatal.
// The speaker's lips with speech: the text of the first test sentence spoken by espeak-ng, its
// phones timed by espeak-ng's own events, synthesised with the reference set (auto), as a lip
// animation that carries the sound (`labial synth --text ... --video`). A failure (no text, no
// voice for the language) is logged, never fatal.
void SpeechSection(const Manifest& manifest, const RunOptions& options, const fs::path& figures,
                   Report* report) {
  const fs::path refset_file = options.out_dir / "speaker.h5";
  if (!fs::exists(refset_file)) return;
  for (const ManifestItem& item : manifest.items) {
    if (item.split != Split::kTest || item.text.empty()) continue;
    try {
      const ReferenceSet refset = ReadReferenceSet(refset_file);
      const Inventory inventory =
          Inventory::Load(manifest.speaker.language.empty() ? "fr" : manifest.speaker.language);
      PhonemizeOptions po;
      po.language = inventory.language();
      const SpokenText spoken = Speak(item.text, inventory, po);
      const SynthesisOptions synthesis;
      const SynthesisResult paper =
          Synthesizer(refset, inventory, synthesis).Synthesize(spoken.phones);
      const ModelPredictor predictor(refset, inventory, synthesis);
      std::string models;
      const ParamTracks tracks = SynthesizeWithModel(predictor, ModelRequest::kAuto, synthesis,
                                                     spoken.phones, paper, &models);
      std::vector<TimedLabel> labels;
      for (const Phone& p : spoken.phones.phones)
        labels.push_back({p.start_s, p.end_s, p.pause ? std::string() : p.symbol});
      const fs::path video = figures / ("speech_" + item.id + ".webm");
      WriteLipAnimation(video, {{"synthesised", tracks}}, labels, {}, &spoken.audio);
      report->Heading("Speech with the lips");
      report->Video(video, fmt::format("\"{}\" spoken by espeak-ng, the lips synthesised for "
                                       "its phone timings ({}), with the sound",
                                       item.text, models));
    } catch (const std::exception& e) {
      Log().warn("report: the speech animation of {} was not written: {}", item.id, e.what());
    }
    return;
  }
}

void FaceExportSection(const Manifest& manifest, const RunOptions& options, const fs::path& figures,
                       Report* report) {
  const fs::path predicted = options.out_dir / "evaluation" / "trajectories.h5";
  const fs::path refset_file = options.out_dir / "speaker.h5";
  if (!fs::exists(predicted) || !fs::exists(refset_file)) return;
  try {
    TrackFileReader reader(predicted);
    for (const ManifestItem& item : manifest.items) {
      if (item.split != Split::kTest || !reader.HasParams(item.id)) continue;
      const ParamTracks tracks = reader.ReadParams(item.id);
      if (tracks.num_frames() == 0) continue;
      const ReferenceSet refset = ReadReferenceSet(refset_file);
      const Inventory inventory =
          Inventory::Load(manifest.speaker.language.empty() ? "fr" : manifest.speaker.language);
      faces::FaceExportOptions export_options;
      export_options.format = faces::FaceFormat::kGltf;
      export_options.name = item.id;
      const std::string glb = "lips_" + item.id + ".glb";
      faces::WriteFaceExport(figures / glb, tracks, {}, refset, inventory, export_options);
      // Key poses: the closest closure, the widest opening, the most protruded, the most stretched.
      const faces::LipMesh mesh = faces::BuildLipMesh(
          faces::LoadGltfMap(), faces::SpeakerValuesFromReferenceSet(refset, inventory));
      std::vector<faces::MeshPose> poses;
      const auto add = [&](LabialParam param, bool lowest, const char* what) {
        const Eigen::VectorXd column = tracks.Column(param);
        Eigen::Index frame = 0;
        if (lowest) {
          column.minCoeff(&frame);
        } else {
          column.maxCoeff(&frame);
        }
        const Eigen::VectorXd row = tracks.values.row(frame).transpose();
        poses.push_back(
            {fmt::format("{} (t = {:.2f} s)", what, tracks.time(frame)), mesh.Weights(row.data())});
      };
      add(LabialParam::kLA, true, "closure");
      add(LabialParam::kLA, false, "widest opening");
      add(LabialParam::kPR, false, "most protruded");
      add(LabialParam::kST, false, "most stretched");
      const fs::path stills = figures / ("lips_" + item.id + "_stills.png");
      faces::WriteMeshStills(stills, mesh, poses);
      report->Heading("Talking-head export");
      report->Paragraph(fmt::format(
          "{}: report/figures/{} is the predicted trajectory as binary glTF 2.0, a lip-and-jaw "
          "mesh "
          "with morph targets LA, PR, ST and JA and their weights animated at {:g} Hz ({} keys; "
          "labial synth --format gltf writes the same for any sentence, data/faces/README.md).",
          item.id, glb, tracks.rate_hz, tracks.num_frames()));
      report->Image(stills, item.id + ": the glTF mesh at key poses, front above, profile below");
      return;
    }
  } catch (const DataError& e) {
    Log().warn("report: the glTF export was not written: {}", e.what());
  }
}

// The three synthesis models side by side and which one each parameter uses (h15w): from the
// evaluation's summary.json ("comparison", "auto").
void ModelsSection(const RunOptions& options, Report* report) {
  const fs::path file = options.out_dir / "evaluation" / "summary.json";
  if (!fs::exists(file)) return;
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadFile(file));
  } catch (const nlohmann::json::exception& e) {
    throw DataError(file, "", std::string("not valid JSON: ") + e.what());
  }
  if (!json.contains("auto") || !json.contains("comparison")) return;
  const auto number = [](const nlohmann::json& node, const char* key) {
    return node.contains(key) && node[key].is_number() ? node[key].get<double>() : std::nan("");
  };
  report->Subheading("Models side by side, and which one each parameter uses");
  std::vector<std::vector<std::string>> rows;
  for (const auto& model : json["comparison"]) {
    if (!model.contains("parameters")) continue;
    std::vector<std::string> row = {model.value("model", "?"),
                                    Fixed(number(model, "rmse_percent"), 2),
                                    Fixed(number(model, "r"), 3)};
    for (const char* p : {"LA", "PR", "ST", "JA"}) {
      row.push_back(
          Fixed(number(model["parameters"].value(p, nlohmann::json::object()), "rmse_percent"), 2));
    }
    row.push_back(Fixed(100.0 * number(model, "closed_frames_held"), 1));
    rows.push_back(std::move(row));
  }
  report->Table({"model", "RMSE %", "r", "LA RMSE %", "PR RMSE %", "ST RMSE %", "JA RMSE %",
                 "closed frames held %"},
                rows);
  std::vector<std::vector<std::string>> choice;
  for (const char* param : {"LA", "PR", "ST", "JA"}) {
    if (!json["auto"].contains(param)) continue;
    const nlohmann::json& node = json["auto"][param];
    const nlohmann::json cv = node.value("cv_rmse_percent", nlohmann::json::object());
    choice.push_back({param, node.value("uses", node.value("model", "?")),
                      Fixed(number(cv, "paper"), 2), Fixed(number(cv, "dominance"), 2),
                      Fixed(number(cv, "window"), 2), Fixed(number(cv, "auto"), 2)});
  }
  report->Table({"parameter", "auto uses", "paper CV RMSE %", "dominance CV RMSE %",
                 "window CV RMSE %", "auto CV RMSE %"},
                choice);
}

}  // namespace

namespace {

fs::path WriteRunReportOrThrow(const Manifest& manifest, const RunOptions& options,
                               const RunSummary& summary) {
  Report report(fmt::format("{}: labial run", manifest.speaker.id));
  report.Paragraph(fmt::format("Manifest {} ({} items, language {}).", manifest.path.string(),
                               manifest.items.size(), manifest.speaker.language));
  SummarySection(summary, &report);
  // The figures go to a staging folder that replaces DIR/report/figures once the page is written:
  // a failure (a full disk) leaves the previous report and its figures as they were.
  StagingDir figures(options.out_dir / "report" / "figures");
  CalibrationSection(options, &report);
  CaptureSection(summary, &report);
  ParamsSection(manifest, options, summary, figures.path(), &report);
  SigmoidsSection(summary, figures.path(), &report);
  EvaluationSection(manifest, options, figures.path(), &report);
  ModelsSection(options, &report);
  FaceExportSection(manifest, options, figures.path(), &report);
  SpeechSection(manifest, options, figures.path(), &report);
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
