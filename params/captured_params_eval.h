#ifndef LABIAL_PARAMS_CAPTURED_PARAMS_EVAL_H_
#define LABIAL_PARAMS_CAPTURED_PARAMS_EVAL_H_

// Scores the labial parameters computed from `labial capture`'s markers on a simulated corpus
// against the simulator's ground truth (truth/<id>.h5 params LA PR ST JA), for the simulated
// capture tests and bench/tracking/simulated_capture_bench (header-only, test and bench code; the
// markers themselves are scored a stage down, by tracking/simulated_capture_eval.h).
//   Params: LA PR ST JA from our head-frame markers with the manifest's marker map, RMSE (mm)
//           against the truth's params over the frames both have.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/io/manifest.h"
#include "core/io/track_file.h"
#include "core/tracks.h"
#include "params/labial_params.h"

namespace labial::testing {

struct CapturedParamsScore {
  double param_sq[kNumLabialParams] = {0, 0, 0, 0};
  long param_n[kNumLabialParams] = {0, 0, 0, 0};

  double ParamRmse(int p) const {
    return param_n[p] > 0 ? std::sqrt(param_sq[p] / static_cast<double>(param_n[p])) : NAN;
  }
};

// Adds item `id`: the parameters of our capture output `ours_file` (its head-frame markers, as
// the params stage computes them) against the corpus's truth file.
inline void ScoreCapturedParams(const Manifest& manifest, const std::string& id,
                                const std::filesystem::path& ours_file,
                                const std::filesystem::path& truth_file,
                                CapturedParamsScore* score) {
  const MarkerTracks head = TrackFileReader(ours_file).ReadMarkers(id);
  ParamOptions options;
  options.reference_positions = manifest.markers.template_markers;
  const ParamTracks ours_params =
      ComputeParams(head, DefinitionsFromManifest(manifest.markers), options);
  const ParamTracks truth_params = TrackFileReader(truth_file).ReadParams(id);
  const std::size_t pf = std::min(ours_params.num_frames(), truth_params.num_frames());
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!ours_params.available[p] || !truth_params.available[p]) continue;
    for (std::size_t f = 0; f < pf; ++f) {
      const double a = ours_params.values(f, p), b = truth_params.values(f, p);
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      score->param_sq[p] += (a - b) * (a - b);
      ++score->param_n[p];
    }
  }
}

}  // namespace labial::testing

#endif  // LABIAL_PARAMS_CAPTURED_PARAMS_EVAL_H_
