#ifndef LABIAL_CAPTURE_FUZZ_CHECK_H_
#define LABIAL_CAPTURE_FUZZ_CHECK_H_

// Invariants every mocap reader's result must satisfy, for the capture/ libFuzzer targets: a
// violated one aborts (a finding), like a crash or a sanitizer report.

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/tracks.h"

namespace labial::capture::fuzz {

inline void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
    std::abort();
  }
}

// One x, y, z column per named marker; a positive finite rate; values finite or NaN gaps.
inline void CheckTracks(const MarkerTracks& tracks) {
  Require(tracks.positions.cols() == static_cast<Eigen::Index>(3 * tracks.names.size()),
          "3 columns per marker");
  Require(std::isfinite(tracks.rate_hz) && tracks.rate_hz > 0, "positive finite rate");
  Require(std::isfinite(tracks.start_s), "finite start time");
  for (Eigen::Index i = 0; i < tracks.positions.size(); ++i) {
    const double v = tracks.positions.data()[i];
    Require(std::isfinite(v) || std::isnan(v), "positions finite or NaN (no infinity)");
  }
}

}  // namespace labial::capture::fuzz

#endif  // LABIAL_CAPTURE_FUZZ_CHECK_H_
