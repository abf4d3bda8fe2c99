#ifndef LABIAL_TRAINING_SIGMOID_FIT_H_
#define LABIAL_TRAINING_SIGMOID_FIT_H_

// Fitting the paper's Eq. 1, Sig(t) = Vi + (Vf - Vi) / (1 + exp(-c (t - t0))), to the samples of
// one relevant transition, with Ceres (private to this library), and merging several fits of one
// key.

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "training/reference_set.h"

namespace labial {

enum class RobustLoss { kNone, kHuber, kCauchy, kSoftL1 };
// "none", "huber", "cauchy", "soft_l1".
const char* RobustLossName(RobustLoss loss);
bool ParseRobustLoss(const std::string& name, RobustLoss* loss);

struct SigmoidFitOptions {
  // Bounds of the rate c, 1/s. The lower bound keeps c > 0; 1000 /s is a 10-90 % rise in 4.4 ms,
  // faster than any articulator at 120 Hz sampling.
  double min_c_per_s = 2.0;
  double max_c_per_s = 1000.0;
  // Robust loss on the residuals and its scale in % of the parameter's range.
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_percent = 3.0;
  int max_iterations = 100;
  // A fit is rejected (kept out of the set, reason logged) when:
  double max_rms_percent = 10.0;  // RMS residual above this % of range
  std::size_t min_samples = 4;    // fewer finite samples in the window
  double max_gap_fraction = 0.5;  // more than this fraction of the window's samples are NaN
  // A transition whose amplitude |Vf - Vi| is under this % of range is "flat": Vi and Vf are fitted
  // with c held at flat_c_per_s and t0 at the window's middle, since the data cannot determine
  // them.
  double flat_amplitude_percent = 3.0;
  double flat_c_per_s = 50.0;
  // A non-flat fit whose t0 ends within this fraction of the window's length of either bound has
  // not found its movement inside the transition window: the window holds the tail of a movement
  // centred outside it (a vowel still being approached at its centre) or a drift, whose data
  // cannot determine c and t0 either. With edge_fits_as_flat (the default) such a transition is
  // fitted flat instead (SigmoidFit::at_edge), so that its levels, which the synthesis's junctions
  // and vowel completions need in its very context, are kept, and its timing is left to the key's
  // other fits (MergeFits); the RMS bound applies to the flat fit. false: it is rejected, as
  // labial did before. On the simulator's Öhman look-ahead speaker (seed 1) it rejected 296 of
  // PR's 2162 transitions, 84 of them among the 256 V C V of the logatoms, whose keys the
  // four-anchor vowel completions need: 61 of PR's transitions in the test sentences fell back to
  // phoneme means, 16 now.
  double t0_edge_fraction = 0.01;
  bool edge_fits_as_flat = true;
  // With a floor (TransitionSamples::floor_mm), how far below it the fitted virtual levels Vi and
  // Vf may lie, % of range (>= 0): the samples at contact say only that the movement aims at or
  // beyond it, so the depth is bounded.
  double max_virtual_percent = 25.0;

  bool Check() const;
};

// Samples of one transition: times (s) and values (mm), NaN for gaps; and its window.
struct TransitionSamples {
  std::vector<double> t;
  std::vector<double> v;
  double window_begin_s = 0.0;  // t0 is bounded to [window_begin_s, window_end_s]
  double window_end_s = 0.0;
  // A physical limit the measured values cannot pass (LA at lip contact: the speaker's closure),
  // mm; -infinity for none. The samples are then of max(sigmoid, floor): the fitted sigmoid is the
  // virtual movement, which may aim beyond contact, and its fit error is that of the stopped one.
  double floor_mm = -std::numeric_limits<double>::infinity();
};

struct SigmoidFit {
  bool accepted = false;
  std::string reason;  // why rejected, empty when accepted
  bool flat = false;   // fitted as flat (see SigmoidFitOptions::flat_amplitude_percent)
  // Fitted flat because the free fit's t0 fell at the window's edge (flat is true too; see
  // SigmoidFitOptions::edge_fits_as_flat).
  bool at_edge = false;
  Sigmoid sigmoid;  // absolute t0, c in 1/s
  double rms_mm = 0.0;
  double rms_percent = 0.0;
  std::size_t num_samples = 0;  // finite samples used
  int iterations = 0;
};

// Fits one transition. `range_mm` (> 0) is the parameter's range, for % figures and thresholds.
// Never throws on data: a fit that cannot be made comes back rejected with its reason.
SigmoidFit FitSigmoid(const TransitionSamples& samples, double range_mm,
                      const SigmoidFitOptions& options);

// One accepted fit of a key, with the timing of its recording, for merging.
struct KeyedFit {
  std::string item_id;
  SigmoidFit fit;
  double end_of_first_s = 0.0;   // A: end of the key's first phoneme
  double onset_of_last_s = 0.0;  // B: onset of the key's last phoneme
  double first_duration_s = 0.0;
  double last_duration_s = 0.0;
};

// Merges the accepted fits of one key into one reference: means and sample SDs of Vi, Vf, c and the
// relative t0 (training/REFSET.md). Flat fits contribute to Vi and Vf, and to c and t0 only when
// every fit is flat. `fits` must be non-empty.
ReferenceSigmoid MergeFits(const ReferenceKey& key, const std::vector<KeyedFit>& fits);

}  // namespace labial

#endif  // LABIAL_TRAINING_SIGMOID_FIT_H_
