// Items recorded as C3D, TRC or BTS TDF ingest through LoadItemParams as an .h5 item does: the
// same face, moving and with head motion, written in each format, gives the same parameters. The
// TDF cases are written here byte by byte after the layout capture/tdf.h documents (calibration
// block format 1, Seelab; 2D block format 2, PCK; 3D block format 4, by frame): its 3D block is
// read when it has one, its 2D centroids triangulated with its calibration otherwise.
#include "params/mocap_tracks.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "capture/c3d.h"
#include "capture/tdf.h"
#include "capture/trc.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "params/item_params.h"

namespace labial {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kRateHz = 120.0;
constexpr int kFrames = 240;

// The example manifest's nine markers (corpus_manifest/example.yaml), head frame, mm.
const std::vector<std::pair<std::string, Eigen::Vector3d>>& Template() {
  static const std::vector<std::pair<std::string, Eigen::Vector3d>> markers = {
      {"UL", {0, 12, 8}},   {"LL", {0, -12, 8}}, {"LC", {-25, 0, 0}},
      {"RC", {25, 0, 0}},   {"CH", {0, -45, 0}}, {"NT", {0, 35, 22}},
      {"F1", {-30, 85, 0}}, {"F2", {30, 85, 0}}, {"F3", {0, 95, 5}}};
  return markers;
}

std::string ManifestHead() {
  std::string yaml =
      "labial_manifest: 1\nspeaker: {id: mocap01, language: fr}\nrate_hz: 120\nmarkers:\n"
      "  template:\n";
  for (const auto& [name, p] : Template()) {
    yaml += fmt::format("    - {{name: {}, position: [{}, {}, {}]}}\n", name, p.x(), p.y(), p.z());
  }
  yaml +=
      "  rigid: [NT, F1, F2, F3]\n  params:\n    LA: {distance: [UL, LL]}\n"
      "    PR: {mean_of: [UL, LL], axis: z}\n    ST: {distance: [LC, RC], deviation: true}\n"
      "    JA: {mean_of: [CH], axis: -y}\nitems:\n";
  return yaml;
}

// The face speaking (lips opening and closing, protruding, corners spreading, jaw) while the head
// turns and moves, in a lab frame 1 m from the cameras' origin.
MarkerTracks MovingFace() {
  MarkerTracks t;
  t.rate_hz = kRateHz;
  t.frame = MarkerFrame::kWorld;
  for (const auto& [name, p] : Template()) t.names.push_back(name);
  t.positions.resize(kFrames, 3 * static_cast<Eigen::Index>(Template().size()));
  for (int f = 0; f < kFrames; ++f) {
    const double s = f / kRateHz;
    const double open = 5.0 * std::sin(2 * M_PI * 1.5 * s);  // lips, mm
    const double protrude = 3.0 * std::sin(2 * M_PI * 0.8 * s);
    const double spread = 2.0 * std::cos(2 * M_PI * 1.1 * s);
    const double jaw = 4.0 * (0.5 + 0.5 * std::sin(2 * M_PI * 1.5 * s));
    const Eigen::Matrix3d head =
        (Eigen::AngleAxisd(0.08 * std::sin(2 * M_PI * 0.4 * s), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.05 * std::sin(2 * M_PI * 0.3 * s), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    const Eigen::Vector3d shift(10.0 * std::sin(2 * M_PI * 0.25 * s), 1000.0,
                                5.0 * std::cos(2 * M_PI * 0.2 * s));
    for (std::size_t m = 0; m < Template().size(); ++m) {
      const auto& [name, rest] = Template()[m];
      Eigen::Vector3d p = rest;
      if (name == "UL") p += Eigen::Vector3d(0, open, protrude);
      if (name == "LL") p += Eigen::Vector3d(0, -open - jaw, protrude);
      if (name == "LC") p.x() -= spread;
      if (name == "RC") p.x() += spread;
      if (name == "CH") p.y() -= jaw;
      t.positions.block<1, 3>(f, 3 * static_cast<Eigen::Index>(m)) = (head * p + shift).transpose();
    }
  }
  return t;
}

// ---------------------------------------------------------------- a TDF writer for the test
class Bytes {
 public:
  void U16(std::uint16_t v) { Raw(&v, 2); }
  void I16(std::int16_t v) { Raw(&v, 2); }
  void U32(std::uint32_t v) { Raw(&v, 4); }
  void I32(std::int32_t v) { Raw(&v, 4); }
  void F32(double v) {
    const float f = static_cast<float>(v);
    Raw(&f, 4);
  }
  void F64(double v) { Raw(&v, 8); }
  void Text(const std::string& s, std::size_t n) {
    std::string padded = s;
    padded.resize(n, '\0');
    data += padded;
  }
  std::string data;

 private:
  void Raw(const void* p, std::size_t n) { data.append(static_cast<const char*>(p), n); }
};

struct TdfBlock {
  std::uint32_t type, format;
  std::string bytes;
};

std::string TdfFileBytes(const std::vector<TdfBlock>& blocks) {
  constexpr std::uint32_t kKey[4] = {0x41604B82, 0xCA8411D3, 0xACB60060, 0x080C6816};
  Bytes header;
  for (std::uint32_t k : kKey) header.U32(k);
  header.U32(1);  // version
  header.I32(static_cast<std::int32_t>(blocks.size()));
  header.data.resize(64, '\0');
  std::size_t offset = 64 + 288 * blocks.size();
  for (const TdfBlock& b : blocks) {
    Bytes entry;
    entry.U32(b.type);
    entry.U32(b.format);
    entry.I32(static_cast<std::int32_t>(offset));
    entry.I32(static_cast<std::int32_t>(b.bytes.size()));
    entry.data.resize(288, '\0');
    header.data += entry.data;
    offset += b.bytes.size();
  }
  for (const TdfBlock& b : blocks) header.data += b.bytes;
  return header.data;
}

// Four cameras 1 m in front of the face, looking at it, with a mild Seelab distortion.
std::vector<capture::TdfCamera> Cameras() {
  std::vector<capture::TdfCamera> cameras;
  const Eigen::Vector3d target(0, 1000, 0);
  const std::vector<Eigen::Vector3d> centres = {
      {-350, 1150, 900}, {350, 1150, 900}, {-300, 850, 950}, {300, 850, 950}};
  for (std::size_t c = 0; c < centres.size(); ++c) {
    capture::TdfCamera cam;
    cam.channel = static_cast<int>(c) + 1;
    const Eigen::Vector3d z = (target - centres[c]).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    cam.R.row(0) = x.transpose();
    cam.R.row(1) = y.transpose();
    cam.R.row(2) = z.transpose();
    cam.T = centres[c];
    cam.focal = {1800, 1800};
    cam.principal_point = {640, 512};
    cam.radial = {-0.06, 0.01};
    cam.decentering = {0.0005, -0.0003};
    cam.viewport_size = {1280, 1024};
    cameras.push_back(cam);
  }
  return cameras;
}

std::string CalibrationBlock(const std::vector<capture::TdfCamera>& cameras) {
  Bytes b;
  b.I32(static_cast<std::int32_t>(cameras.size()));
  b.I32(static_cast<std::int32_t>(capture::TdfDistortionModel::kSeelab1));
  for (int k = 0; k < 3; ++k) b.F32(1.0);  // volume size, m
  for (int k = 0; k < 9; ++k) b.F32(k % 4 == 0 ? 1.0 : 0.0);
  for (int k = 0; k < 3; ++k) b.F32(0.0);
  for (const auto& cam : cameras) b.I16(static_cast<std::int16_t>(cam.channel));
  for (const auto& cam : cameras) {
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) b.F64(cam.R(r, k));
    }
    for (int k = 0; k < 3; ++k) b.F64(cam.T[k] / 1000.0);
    for (const Eigen::Vector2d& v :
         {cam.focal, cam.principal_point, cam.radial, cam.decentering, cam.thin_prism}) {
      b.F64(v.x());
      b.F64(v.y());
    }
    for (int v : {cam.viewport_origin.x(), cam.viewport_origin.y(), cam.viewport_size.x(),
                  cam.viewport_size.y()}) {
      b.I32(v);
    }
  }
  return b.data;
}

// Every marker seen by every camera, in a shuffled order per camera and frame (centroids are
// unlabelled), with 0.05 px of noise.
std::string CentroidBlock(const MarkerTracks& face, const std::vector<capture::TdfCamera>& cams) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<std::vector<std::vector<Eigen::Vector2d>>> points(face.num_frames());
  for (std::size_t f = 0; f < face.num_frames(); ++f) {
    for (const auto& cam : cams) {
      std::vector<Eigen::Vector2d> seen;
      for (std::size_t m = 0; m < face.num_markers(); ++m) {
        seen.push_back(cam.Project(face.Position(f, m)) + Eigen::Vector2d(noise(rng), noise(rng)));
      }
      std::shuffle(seen.begin(), seen.end(), rng);
      points[f].push_back(seen);
    }
  }
  Bytes b;
  b.I32(static_cast<std::int32_t>(cams.size()));
  b.I32(static_cast<std::int32_t>(face.num_frames()));
  b.I32(static_cast<std::int32_t>(face.rate_hz));
  b.F32(0.0);
  b.U32(0);  // observed (distorted) centroids
  for (const auto& cam : cams) b.U16(static_cast<std::uint16_t>(cam.channel));
  for (const auto& frame : points) {
    for (const auto& camera : frame) b.U16(static_cast<std::uint16_t>(camera.size()));
  }
  for (const auto& frame : points) {
    for (const auto& camera : frame) {
      for (const Eigen::Vector2d& p : camera) {
        b.F32(p.x());
        b.F32(p.y());
      }
    }
  }
  return b.data;
}

// The vendor's 3D tracks, by frame without links (format 4), metres; `names` as labels.
std::string TracksBlock(const MarkerTracks& face, const std::vector<std::string>& names) {
  Bytes b;
  b.I32(static_cast<std::int32_t>(face.num_frames()));
  b.I32(static_cast<std::int32_t>(face.rate_hz));
  b.F32(0.0);
  b.I32(static_cast<std::int32_t>(face.num_markers()));
  b.data.resize(b.data.size() + 64, '\0');
  for (const std::string& name : names) b.Text(name, 256);
  for (std::size_t f = 0; f < face.num_frames(); ++f) {
    for (std::size_t m = 0; m < face.num_markers(); ++m) {
      for (int k = 0; k < 3; ++k) b.F32(face.Position(f, m)[k] / 1000.0);
    }
  }
  return b.data;
}

// ---------------------------------------------------------------- the tests
class MocapItems : public ::testing::Test {
 protected:
  // Writes `items` (id: file) into a manifest of the face's markers and loads it.
  Manifest Load(const std::vector<std::pair<std::string, std::string>>& items) {
    std::string yaml = ManifestHead();
    for (const auto& [id, file] : items) {
      yaml += fmt::format(
          "  - {{id: {}, category: sentence, split: train, recording: {{tracks: "
          "{}}}}}\n",
          id, file);
    }
    WriteFileAtomically(dir_ / "manifest.yaml", yaml);
    return LoadManifest(dir_ / "manifest.yaml");
  }
  ItemParams Params(const Manifest& manifest, const std::string& id) {
    for (const ManifestItem& item : manifest.items) {
      if (item.id == id) return LoadItemParams(manifest, item);
    }
    ADD_FAILURE() << "no item " << id;
    return {};
  }
  static double MaxDifference(const ParamTracks& a, const ParamTracks& b) {
    EXPECT_EQ(a.num_frames(), b.num_frames());
    EXPECT_DOUBLE_EQ(a.rate_hz, b.rate_hz);
    double worst = 0.0;
    for (int p = 0; p < kNumLabialParams; ++p) {
      EXPECT_EQ(a.available[p], b.available[p]) << p;
      for (Eigen::Index f = 0;
           f < static_cast<Eigen::Index>(std::min(a.num_frames(), b.num_frames())); ++f) {
        const double x = a.values(f, p), y = b.values(f, p);
        EXPECT_EQ(std::isfinite(x), std::isfinite(y)) << "param " << p << " frame " << f;
        if (std::isfinite(x) && std::isfinite(y)) worst = std::max(worst, std::abs(x - y));
      }
    }
    return worst;
  }
  void WriteH5(const MarkerTracks& face) {
    TrackFileWriter writer(dir_ / "face.h5");
    writer.AddMarkers("h5", face);
    writer.Commit();
  }

  testing::TempDir dir_;
};

TEST_F(MocapItems, C3dTrcAndH5GiveTheSameParameters) {
  const MarkerTracks face = MovingFace();
  WriteH5(face);
  capture::WriteC3d(dir_ / "face.c3d", face);
  capture::WriteTrc(dir_ / "face.trc", face);
  const Manifest m = Load({{"h5", "face.h5"}, {"c3d", "face.c3d"}, {"trc", "face.trc"}});
  const ItemParams h5 = Params(m, "h5");
  const ItemParams c3d = Params(m, "c3d");
  const ItemParams trc = Params(m, "trc");
  EXPECT_EQ(c3d.source_format, "c3d");
  EXPECT_EQ(trc.source_format, "trc");
  EXPECT_EQ(c3d.item_id, "c3d");
  for (int p = 0; p < kNumLabialParams; ++p) EXPECT_TRUE(h5.params.available[p]) << p;
  EXPECT_TRUE(h5.unavailable.empty());
  // C3D stores float32 (1e-4 mm at 1 m), TRC six decimals.
  EXPECT_LT(MaxDifference(h5.params, c3d.params), 2e-3);
  EXPECT_LT(MaxDifference(h5.params, trc.params), 2e-3);
  // The head motion was removed: PR (the lips along the head's z) follows the protrusion alone
  // (+-3 mm), not the head's +-5 mm along the lab's z.
  const Eigen::VectorXd pr = c3d.raw.values.col(static_cast<int>(LabialParam::kPR));
  EXPECT_NEAR(pr.maxCoeff() - pr.minCoeff(), 6.0, 0.3);
}

TEST_F(MocapItems, TdfThreeDimensionalBlockIsReadWhenPresent) {
  const MarkerTracks face = MovingFace();
  WriteH5(face);
  const std::vector<capture::TdfCamera> cams = Cameras();
  WriteFileAtomically(dir_ / "face.tdf", TdfFileBytes({{2, 1, CalibrationBlock(cams)},
                                                       {4, 2, CentroidBlock(face, cams)},
                                                       {5, 4, TracksBlock(face, face.names)}}));
  const MocapTracks read = ReadMocapTracks(dir_ / "face.tdf", TracksFormat::kTdf, {});
  EXPECT_EQ(read.source, "TDF 3D tracks");
  EXPECT_EQ(read.tracks.names, face.names);
  const Manifest m = Load({{"h5", "face.h5"}, {"tdf", "face.tdf"}});
  EXPECT_LT(MaxDifference(Params(m, "h5").params, Params(m, "tdf").params), 2e-3);
}

TEST_F(MocapItems, TdfTwoDimensionalBlockIsTriangulatedAndNamedByTheTemplate) {
  const MarkerTracks face = MovingFace();
  WriteH5(face);
  const std::vector<capture::TdfCamera> cams = Cameras();
  WriteFileAtomically(dir_ / "face.tdf", TdfFileBytes({{2, 1, CalibrationBlock(cams)},
                                                       {4, 2, CentroidBlock(face, cams)}}));
  const Manifest m = Load({{"h5", "face.h5"}, {"tdf", "face.tdf"}});
  const MocapTracks read = ReadMocapTracks(dir_ / "face.tdf", TracksFormat::kTdf, m.markers);
  EXPECT_EQ(read.source, "TDF 2D centroids of 4 cameras, triangulated");
  ASSERT_EQ(read.tracks.names, face.names);
  ASSERT_EQ(read.tracks.num_frames(), face.num_frames());
  double worst_mm = 0.0;
  for (std::size_t f = 0; f < face.num_frames(); ++f) {
    for (std::size_t k = 0; k < face.num_markers(); ++k) {
      ASSERT_TRUE(read.tracks.Position(f, k).allFinite()) << face.names[k] << " frame " << f;
      worst_mm = std::max(worst_mm, (read.tracks.Position(f, k) - face.Position(f, k)).norm());
    }
  }
  EXPECT_LT(worst_mm, 0.2);  // 0.05 px of centroid noise at 1 m with a 1800 px focal length
  const ItemParams h5 = Params(m, "h5");
  const ItemParams tdf = Params(m, "tdf");
  EXPECT_EQ(tdf.source_format, "tdf");
  EXPECT_LT(MaxDifference(h5.params, tdf.params), 0.1);
}

TEST_F(MocapItems, UnlabelledCentroidsWithoutATemplateAreAnErrorNamingTheFile) {
  const MarkerTracks face = MovingFace();
  const std::vector<capture::TdfCamera> cams = Cameras();
  WriteFileAtomically(dir_ / "face.tdf", TdfFileBytes({{2, 1, CalibrationBlock(cams)},
                                                       {4, 2, CentroidBlock(face, cams)}}));
  try {
    ReadMocapTracks(dir_ / "face.tdf", TracksFormat::kTdf, MarkerSetup());
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir_ / "face.tdf").string()));
    EXPECT_THAT(e.what(), HasSubstr("markers.template must name the markers"));
  }
  WriteFileAtomically(dir_ / "centroids_only.tdf",
                      TdfFileBytes({{4, 2, CentroidBlock(face, cams)}}));
  EXPECT_THROW(ReadMocapTracks(dir_ / "centroids_only.tdf", TracksFormat::kTdf, MarkerSetup()),
               DataError);
}

TEST(MocapTracks, Gait9VendorTracksAreRead) {
  LABIAL_REQUIRE_SHARED_DATA("mocap/tdf/gait9.tdf");
  const fs::path file = testing::SharedDataDir() / "mocap/tdf/gait9.tdf";
  const MocapTracks read = ReadMocapTracks(file, TracksFormat::kTdf, MarkerSetup());
  const capture::TdfFile tdf = capture::ReadTdf(file);
  ASSERT_TRUE(tdf.tracks.has_value());
  EXPECT_EQ(read.tracks.names, tdf.tracks->names);
  EXPECT_EQ(read.tracks.num_frames(), 1686u);
  ASSERT_EQ(read.tracks.positions.size(), tdf.tracks->positions.size());
  long different = 0;
  for (Eigen::Index k = 0; k < read.tracks.positions.size(); ++k) {
    const double a = read.tracks.positions.data()[k], b = tdf.tracks->positions.data()[k];
    different += !(a == b || (std::isnan(a) && std::isnan(b)));
  }
  EXPECT_EQ(different, 0);
}

}  // namespace
}  // namespace labial
