#include "core/io/track_file.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/hdf5.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

MarkerTracks MakeMarkers(int frames) {
  MarkerTracks tracks;
  tracks.rate_hz = 120.0;
  tracks.start_s = 0.25;
  tracks.frame = MarkerFrame::kHead;
  tracks.names = {"UL", "LL", "LC", "RC"};
  tracks.positions.resize(frames, 12);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < 12; ++c)
      tracks.positions(f, c) = 100.0 * (c / 3) + 10.0 * (c % 3) + f * 0.01;
  }
  tracks.positions(3, 4) = kGap;  // marker LL, y, frame 3
  return tracks;
}

ParamTracks MakeParams(int frames) {
  ParamTracks params;
  params.rate_hz = 120.0;
  params.start_s = 0.25;
  params.values.resize(frames, 4);
  for (int f = 0; f < frames; ++f) {
    params.values.row(f) << 10.0 + std::sin(f * 0.1), 2.0 + f * 0.001, 1.0, 20.0 - f * 0.002;
  }
  params.available[static_cast<int>(LabialParam::kST)] = false;
  return params;
}

void WriteSample(const std::filesystem::path& path) {
  TrackFileWriter out(path);
  out.AddMarkers("vcv_apa", MakeMarkers(300));
  out.AddParams("vcv_apa", MakeParams(300));
  out.AddParams("sent_01", MakeParams(9000));  // a long track: chunked + compressed
  ExtraTrack residuals;
  residuals.rate_hz = 120.0;
  residuals.unit = "px";
  residuals.columns = {"left", "right"};
  residuals.values = Eigen::MatrixXd::Constant(300, 2, 0.5);
  out.AddExtra("vcv_apa", "residuals", residuals);
  out.SetRootAttribute("speaker", "spk01");
  out.Commit();
}

TEST(TrackFile, RoundTripsMarkersParamsAndExtras) {
  testing::TempDir dir;
  WriteSample(dir / "tracks.h5");
  TrackFileReader in(dir / "tracks.h5");
  EXPECT_EQ(in.format_version(), kTrackFileFormatVersion);
  EXPECT_EQ(in.ItemIds(), (std::vector<std::string>{"sent_01", "vcv_apa"}));
  EXPECT_TRUE(in.HasMarkers("vcv_apa"));
  EXPECT_FALSE(in.HasMarkers("sent_01"));
  EXPECT_TRUE(in.HasParams("sent_01"));
  EXPECT_FALSE(in.HasItem("nope"));
  EXPECT_EQ(in.RootAttribute("speaker"), "spk01");

  const MarkerTracks expected = MakeMarkers(300);
  const MarkerTracks markers = in.ReadMarkers("vcv_apa");
  EXPECT_EQ(markers.names, expected.names);
  EXPECT_EQ(markers.rate_hz, 120.0);
  EXPECT_EQ(markers.start_s, 0.25);
  EXPECT_EQ(markers.frame, MarkerFrame::kHead);
  ASSERT_EQ(markers.positions.rows(), 300);
  ASSERT_EQ(markers.positions.cols(), 12);
  EXPECT_TRUE(std::isnan(markers.positions(3, 4)));
  for (int f = 0; f < 300; ++f) {
    for (int c = 0; c < 12; ++c) {
      if (f == 3 && c == 4) continue;
      ASSERT_EQ(markers.positions(f, c), expected.positions(f, c));
    }
  }

  const ParamTracks params = in.ReadParams("vcv_apa");
  const ParamTracks expected_params = MakeParams(300);
  EXPECT_FALSE(params.available[static_cast<int>(LabialParam::kST)]);
  EXPECT_TRUE(params.available[static_cast<int>(LabialParam::kLA)]);
  EXPECT_TRUE(params.values.col(2).array().isNaN().all());  // unavailable: NaN, never zeros
  EXPECT_EQ(params.values.col(0), expected_params.values.col(0));
  EXPECT_EQ(params.values.col(3), expected_params.values.col(3));
  EXPECT_EQ(in.ReadParams("sent_01").num_frames(), 9000u);

  EXPECT_EQ(in.ExtraNames("vcv_apa"), (std::vector<std::string>{"residuals"}));
  const ExtraTrack residuals = in.ReadExtra("vcv_apa", "residuals");
  EXPECT_EQ(residuals.unit, "px");
  EXPECT_EQ(residuals.columns, (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(residuals.values.rows(), 300);
}

TEST(TrackFile, SameContentGivesIdenticalBytes) {
  testing::TempDir dir;
  WriteSample(dir / "a.h5");
  WriteSample(dir / "b.h5");
  EXPECT_EQ(ReadFile(dir / "a.h5"), ReadFile(dir / "b.h5"));
}

TEST(TrackFile, WriterRejectsBadInputNamingTheItem) {
  testing::TempDir dir;
  TrackFileWriter out(dir / "t.h5");
  MarkerTracks bad = MakeMarkers(10);
  bad.names.pop_back();
  try {
    out.AddMarkers("apa", bad);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.place(), "item apa");
    EXPECT_NE(e.message().find("3 names but 12 columns"), std::string::npos);
  }
  MarkerTracks duplicate = MakeMarkers(10);
  duplicate.names[1] = "UL";
  EXPECT_THROW(out.AddMarkers("apa", duplicate), DataError);
  EXPECT_THROW(out.AddParams("a/b", MakeParams(5)), DataError);
  out.AddParams("apa", MakeParams(5));
  EXPECT_THROW(out.AddParams("apa", MakeParams(5)), DataError);
  ParamTracks no_rate = MakeParams(5);
  no_rate.rate_hz = 0.0;
  EXPECT_THROW(out.AddParams("other", no_rate), DataError);
  EXPECT_THROW(out.AddExtra("apa", "params", ExtraTrack()), DataError);
}

TEST(TrackFile, ReaderRejectsFilesThatAreNotTrackFiles) {
  testing::TempDir dir;
  {
    hdf5::FileWriter out(dir / "other.h5");
    out.root().WriteVector("x", std::vector<double>{1.0});
    out.Commit();
  }
  try {
    TrackFileReader in(dir / "other.h5");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("not a labial track file"), std::string::npos);
  }
  {
    hdf5::FileWriter out(dir / "future.h5");
    out.root().SetAttribute("format_version", 99);
    out.root().CreateGroup("items");
    out.Commit();
  }
  EXPECT_THROW(TrackFileReader(dir / "future.h5"), DataError);
  WriteSample(dir / "ok.h5");
  TrackFileReader in(dir / "ok.h5");
  try {
    in.ReadMarkers("sent_01");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "ok.h5").string() + ": item sent_01: has no marker tracks ('markers')");
  }
}

// h5py (Debian's python3-h5py under /usr/bin/python3) reads the file as it is: shapes, dtypes,
// attributes and values.
TEST(TrackFile, H5pyReadsShapesAttributesAndValues) {
  std::string out;
  if (testing::RunCommand("/usr/bin/python3 -c 'import h5py, numpy' 2>&1", &out) != 0) {
    GTEST_SKIP() << "h5py is not installed for /usr/bin/python3";
  }
  testing::TempDir dir;
  WriteSample(dir / "tracks.h5");
  const std::string script = R"PY(
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
assert f.attrs["labial_format"] == "tracks", f.attrs["labial_format"]
assert int(f.attrs["format_version"]) == 1
assert f.attrs["speaker"] == "spk01"
assert sorted(f["items"].keys()) == ["sent_01", "vcv_apa"]
m = f["items/vcv_apa/markers"]
assert m.shape == (300, 4, 3) and m.dtype == np.float64, (m.shape, m.dtype)
assert m.attrs["unit"] == "mm" and m.attrs["frame"] == "head"
assert float(m.attrs["rate_hz"]) == 120.0 and float(m.attrs["start_s"]) == 0.25
names = [s for s in f["items/vcv_apa/marker_names"].asstr()[...]]
assert names == ["UL", "LL", "LC", "RC"], names
assert np.isnan(m[3, 1, 1])
assert abs(m[10, 2, 1] - (200.0 + 10.0 + 0.1)) < 1e-12, m[10, 2, 1]
p = f["items/vcv_apa/params"]
assert p.shape == (300, 4)
assert list(p.attrs["names"]) == ["LA", "PR", "ST", "JA"], list(p.attrs["names"])
assert list(p.attrs["available"]) == [1, 1, 0, 1]
assert p.attrs["unit"] == "mm"
assert np.isnan(p[:, 2]).all()
assert abs(p[5, 0] - (10.0 + np.sin(0.5))) < 1e-12
s = f["items/sent_01/params"]
assert s.shape == (9000, 4) and s.compression == "gzip" and s.chunks is not None, (s.chunks, s.compression)
r = f["items/vcv_apa/residuals"]
assert r.attrs["unit"] == "px" and list(r.attrs["columns"]) == ["left", "right"]
print("h5py-ok", m.shape, p.shape, s.chunks)
)PY";
  WriteFileAtomically(dir / "check.py", script);
  const int rc = testing::RunCommand("/usr/bin/python3 '" + (dir / "check.py").string() + "' '" +
                                         (dir / "tracks.h5").string() + "' 2>&1",
                                     &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("h5py-ok"), std::string::npos) << out;
}

}  // namespace
}  // namespace labial
