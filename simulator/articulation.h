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
// The Öhman speaker lists its consonant gestures (onset: k(t) starts rising; offset: k(t) is
// back at 0; weight: w_c) and its vowel-to-vowel transitions (onset to offset, weight 0); the
// gestural speaker its gestures (activation interval, weight: blending strength).
struct Gesture {
  int segment = -1;  // the constraining segment the gesture is for
  double onset_s = 0.0;
  double target_mm = 0.0;
  double stiffness_per_s = 0.0;
  double offset_s = 0.0;  // ohman, gestural: end of the gesture (ta: until the next onset)
  double weight = 1.0;    // ohman: w_c (0: a vowel transition); gestural: blending strength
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

// The speaker's articulation by its model (speaker.model): ta below, ohman (simulator/ohman.h) or
// gestural (simulator/gestural.h). Every model: LA never below closure_mm, ST falls by
// st_per_pr for every mm of protrusion, `seed` drives the token-to-token variability, segments
// must be contiguous and increasing (DataError otherwise).
//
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

namespace internal {

// Throws DataError unless the segments are non-empty, each of positive length, contiguous.
void CheckSegments(const std::vector<ArticulatorySegment>& segments);
// Output frames from the first segment's start to the last one's end.
Eigen::Index FrameCount(const std::vector<ArticulatorySegment>& segments, double rate_hz);
// Onset of the movement towards constraining segment k of a parameter whose previous
// constraining segment is j (-1: none), by the speaker's anticipation strategy.
double GestureOnset(const std::vector<ArticulatorySegment>& segments, int j, int k,
                    const Speaker& speaker);
// Exact step of x'' = -2 w x' - w^2 (x - target) over dt.
void DampedStep(double target, double w, double dt, double* x, double* v);
// The interdependencies every speaker shares: ST falls by st_per_pr per mm of PR above rest;
// the lip gap is clipped at contact (LA >= closure_mm).
void ApplyCouplingAndContact(const Speaker& speaker, ParamTracks* params);

}  // namespace internal

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_ARTICULATION_H_
