#include "simulator/simulate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/hdf5.h"
#include "core/io/manifest.h"
#include "core/io/sha256.h"
#include "core/io/track_file.h"
#include "core/log.h"
#include "core/phonetics/inventory.h"
#include "simulator/articulation.h"
#include "simulator/corpus.h"
#include "simulator/face.h"
#include "simulator/speaker.h"

namespace labial::sim {

bool SimulateOptions::Check() const {
  return !preset.empty() && !speaker_file.empty() && !out_dir.empty() && threads >= 0 &&
         rig.Check() && render_options.Check() && board.Check() &&
         corner_occlusion_probability >= 0 && corner_occlusion_probability <= 1 &&
         drop_frame_probability >= 0 && drop_frame_probability < 0.5;
}

std::string SimulateSummary::BriefReport() const {
  return fmt::format(
      "{} items, {:.1f} s of speech, {} frames per camera, {} images ({} calibration poses), "
      "{} lip-corner occlusions, {} dropped frames; manifest {}",
      items, speech_s, frames, images_written, calibration_poses, occlusions, dropped_frames,
      manifest.string());
}

namespace {

// Lossless PNG, fast: zlib level 1 with Huffman coding only. On these noisy 8-bit renders it
// encodes 2.2x faster than the default strategy, decodes faster and is 16 % smaller (measured on a
// 640 x 480 frame: 4.7 vs 10.1 ms, 135 vs 161 kB).
const std::vector<int> kPngParams = {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY,
                                     cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY};

namespace fs = std::filesystem;
constexpr const char* kCameras[2] = {"left", "right"};

// Everything the items share, read-only while items are generated in parallel.
struct Session {
  const SimulateOptions* options = nullptr;
  Speaker speaker;
  Inventory inventory;
  FaceModel* face = nullptr;
  Rig rig;
  std::vector<std::unique_ptr<FaceRenderer>> renderers;  // left, right
  std::mutex hdf5_mutex;                                 // HDF5 is not thread-safe
};

struct ItemResult {
  std::size_t frames = 0;
  std::size_t images = 0;
  std::size_t occlusions = 0;
  std::size_t dropped = 0;
  double duration_s = 0.0;
  std::string truth_sha256;
  std::string annotation_sha256;
};

std::vector<ArticulatorySegment> Segments(const std::vector<TimedPhone>& phones,
                                          const Inventory& inventory) {
  std::vector<ArticulatorySegment> segs;
  for (const TimedPhone& p : phones) {
    ArticulatorySegment s;
    s.symbol = p.symbol;
    s.start_s = p.start_s;
    s.end_s = p.end_s;
    s.phone = p.pause ? PhoneClass::Silence() : PhoneClass::FromPhoneme(inventory.Get(p.symbol));
    segs.push_back(s);
  }
  return segs;
}

std::array<double, kNumLabialParams> ParamsAt(const ParamTracks& params, double t) {
  const double x = std::clamp((t - params.start_s) * params.rate_hz, 0.0,
                              static_cast<double>(params.num_frames() - 1));
  const auto f0 = static_cast<Eigen::Index>(std::floor(x));
  const auto f1 =
      std::min<Eigen::Index>(f0 + 1, static_cast<Eigen::Index>(params.num_frames()) - 1);
  const double w = x - static_cast<double>(f0);
  std::array<double, kNumLabialParams> v;
  for (int p = 0; p < kNumLabialParams; ++p) {
    v[p] = (1 - w) * params.values(f0, p) + w * params.values(f1, p);
  }
  return v;
}

ItemResult SimulateItem(const CorpusItemSpec& item, Session* session) {
  const SimulateOptions& o = *session->options;
  const Speaker& speaker = session->speaker;
  const FaceModel& face = *session->face;
  const Rig& rig = session->rig;
  Rng rng = Rng::ForPart(o.seed, item.id);
  ItemResult result;

  // Timing and articulation.
  const std::vector<TimedPhone> phones = TimeItem(item, session->inventory, speaker, &rng);
  ArticulationOptions aopt;
  aopt.rate_hz = rig.rate_hz;
  const Articulation art =
      Articulate(Segments(phones, session->inventory), speaker, aopt, rng.Next());
  const ParamTracks& params = art.params;
  const std::size_t frames = params.num_frames();
  const std::size_t m = face.size();
  result.frames = frames;
  result.duration_s = phones.back().end_s;
  const HeadMotion head_motion(speaker, rng.Next());

  // Markers per frame, head and world frames.
  MarkerTracks head, world;
  head.rate_hz = world.rate_hz = rig.rate_hz;
  head.frame = MarkerFrame::kHead;
  world.frame = MarkerFrame::kWorld;
  head.names = world.names = face.names();
  head.positions.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(3 * m));
  world.positions.resizeLike(head.positions);
  Eigen::MatrixXd head_pose(static_cast<Eigen::Index>(frames), 12);
  std::vector<Eigen::Isometry3d> head_iso(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    const Eigen::Matrix3Xd pose = face.Pose(ParamsAt(params, params.time(f)));
    const Eigen::Isometry3d h = head_motion.At(params.time(f), rig.head_placement);
    head_iso[f] = h;
    for (std::size_t k = 0; k < m; ++k) {
      const auto ki = static_cast<Eigen::Index>(k);
      head.positions.block<1, 3>(fi, 3 * ki) = pose.col(ki).transpose();
      world.positions.block<1, 3>(fi, 3 * ki) = (h * pose.col(ki)).transpose();
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) head_pose(fi, 3 * r + c) = h.linear()(r, c);
      head_pose(fi, 9 + r) = h.translation()(r);
    }
  }

  // Lip-corner occlusions: in one camera, for 50 to 250 ms.
  struct Occlusion {
    int camera;
    std::size_t marker, first, last;
  };
  std::vector<Occlusion> occlusions;
  for (const char* corner : {"LC", "RC"}) {
    if (rng.Uniform() < o.corner_occlusion_probability && frames > 2) {
      Occlusion oc;
      oc.camera = rng.Uniform() < 0.5 ? 0 : 1;
      oc.marker = static_cast<std::size_t>(face.Index(corner));
      const auto len = static_cast<std::size_t>(std::ceil(rng.Uniform(0.05, 0.25) * rig.rate_hz));
      oc.first = static_cast<std::size_t>(rng.Uniform() * static_cast<double>(frames));
      oc.last = std::min(frames - 1, oc.first + len);
      occlusions.push_back(oc);
    }
  }
  result.occlusions = occlusions.size();

  // Visibility and true image positions per camera.
  std::array<Eigen::MatrixXd, 2> pixels, visible, dropped;
  const Camera* cams[2] = {&rig.left, &rig.right};
  for (int c = 0; c < 2; ++c) {
    pixels[c].setConstant(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(2 * m),
                          kGap);
    visible[c].setZero(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(m));
    dropped[c].setZero(static_cast<Eigen::Index>(frames), 1);
    Rng drop_rng = Rng::ForPart(o.seed, item.id + "/drop/" + kCameras[c]);
    for (std::size_t f = 0; f < frames; ++f) {
      const auto fi = static_cast<Eigen::Index>(f);
      if (f > 0 && drop_rng.Uniform() < o.drop_frame_probability) {
        dropped[c](fi, 0) = 1;
        ++result.dropped;
      }
      for (std::size_t k = 0; k < m; ++k) {
        const auto ki = static_cast<Eigen::Index>(k);
        const Eigen::Vector3d p = world.positions.block<1, 3>(fi, 3 * ki).transpose();
        const Eigen::Vector3d n = head_iso[f].linear() * face.markers()[k].normal;
        Eigen::Vector2d px;
        bool vis = cams[c]->Project(p, &px) && px.x() >= 3 && px.y() >= 3 &&
                   px.x() <= cams[c]->width - 4 && px.y() <= cams[c]->height - 4 &&
                   (session->renderers.empty() || session->renderers[c]->Facing(p, n));
        for (const Occlusion& oc : occlusions) {
          if (oc.camera == c && oc.marker == k && f >= oc.first && f <= oc.last) vis = false;
        }
        if (vis) {
          visible[c](fi, ki) = 1;
          pixels[c](fi, 2 * ki) = px.x();
          pixels[c](fi, 2 * ki + 1) = px.y();
        }
      }
    }
  }

  // Rendering.
  if (o.render) {
    const int samples = std::max(1, o.render_options.blur_samples);
    for (int c = 0; c < 2; ++c) {
      const fs::path dir = o.out_dir / "rec" / item.id / kCameras[c];
      fs::create_directories(dir);
      Rng noise_rng = Rng::ForPart(o.seed, item.id + "/noise/" + kCameras[c]);
      cv::Mat previous;
      for (std::size_t f = 0; f < frames; ++f) {
        const auto fi = static_cast<Eigen::Index>(f);
        cv::Mat image;
        if (dropped[c](fi, 0) > 0 && !previous.empty()) {
          image = previous;
        } else {
          std::vector<MarkerInstance> instances;
          std::vector<Eigen::Matrix3Xd> poses(static_cast<std::size_t>(samples));
          std::vector<Eigen::Isometry3d> heads(static_cast<std::size_t>(samples));
          for (int s = 0; s < samples; ++s) {
            const double dt = samples == 1
                                  ? 0.0
                                  : (static_cast<double>(s) / (samples - 1) - 0.5) * rig.exposure_s;
            const double t = params.time(f) + dt;
            poses[static_cast<std::size_t>(s)] = face.Pose(ParamsAt(params, t));
            heads[static_cast<std::size_t>(s)] = head_motion.At(t, rig.head_placement);
          }
          for (std::size_t k = 0; k < m; ++k) {
            if (visible[c](fi, static_cast<Eigen::Index>(k)) == 0) continue;
            MarkerInstance inst;
            for (int s = 0; s < samples; ++s) {
              const auto& h = heads[static_cast<std::size_t>(s)];
              inst.centres.push_back(
                  h * poses[static_cast<std::size_t>(s)].col(static_cast<Eigen::Index>(k)));
              inst.normals.push_back(h.linear() * face.markers()[k].normal);
            }
            instances.push_back(std::move(inst));
          }
          image = session->renderers[c]->RenderFrame(instances, &noise_rng, true);
        }
        const fs::path file = dir / fmt::format("{:05d}.png", f);
        if (!cv::imwrite(file.string(), image, kPngParams)) {
          throw DataError(file, "", "cannot write the image");
        }
        previous = image;
        ++result.images;
      }
    }
  }

  // Annotation.
  Annotation ann;
  ann.xmin = 0.0;
  ann.xmax = phones.back().end_s;
  Tier tier;
  tier.name = "phones";
  for (const TimedPhone& p : phones) {
    tier.intervals.push_back({p.start_s, p.end_s, p.pause ? std::string() : p.symbol, {}, 0});
  }
  ann.tiers.push_back(tier);
  const fs::path ann_path = o.out_dir / "ann" / (item.id + ".TextGrid");
  WriteAnnotation(ann, ann_path);
  result.annotation_sha256 = Sha256OfFile(ann_path);

  // Ground truth.
  const fs::path truth_path = o.out_dir / "truth" / (item.id + ".h5");
  {
    std::lock_guard<std::mutex> lock(session->hdf5_mutex);
    TrackFileWriter out(truth_path);
    out.SetRootAttribute("speaker", speaker.id);
    out.SetRootAttribute("generator", "labial simulate");
    out.AddMarkers(item.id, world);
    out.AddParams(item.id, params);
    ExtraTrack extra;
    extra.rate_hz = rig.rate_hz;
    extra.unit = "mm";
    for (const auto& name : head.names) {
      for (const char* axis : {"x", "y", "z"}) extra.columns.push_back(name + "." + axis);
    }
    extra.values = head.positions;
    out.AddExtra(item.id, "markers_head", extra);
    ExtraTrack pose;
    pose.rate_hz = rig.rate_hz;
    pose.unit = "mm";
    pose.columns = {"r00", "r01", "r02", "r10", "r11", "r12",
                    "r20", "r21", "r22", "tx",  "ty",  "tz"};
    pose.values = head_pose;
    out.AddExtra(item.id, "head_pose", pose);
    for (int c = 0; c < 2; ++c) {
      ExtraTrack px;
      px.rate_hz = rig.rate_hz;
      px.unit = "px";
      for (const auto& name : head.names) {
        px.columns.push_back(name + ".u");
        px.columns.push_back(name + ".v");
      }
      px.values = pixels[c];
      out.AddExtra(item.id, std::string("pixels_") + kCameras[c], px);
      ExtraTrack vis;
      vis.rate_hz = rig.rate_hz;
      vis.columns = head.names;
      vis.values = visible[c];
      out.AddExtra(item.id, std::string("visible_") + kCameras[c], vis);
      ExtraTrack drop;
      drop.rate_hz = rig.rate_hz;
      drop.columns = {"dropped"};
      drop.values = dropped[c];
      out.AddExtra(item.id, std::string("dropped_") + kCameras[c], drop);
    }
    out.Commit();
  }
  result.truth_sha256 = Sha256OfFile(truth_path);
  return result;
}

void WriteRigTruth(const fs::path& path, const Session& s, const std::vector<BoardPose>& boards,
                   const ChessboardOptions& board) {
  hdf5::FileWriter out(path);
  const hdf5::Group& root = out.root();
  root.SetAttribute("labial_format", "simulated_rig");
  root.SetAttribute("format_version", 1);
  root.SetAttribute("world_frame", "left camera");
  for (const Camera* cam : {&s.rig.left, &s.rig.right}) {
    const hdf5::Group g = root.CreateGroup("cameras/" + cam->name);
    g.WriteMatrix("K", cam->K());
    g.WriteVector("distortion", std::vector<double>(cam->distortion.begin(), cam->distortion.end()))
        .SetAttribute("order", "k1 k2 p1 p2 k3 (OpenCV)");
    g.WriteMatrix("R", cam->R).SetAttribute("meaning", "x_cam = R x_world + t");
    g.WriteMatrix("t", Eigen::MatrixXd(cam->t)).SetAttribute("unit", "mm");
    g.SetAttribute("width", cam->width);
    g.SetAttribute("height", cam->height);
  }
  root.SetAttribute("rate_hz", s.rig.rate_hz);
  root.SetAttribute("exposure_s", s.rig.exposure_s);
  root.WriteMatrix("head_placement", s.rig.head_placement.matrix())
      .SetAttribute("meaning", "head frame to world (left camera) before head motion, mm");
  const hdf5::Group face = root.CreateGroup("face");
  const Eigen::Matrix3Xd tmpl = s.face->Template();
  face.WriteMatrix("template", Eigen::MatrixXd(tmpl.transpose())).SetAttribute("unit", "mm");
  face.WriteStrings("names", s.face->names());
  Eigen::MatrixXd normals(static_cast<Eigen::Index>(s.face->size()), 3);
  for (std::size_t k = 0; k < s.face->size(); ++k) {
    normals.row(static_cast<Eigen::Index>(k)) = s.face->markers()[k].normal.transpose();
  }
  face.WriteMatrix("normals", normals);
  face.SetAttribute("marker_diameter_mm", s.options->render_options.marker_diameter_mm);
  const hdf5::Group b = root.CreateGroup("calibration_boards");
  b.SetAttribute("cols", board.cols);
  b.SetAttribute("rows", board.rows);
  b.SetAttribute("square_mm", board.square_mm);
  hdf5::Array<double> poses;
  poses.dims = {boards.size(), 4, 4};
  for (const BoardPose& p : boards) {
    const Eigen::Matrix4d mtx = p.board_to_world.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) poses.values.push_back(mtx(r, c));
    }
  }
  if (!boards.empty()) b.WriteArray("board_to_world", poses);
  out.Commit();
}

// Runs fn(i) for i in [0, n) on `threads` threads; rethrows the first exception.
template <typename Fn>
void ParallelFor(std::size_t n, int threads, Fn fn) {
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= n) return;
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error) return;
      }
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

SimulateSummary Simulate(const SimulateOptions& o, Progress* progress) {
  if (!o.Check())
    throw UsageError(
        "simulate: invalid options (speaker file, output folder, rig or render settings)");
  Session session;
  session.options = &o;
  session.speaker = LoadSpeaker(o.speaker_file);
  session.inventory = Inventory::Load(session.speaker.language);
  const std::string lang = session.speaker.language;
  const fs::path logatoms =
      o.logatoms_file.empty() ? DataFile("corpus/" + lang + "_logatoms.yaml") : o.logatoms_file;
  const fs::path sentences =
      o.sentences_file.empty() ? DataFile("corpus/" + lang + "_sentences.tsv") : o.sentences_file;
  const std::vector<CorpusItemSpec> items =
      DesignCorpus(session.inventory, o.preset, logatoms, sentences);
  FaceModel face(session.speaker);
  session.face = &face;
  session.rig = MakeRig(o.rig);
  const int threads = o.threads > 0
                          ? o.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  fs::create_directories(o.out_dir / "ann");
  fs::create_directories(o.out_dir / "truth");
  Log().info("simulate: preset {}, speaker {} ({}), {} items, seed {}, {} threads{}", o.preset,
             session.speaker.id, StrategyName(session.speaker.strategy), items.size(), o.seed,
             threads, o.render ? "" : ", no rendering");

  SimulateSummary summary;
  std::vector<BoardPose> boards;
  if (o.render) {
    for (const Camera* cam : {&session.rig.left, &session.rig.right}) {
      session.renderers.push_back(
          std::make_unique<FaceRenderer>(*cam, session.rig.head_placement, o.render_options));
    }
    Rng board_rng = Rng::ForPart(o.seed, "calibration");
    boards = MakeBoardPoses(session.rig, o.board, &board_rng);
    if (static_cast<int>(boards.size()) < o.board.poses) {
      throw UsageError(
          fmt::format("only {} of {} chessboard poses fit in both cameras: use a smaller board",
                      boards.size(), o.board.poses));
    }
    fs::create_directories(o.out_dir / "calib");
    const ChessboardRenderer left_board(session.rig.left), right_board(session.rig.right);
    const ChessboardRenderer* board_renderers[2] = {&left_board, &right_board};
    ReportStart(progress, "calibration images", 2 * boards.size());
    ParallelFor(2 * boards.size(), threads, [&](std::size_t i) {
      const std::size_t pose = i / 2;
      const int c = static_cast<int>(i % 2);
      Rng rng = Rng::ForPart(o.seed, fmt::format("calibration/{}/{}", pose, kCameras[c]));
      const cv::Mat image =
          board_renderers[c]->Render(o.board, boards[pose], o.render_options.noise_sd, &rng);
      const fs::path file = o.out_dir / "calib" / fmt::format("{}{:02d}.png", kCameras[c], pose);
      if (!cv::imwrite(file.string(), image, kPngParams)) {
        throw DataError(file, "", "cannot write the image");
      }
      ReportAdvance(progress);
    });
    ReportFinish(progress);
    summary.images_written += 2 * boards.size();
    summary.calibration_poses = boards.size();
  }

  std::vector<ItemResult> results(items.size());
  ReportStart(progress, "items", items.size());
  ParallelFor(items.size(), threads, [&](std::size_t i) {
    results[i] = SimulateItem(items[i], &session);
    ReportAdvance(progress);
  });
  ReportFinish(progress);

  WriteRigTruth(o.out_dir / "truth" / "rig.h5", session, boards, o.board);
  WriteFileAtomically(o.out_dir / "speaker.yaml", session.speaker.source);

  // The manifest.
  Manifest m;
  m.speaker.id = session.speaker.id;
  m.speaker.language = session.speaker.language;
  m.rate_hz = session.rig.rate_hz;
  if (o.render) {
    labial::Rig rig;
    CalibrationImages ci;
    ci.left_pattern = "calib/left*.png";
    ci.right_pattern = "calib/right*.png";
    ci.board_cols = o.board.cols;
    ci.board_rows = o.board.rows;
    ci.square_mm = o.board.square_mm;
    rig.calibration_images = ci;
    m.rig = rig;
  }
  const Eigen::Matrix3Xd tmpl = face.Template();
  for (std::size_t k = 0; k < face.size(); ++k) {
    m.markers.template_markers.push_back(
        {face.markers()[k].name, tmpl.col(static_cast<Eigen::Index>(k))});
  }
  m.markers.rigid = face.rigid_names();
  const MarkerMapNames names;
  ParamMapping la;
  la.kind = MappingKind::kDistance;
  la.markers = {names.upper_lip, names.lower_lip};
  la.deviation = false;
  ParamMapping pr;
  pr.kind = MappingKind::kMeanOf;
  pr.markers = {names.upper_lip, names.lower_lip};
  pr.axis = 2;
  pr.deviation = true;
  ParamMapping st;
  st.kind = MappingKind::kDistance;
  st.markers = {names.left_corner, names.right_corner};
  st.deviation = true;
  ParamMapping ja;
  ja.kind = MappingKind::kMeanOf;
  ja.markers = {names.chin};
  ja.axis = 1;
  ja.axis_sign = -1;
  ja.deviation = true;
  m.markers.params = {la, pr, st, ja};
  const double px_per_mm = o.rig.focal_px / o.rig.distance_mm;
  m.detection.marker_size_px = o.render_options.marker_diameter_mm * px_per_mm;
  m.detection.contrast = 0.15;
  m.detection.dark_markers = true;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const CorpusItemSpec& spec = items[i];
    ManifestItem item;
    item.id = spec.id;
    item.category = spec.category;
    item.split = spec.split;
    item.text = spec.text;
    if (o.render) {
      item.recording_kind = RecordingKind::kStereo;
      item.stereo.left.path = fs::path("rec") / spec.id / "left" / "%05d.png";
      item.stereo.right.path = fs::path("rec") / spec.id / "right" / "%05d.png";
    } else {
      item.recording_kind = RecordingKind::kTracks;
      item.tracks.file.path = fs::path("truth") / (spec.id + ".h5");
      item.tracks.file.sha256 = results[i].truth_sha256;
      item.tracks.item = spec.id;
      item.tracks.format = TracksFormat::kLabialHdf5;
    }
    ItemAnnotation ann;
    ann.file.path = fs::path("ann") / (spec.id + ".TextGrid");
    ann.file.sha256 = results[i].annotation_sha256;
    ann.tier = "phones";
    item.annotation = ann;
    m.items.push_back(std::move(item));

    summary.frames += results[i].frames;
    summary.images_written += results[i].images;
    summary.occlusions += results[i].occlusions;
    summary.dropped_frames += results[i].dropped;
    summary.speech_s += results[i].duration_s;
  }
  summary.items = items.size();
  summary.manifest = o.out_dir / "manifest.yaml";
  WriteManifest(summary.manifest, m);
  Log().info("simulate: {}", summary.BriefReport());
  return summary;
}

}  // namespace labial::sim
