// End-to-end tests of `labial smooth`, `labial import ema` and `labial params`: the commands a
// user runs, on the shared real EMA recordings, the simulator's ground truth and CSV files, with
// scipy's make_smoothing_spline as the outside reference where it is installed.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "core/tracks.h"

namespace labial {
namespace {

std::string Labial() { return testing::LabialProgram().string(); }
std::string Q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// A CSV table: header names and rows of numbers (NaN for "nan" and empty fields).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<double> Column(std::size_t c) const {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(r.at(c));
    return v;
  }
};

Csv ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Csv csv;
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) csv.header.push_back(f);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) {
      row.push_back(f.empty() || f == "nan" ? std::nan("") : std::stod(f));
    }
    while (row.size() < csv.header.size()) row.push_back(std::nan(""));
    csv.rows.push_back(row);
  }
  return csv;
}

bool HaveScipy() {
  std::string out;
  return testing::RunCommand("/usr/bin/python3 -c 'import scipy.interpolate' 2>&1", &out) == 0;
}

// Noisy samples of a smooth signal at jittered times, 120 Hz; channel b has a gap (empty fields).
struct Signal {
  std::vector<double> t, a, b, clean;
};

Signal MakeSignal(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(0.0, 0.3);
  std::normal_distribution<double> noise(0.0, 0.4);
  Signal s;
  for (int i = 0; i < n; ++i) {
    const double t = (i + jitter(rng)) / 120.0;
    const double clean =
        8.0 * std::sin(2.0 * M_PI * 1.3 * t) + 3.0 * std::cos(2.0 * M_PI * 3.1 * t);
    s.t.push_back(t);
    s.clean.push_back(clean);
    s.a.push_back(clean + noise(rng));
    s.b.push_back(i >= n / 3 && i < n / 3 + 20 ? std::nan("") : 0.5 * clean + noise(rng));
  }
  return s;
}

void WriteSignalCsv(const Signal& s, const std::filesystem::path& path) {
  std::string text = "time_s,a,b\n";
  char buf[128];
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (std::isnan(s.b[i])) {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,\n", s.t[i], s.a[i]);
    } else {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", s.t[i], s.a[i], s.b[i]);
    }
    text += buf;
  }
  WriteFileAtomically(path, text);
}

double MaxAbsDiff(const std::vector<double>& x, const std::vector<double>& y) {
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i]) || std::isnan(y[i])) continue;
    d = std::max(d, std::abs(x[i] - y[i]));
  }
  return d;
}

double Range(const std::vector<double>& v) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v) {
    if (std::isnan(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return hi - lo;
}

TEST(SmoothCommand, GivenLamMatchesScipyOnEveryChannelAndKeepsTheHeader) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  const Signal s = MakeSignal(600, 7);
  WriteSignalCsv(s, dir / "in.csv");
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " smooth " + Q(dir / "in.csv") + " --out " +
                                    Q(dir / "out.csv") + " --lam 1e-5",
                                &out),
            0)
      << out;
  const Csv ours = ReadCsv(dir / "out.csv");
  ASSERT_EQ(ours.header, (std::vector<std::string>{"time_s", "a", "b"}));
  ASSERT_EQ(ours.rows.size(), s.t.size());
  // The gap in b is bridged by the spline (smoothing with gaps), so it has values there.
  for (const auto& r : ours.rows) ASSERT_TRUE(std::isfinite(r[2]));
  if (!HaveScipy()) GTEST_SKIP() << "/usr/bin/python3 with scipy absent: scipy comparison skipped";
  // scipy fits each channel on its own finite samples and evaluates at every time.
  const std::string py =
      "import numpy as np, sys\n"
      "from scipy.interpolate import make_smoothing_spline\n"
      "d = np.genfromtxt(sys.argv[1], delimiter=',', skip_header=1)\n"
      "cols = [d[:, 0]]\n"
      "for c in (1, 2):\n"
      "    ok = np.isfinite(d[:, c])\n"
      "    cols.append(make_smoothing_spline(d[ok, 0], d[ok, c], lam=1e-5)(d[:, 0]))\n"
      "np.savetxt(sys.argv[2], np.column_stack(cols), delimiter=',', header='time_s,a,b',\n"
      "           comments='', fmt='%.17g')\n";
  WriteFileAtomically(dir / "ref.py", py);
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + Q(dir / "ref.py") + " " + Q(dir / "in.csv") +
                                    " " + Q(dir / "ref.csv") + " 2>&1",
                                &out),
            0)
      << out;
  const Csv ref = ReadCsv(dir / "ref.csv");
  for (std::size_t c : {1u, 2u}) {
    const double rel = MaxAbsDiff(ours.Column(c), ref.Column(c)) / Range(ref.Column(c));
    std::printf("labial smooth vs scipy, lam 1e-5, channel %s: max difference %.3g of range\n",
                ours.header[c].c_str(), rel);
    EXPECT_LT(rel, 1e-6) << ours.header[c];
  }
}

TEST(SmoothCommand, GcvWithoutLamRemovesMostOfTheNoise) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  const Signal s = MakeSignal(1200, 11);
  WriteSignalCsv(s, dir / "in.csv");
  std::string out;
  ASSERT_EQ(testing::RunCommand(
                Labial() + " smooth " + Q(dir / "in.csv") + " --out " + Q(dir / "out.csv"), &out),
            0)
      << out;
  EXPECT_NE(out.find("GCV"), std::string::npos) << out;
  const Csv ours = ReadCsv(dir / "out.csv");
  ASSERT_EQ(ours.rows.size(), s.t.size());
  double noisy = 0.0, smoothed = 0.0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    noisy += std::pow(s.a[i] - s.clean[i], 2);
    smoothed += std::pow(ours.rows[i][1] - s.clean[i], 2);
  }
  // The noise is 0.4 RMS; the GCV curve must be well over twice as close to the clean signal.
  const double ratio = std::sqrt(smoothed / noisy);
  std::printf("labial smooth, GCV: error against the clean signal %.3g of the noise\n", ratio);
  EXPECT_LT(ratio, 0.4);
}

TEST(SmoothCommand, TimesThatGoBackNameTheFileAndLine) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  WriteFileAtomically(dir / "bad.csv", "t,x\n0,1\n0.1,2\n0.05,3\n0.2,4\n");
  std::string out;
  EXPECT_EQ(testing::RunCommand(
                Labial() + " smooth " + Q(dir / "bad.csv") + " --out " + Q(dir / "out.csv"), &out),
            1)
      << out;
  EXPECT_NE(out.find("bad.csv"), std::string::npos) << out;
  EXPECT_NE(out.find("line 4"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
}

// LA (column 1) minimum within [t0, t1].
double MinLa(const Csv& csv, double t0, double t1) {
  double m = INFINITY;
  for (const auto& r : csv.rows) {
    if (r[0] >= t0 && r[0] <= t1 && std::isfinite(r[1])) m = std::min(m, r[1]);
  }
  return m;
}

TEST(ImportEmaCommand, HaskinsGivesTracksPhonesAndAPlotWithClosedLipsAtBilabials) {
  LABIAL_REQUIRE_PROGRAM();
  LABIAL_REQUIRE_SHARED_DATA("ema/haskins_F01_B01_S01_R01_N.mat");
  const std::filesystem::path mat = testing::SharedDataDir() / "ema/haskins_F01_B01_S01_R01_N.mat";
  testing::TempDir dir;
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " import ema " + Q(mat) + " --out " + Q(dir / "f01.h5") +
                                    " --phones " + Q(dir / "f01.TextGrid"),
                                &out),
            0)
      << out;
  const TrackFileReader tracks(dir / "f01.h5");
  ASSERT_EQ(tracks.ItemIds(), (std::vector<std::string>{"F01_B01_S01_R01_N"}));
  EXPECT_TRUE(tracks.HasMarkers("F01_B01_S01_R01_N"));
  ASSERT_TRUE(tracks.HasParams("F01_B01_S01_R01_N"));
  const ParamTracks p = tracks.ReadParams("F01_B01_S01_R01_N");
  EXPECT_EQ(p.rate_hz, 100.0);
  EXPECT_EQ(p.num_frames(), 262u);
  for (bool a : p.available) EXPECT_TRUE(a);  // UL, LL, ML, JAW give all four
  const Annotation phones = ParseTextGrid(ReadFile(dir / "f01.TextGrid"), dir / "f01.TextGrid");
  ASSERT_NE(phones.FirstIntervalTier(), nullptr);
  // The 29 phones of the recording; a TextGrid tier also covers the pauses between them.
  int labelled = 0;
  for (const Interval& i : phones.FirstIntervalTier()->intervals) labelled += !i.is_pause();
  EXPECT_EQ(labelled, 29);

  // The CSV and the plot from the recording itself, with the phones drawn.
  ASSERT_EQ(testing::RunCommand(Labial() + " params " + Q(mat) + " --out " + Q(dir / "f01.csv") +
                                    " --plot " + Q(dir / "f01.png"),
                                &out),
            0)
      << out;
  const Csv csv = ReadCsv(dir / "f01.csv");
  ASSERT_EQ(csv.header, (std::vector<std::string>{"time_s", "LA", "PR", "ST", "JA"}));
  ASSERT_EQ(csv.rows.size(), 262u);
  // Every bilabial (B of birch, M of smooth, P of planks) below both neighbouring vowels.
  const auto& ph = phones.FirstIntervalTier()->intervals;
  auto is_vowel = [](const std::string& l) {
    return !l.empty() && std::string("AEIOU").find(l[0]) != std::string::npos;
  };
  int checked = 0;
  for (std::size_t i = 1; i + 1 < ph.size(); ++i) {
    if (ph[i].label != "B" && ph[i].label != "M" && ph[i].label != "P") continue;
    std::size_t v1 = i, v2 = i;
    while (v1 > 0 && !is_vowel(ph[--v1].label)) {
    }
    while (v2 + 1 < ph.size() && !is_vowel(ph[++v2].label)) {
    }
    const double c = MinLa(csv, ph[i].start_s, ph[i].end_s);
    EXPECT_LT(c, MinLa(csv, ph[v1].start_s, ph[v1].end_s)) << ph[i].label << " " << ph[i].start_s;
    EXPECT_LT(c, MinLa(csv, ph[v2].start_s, ph[v2].end_s)) << ph[i].label << " " << ph[i].start_s;
    ++checked;
  }
  EXPECT_EQ(checked, 3);
  const cv::Mat png = cv::imread((dir / "f01.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_GE(png.cols, 800);
  EXPECT_GE(png.rows, 600);
}

TEST(ParamsCommand, EmuBundleHasStUnavailableAndTheDropoutAsAGap) {
  LABIAL_REQUIRE_PROGRAM();
  LABIAL_REQUIRE_SHARED_DATA("ema/emu_dfgspp_mo1_prosody_0020_bndl.json");
  const std::filesystem::path json =
      testing::SharedDataDir() / "ema/emu_dfgspp_mo1_prosody_0020_bndl.json";
  testing::TempDir dir;
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " params " + Q(json) + " --out " + Q(dir / "emu.csv") +
                                    " --plot " + Q(dir / "emu.png"),
                                &out),
            0)
      << out;
  EXPECT_NE(out.find("ST: unavailable"), std::string::npos) << out;
  const Csv csv = ReadCsv(dir / "emu.csv");
  ASSERT_EQ(csv.rows.size(), 800u);
  for (std::size_t f = 0; f < 800; ++f) {
    EXPECT_TRUE(std::isnan(csv.rows[f][3])) << "ST at frame " << f;  // never zeros
    for (std::size_t c : {1u, 2u, 4u}) {
      // Frames 760..799 are all-zero sensor records: a gap, nothing to bridge it to.
      EXPECT_EQ(std::isnan(csv.rows[f][c]), f >= 760) << csv.header[c] << " frame " << f;
    }
  }
  EXPECT_FALSE(cv::imread((dir / "emu.png").string()).empty());
}

TEST(ParamsCommand, SimulatorMarkersGiveItsOwnParametersForEveryItem) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  std::string out;
  ASSERT_EQ(testing::RunCommand(Labial() + " simulate --preset tiny --seed 5 --no-render --out " +
                                    Q(dir / "corpus"),
                                &out),
            0)
      << out;
  ASSERT_EQ(testing::RunCommand(Labial() + " params " + Q(dir / "corpus/truth/s001.h5") +
                                    " --manifest " + Q(dir / "corpus/manifest.yaml") +
                                    " --no-smooth --out " + Q(dir / "params.h5"),
                                &out),
            0)
      << out;
  // The simulator stores its own four parameters next to the markers it moved with them.
  const TrackFileReader truth(dir / "corpus/truth/s001.h5");
  const TrackFileReader ours(dir / "params.h5");
  ASSERT_TRUE(ours.HasParams("s001"));
  ASSERT_TRUE(truth.HasParams("s001"));
  const ParamTracks a = ours.ReadParams("s001");
  const ParamTracks b = truth.ReadParams("s001");
  ASSERT_EQ(a.num_frames(), b.num_frames());
  for (int c = 0; c < kNumLabialParams; ++c) {
    const Eigen::ArrayXd d = (a.values.col(c) - b.values.col(c)).array();
    const double rms = std::sqrt(d.square().mean());
    std::printf("simulator s001 %s: RMS %.3g mm\n", LabialParamName(static_cast<LabialParam>(c)),
                rms);
    EXPECT_LT(rms, 0.1) << LabialParamName(static_cast<LabialParam>(c));
  }
}

}  // namespace
}  // namespace labial
