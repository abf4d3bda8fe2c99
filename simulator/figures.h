#ifndef LABIAL_SIMULATOR_FIGURES_H_
#define LABIAL_SIMULATOR_FIGURES_H_

#include <filesystem>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "simulator/corpus.h"
#include "simulator/speaker.h"

namespace labial::sim {

// Ground-truth plot of one item: LA, PR, ST, JA with the phone segmentation, the speaker's
// closure value on the LA panel and the rounded-vowel PR targets on the PR panel. PNG, atomic.
void WriteTruthFigure(const std::filesystem::path& png, const std::string& title,
                      const ParamTracks& params, const std::vector<TimedPhone>& phones,
                      const Speaker& speaker);

// The protrusion rise towards the last vowel of a V C..C V item: the time (s) at which PR first
// exceeds 10 % of the way from its minimum around the first vowel to its maximum in the last
// vowel, relative to the acoustic onset of the last vowel (negative: before it). NaN when the
// item has no rise of at least 1 mm.
double ProtrusionRiseOnset(const ParamTracks& params, const std::vector<TimedPhone>& phones);

// Rounded-vowel tokens whose neighbours do not protrude (`protruders`: other rounded phones,
// e.g. /S Z w H/): whether the PR maximum around the token (from the centre of the previous phone
// to the centre of the next) falls within the vowel, from 20 ms before its onset to 40 ms after
// its offset (carry-over is inertial: the lips keep moving a little after the vowel ends).
struct RoundingPeakCheck {
  std::size_t tokens = 0;
  std::size_t peaks_in_vowel = 0;
};
RoundingPeakCheck CheckRoundingPeaks(const ParamTracks& params,
                                     const std::vector<TimedPhone>& phones,
                                     const std::vector<std::string>& rounded_vowels,
                                     const std::vector<std::string>& protruders);

// Minimum LA within each phone of `closures` (bilabials); returns the largest of those minima
// minus the speaker's closure value (0: every closure reached), or NaN without such phones.
double WorstClosure(const ParamTracks& params, const std::vector<TimedPhone>& phones,
                    const std::vector<std::string>& closures, double closure_mm);

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_FIGURES_H_
