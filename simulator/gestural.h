#ifndef LABIAL_SIMULATOR_GESTURAL_H_
#define LABIAL_SIMULATOR_GESTURAL_H_

#include <cstdint>
#include <vector>

#include "simulator/articulation.h"
#include "simulator/speaker.h"

namespace labial::sim {

// A gestural-score speaker in the manner of task dynamics (Saltzman & Munhall 1989; Browman &
// Goldstein 1992).
//
// Score: each phone contributes one gesture per tract variable it constrains (lip gap LA -
// closure, protrusion PR, stretching ST, jaw JA; Speaker::Targets), active over an interval:
// vowel gestures from the onset the speaker's strategy gives (internal::GestureOnset) to
// `release` after their segment, consonant gestures from `consonant_lead` before it; activation
// rises and falls linearly over `activation_ramp`, so neighbouring gestures overlap
// (coproduction). Silences contribute none.
//
// Dynamics: on a tract variable, the active gestures' targets and stiffnesses are blended, each
// weighted by its activation and its blending strength (consonants stronger than vowels); the
// variable then behaves as a critically damped mass-spring system towards the blended target.
// The model articulators are the jaw j, the lower lip on the jaw l, the upper lip u, and
// protrusion and stretching: lip gap = jaw_lip_ratio j + l + u, JA = j (a coordinative
// structure). Tract-variable accelerations are distributed over the articulators by weighted
// least squares (the jaw heavier), each task weighing by its activation, and a neutral
// attractor pulls the articulators towards rest in the free directions (no active gesture: a
// lower jaw opens the lips). Bilabial gestures aim at a virtual gap below contact; lip contact
// (a stiff, critically damped tissue force on the lips) stops them, and the visible LA stays at
// the speaker's closure value. Token variability: targets, activation onsets, stiffness.
Articulation ArticulateGestural(const std::vector<ArticulatorySegment>& segments,
                                const Speaker& speaker, const ArticulationOptions& options,
                                std::uint64_t seed);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_GESTURAL_H_
