// Smoothing spline + GCV benchmark: labial's O(n) Reinsch solver against
// scipy.interpolate.make_smoothing_spline (Debian python3-scipy, run through /usr/bin/python3 in
// the same run on the same data) at n = 1e3 .. 1e6. Prints the time per n, the ratio, the growth
// per decade, and how far the two results are apart (chosen lam, curve difference). Times are
// process CPU seconds (the fair measure on a shared machine), with wall-clock seconds beside.
//
//   spline_bench [--scipy-max-n N] [--python /usr/bin/python3] [--repeats R]
//
// scipy 1.10's GCV evaluates its criterion with Python loops (about 30 s at n = 1e5 on a small
// machine), so by default it is skipped above n = 1e5 (it would take several minutes at 1e6);
// --scipy-max-n 1000000 runs it anyway.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "bench/bench_clock.h"
#include "core/numerics/smoothing_spline.h"

namespace {

using labial::bench::CpuSeconds;

using Clock = std::chrono::steady_clock;

struct Data {
  Eigen::VectorXd x, y;
};

// Jittered abscissae with unit spacing 1/3, a smooth signal and seeded noise: the scale scipy's
// GCV search (lam in (0, n)) handles, so both look for the same minimum.
Data Make(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(0.0, 0.2);
  std::normal_distribution<double> noise(0.0, 0.3);
  Data d;
  d.x.resize(n);
  d.y.resize(n);
  for (int i = 0; i < n; ++i) {
    d.x[i] = (i + jitter(rng)) / 3.0;
    const double u = d.x[i] / 5.0;
    d.y[i] = std::sin(u) + 0.5 * std::cos(2.3 * u) + noise(rng);
  }
  return d;
}

void WriteDoubles(const std::filesystem::path& p, const Eigen::VectorXd& v) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(v.data()),
          static_cast<std::streamsize>(v.size() * sizeof(double)));
}

const char* kScipyScript = R"(import sys, time, numpy as np
from scipy.interpolate import _bsplines, make_smoothing_spline
x = np.fromfile(sys.argv[1]); y = np.fromfile(sys.argv[2]); g = np.fromfile(sys.argv[3])
found = {}
orig = _bsplines.minimize_scalar
def spy(*a, **k):
    r = orig(*a, **k); found['lam'] = r.x; return r
_bsplines.minimize_scalar = spy
t = time.perf_counter(); c = time.process_time()
s = make_smoothing_spline(x, y)
dc = time.process_time() - c; dt = time.perf_counter() - t
s(g).astype(np.float64).tofile(sys.argv[4])
print(repr(dc), repr(dt), repr(found['lam']))
)";

}  // namespace

int main(int argc, char** argv) {
  long scipy_max_n = 100000;
  std::string python = "/usr/bin/python3";
  int repeats = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scipy-max-n" && i + 1 < argc) {
      scipy_max_n = std::atol(argv[++i]);
    } else if (a == "--python" && i + 1 < argc) {
      python = argv[++i];
    } else if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: %s [--scipy-max-n N] [--python PATH] [--repeats R]\n", argv[0]);
      return 2;
    }
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("labial_spline_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "run.py") << kScipyScript; }
  const bool have_scipy =
      std::system((python + " -c 'import scipy.interpolate' >/dev/null 2>&1").c_str()) == 0;
  if (!have_scipy) std::printf("scipy not found with %s: labial timings only\n", python.c_str());

  std::printf(
      "smoothing spline + GCV (cubic), labial vs scipy.interpolate.make_smoothing_spline\n");
  std::printf("%9s %10s %10s %10s %10s %8s %10s %10s %11s %11s %10s %6s\n", "n", "labial_cpu",
              "labial_wall", "scipy_cpu", "scipy_wall", "ratio", "growth_lab", "growth_sci",
              "lam_labial", "lam_scipy", "diff/range", "evals");
  double prev_ours = 0.0, prev_scipy = 0.0;
  double ours_1e5 = std::nan(""), scipy_1e5 = std::nan("");
  for (int n : {1000, 10000, 100000, 1000000}) {
    const Data d = Make(n, 17u + static_cast<unsigned>(n));
    // Best of `repeats` (one run at 1e6).
    double ours = INFINITY, ours_wall = INFINITY;
    labial::SmoothingSplineSummary summary;
    labial::SmoothingSpline spline;
    for (int r = 0; r < (n >= 1000000 ? 1 : repeats); ++r) {
      const auto t0 = Clock::now();
      const double c0 = CpuSeconds();
      spline = labial::SmoothingSpline::Fit(d.x, d.y, Eigen::VectorXd(),
                                            labial::SmoothingSplineOptions(), &summary);
      ours = std::min(ours, CpuSeconds() - c0);
      ours_wall = std::min(ours_wall, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const Eigen::VectorXd grid = Eigen::VectorXd::LinSpaced(2001, d.x[0], d.x[n - 1]);
    double scipy_s = NAN, scipy_wall = NAN, scipy_lam = NAN, diff = NAN;
    if (have_scipy && n <= scipy_max_n) {
      WriteDoubles(dir / "x.bin", d.x);
      WriteDoubles(dir / "y.bin", d.y);
      WriteDoubles(dir / "g.bin", grid);
      const std::string cmd = python + " " + (dir / "run.py").string() + " " +
                              (dir / "x.bin").string() + " " + (dir / "y.bin").string() + " " +
                              (dir / "g.bin").string() + " " + (dir / "s.bin").string();
      FILE* pipe = ::popen(cmd.c_str(), "r");
      if (pipe && std::fscanf(pipe, "%lf %lf %lf", &scipy_s, &scipy_wall, &scipy_lam) == 3) {
        std::ifstream f(dir / "s.bin", std::ios::binary);
        Eigen::VectorXd ref(grid.size());
        f.read(reinterpret_cast<char*>(ref.data()),
               static_cast<std::streamsize>(ref.size() * sizeof(double)));
        const Eigen::VectorXd mine = spline.Evaluate(grid);
        diff = (mine - ref).cwiseAbs().maxCoeff() / (ref.maxCoeff() - ref.minCoeff());
      }
      if (pipe) ::pclose(pipe);
    }
    char scipy_col[32], scipy_wall_col[32], ratio_col[32], gs[32], gl[32], ls[32], dc[32];
    std::snprintf(scipy_col, sizeof scipy_col, std::isnan(scipy_s) ? "skipped" : "%.4f", scipy_s);
    std::snprintf(scipy_wall_col, sizeof scipy_wall_col, std::isnan(scipy_wall) ? "-" : "%.4f",
                  scipy_wall);
    std::snprintf(ratio_col, sizeof ratio_col, std::isnan(scipy_s) ? "-" : "%.0fx", scipy_s / ours);
    std::snprintf(gl, sizeof gl, prev_ours > 0 ? "%.1fx" : "-", ours / prev_ours);
    std::snprintf(gs, sizeof gs, (prev_scipy > 0 && !std::isnan(scipy_s)) ? "%.1fx" : "-",
                  scipy_s / prev_scipy);
    std::snprintf(ls, sizeof ls, std::isnan(scipy_lam) ? "-" : "%.6g", scipy_lam);
    std::snprintf(dc, sizeof dc, std::isnan(diff) ? "-" : "%.1e", diff);
    std::printf("%9d %10.4f %10.4f %10s %10s %8s %10s %10s %11.6g %11s %10s %6d\n", n, ours,
                ours_wall, scipy_col, scipy_wall_col, ratio_col, gl, gs, summary.lam, ls, dc,
                summary.gcv_evaluations);
    std::fflush(stdout);
    if (n == 100000) {
      ours_1e5 = ours;
      scipy_1e5 = scipy_s;
    }
    prev_ours = ours;
    prev_scipy = std::isnan(scipy_s) ? 0.0 : scipy_s;
  }
  // The line scripts/bench.sh gathers: name | labial | baseline | ratio | goal | status.
  if (!std::isnan(scipy_1e5)) {
    const double ratio = scipy_1e5 / ours_1e5;
    std::printf(
        "RESULT|smoothing spline + GCV, n = 1e5 (CPU s)|%.3f s|scipy %.2f s|%.0fx|>= 100x|%s\n",
        ours_1e5, scipy_1e5, ratio, ratio >= 100.0 ? "met" : "MISSED");
  }
  if (scipy_max_n < 1000000) {
    std::printf(
        "scipy skipped above n = %ld (its Python-loop GCV would take several minutes at "
        "1e6; --scipy-max-n 1000000 runs it)\n",
        scipy_max_n);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
