#ifndef LABIAL_SIMULATOR_OHMAN_H_
#define LABIAL_SIMULATOR_OHMAN_H_

#include <cstdint>
#include <vector>

#include "simulator/articulation.h"
#include "simulator/speaker.h"

namespace labial::sim {

// Öhman's numerical model of coarticulation (Öhman 1966, JASA 39; 1967, JASA 41), for the four
// labial parameters. Per parameter p the commanded value is
//
//   s_p(t) = v_p(t) + k_i(t) w_c,p (c_i,p - v_p(t))      (applied consonant by consonant)
//
// - v_p: the vowel-to-vowel movement. Vowels and pauses (at the rest posture) are its anchors;
//   between two anchors it moves along a raised cosine, through the consonants between them,
//   from the onset the speaker's strategy gives (internal::GestureOnset, after the last phone
//   that constrains p: look-ahead rounding starts as early as the intervening consonants allow)
//   to reach_fraction into the next anchor;
// - c_i, w_c: consonant i's targets (Speaker::Targets) and its coarticulation function:
//   ohman.coarticulation[p] for the parameters the consonant constrains, 0 for the others, so
//   that a consonant never moves a parameter it does not bind (/k/ binds none);
// - k_i(t): the consonant's time function, 0 until consonant_rise before the segment, rising
//   (raised cosine) to 1 at its onset, 1 through the segment, back to 0 consonant_fall after it.
//
// The articulators then follow s through a critically damped second-order system of natural
// frequency ohman.damping_per_s[p]; LA is clipped at lip contact (bilabials aim below it).
// Token variability: anchor and consonant targets, transition onsets, k(t) timing, damping.
Articulation ArticulateOhman(const std::vector<ArticulatorySegment>& segments,
                             const Speaker& speaker, const ArticulationOptions& options,
                             std::uint64_t seed);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_OHMAN_H_
