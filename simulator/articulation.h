#ifndef LABIAL_SIMULATOR_ARTICULATION_H_
#define LABIAL_SIMULATOR_ARTICULATION_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/tracks.h"
#include "simulator/speaker.h"

namespace labial::sim {

// One timed phone of the utterance to articulate.
struct ArticulatorySegment {
  std::string symbol;  // for diagnostics only: the model reads `phone`
  double start_s = 0.0;
  double end_s = 0.0;
  PhoneClass phone;
};

// One gesture of one parameter: from `onset_s` the parameter is driven towards `target_mm` by a
// critically damped second-order system of natural frequency `stiffness_per_s`, until the next
// gesture's onset.
struct Gesture {
  int segment = -1;  // the constraining segment the gesture is for
  double onset_s = 0.0;
  double target_mm = 0.0;
  double stiffness_per_s = 0.0;
};

struct ArticulationOptions {
  double rate_hz = 120.0;   // output rate
  int substeps = 10;        // integration steps per output sample (exact solution per step)
  bool variability = true;  // token-to-token jitter of targets, onsets and stiffness
  bool Check() const;
};

struct Articulation {
  ParamTracks params;  // LA, PR, ST, JA in mm, frame 0 at segments.front().start_s
  std::array<std::vector<Gesture>, kNumLabialParams> gestures;
};

// The target-approximation model (task-dynamics style, deliberately not the paper's sigmoids):
// each phone that constrains a parameter contributes a gesture; phones neutral for a parameter
// contribute none, so the parameter moves from one constraining phone to the next across them.
// Gesture onsets follow the speaker's anticipation strategy; the state (position, velocity) is
// carried across gestures, so carry-over coarticulation is inertial. LA is the lip gap above
// closure_mm, clipped at contact: bilabial virtual targets below contact make closure exact.
// ST falls by st_per_pr for every mm of protrusion. `seed` drives the token-to-token variability.
// Segments must be contiguous and increasing (checked: DataError otherwise).
Articulation Articulate(const std::vector<ArticulatorySegment>& segments, const Speaker& speaker,
                        const ArticulationOptions& options, std::uint64_t seed);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_ARTICULATION_H_
