// Lips in sync with espeak-ng's speech: the phones of `Speak` (espeak-ng's own events for the
// audio it returns) drive the synthesis, and every bilabial closure of the synthesised LA falls
// inside its /p b m/ in espeak-ng's timing.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/phonetics/speech_audio.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

// The speaker's closure value, as the evaluation defines it: the reference set's mean LA at the
// centre of the phonemes whose LA target is a closure.
double ClosureValue(const ReferenceSet& refset, const Inventory& inventory) {
  double sum = 0.0, count = 0.0;
  for (const PhonemeStats& s : refset.phoneme_stats) {
    const Phoneme* ph = inventory.Find(s.phoneme);
    if (s.param != LabialParam::kLA || ph == nullptr || s.all.count == 0) continue;
    if (ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
    sum += s.all.centre_mean_mm * static_cast<double>(s.all.count);
    count += static_cast<double>(s.all.count);
  }
  return count > 0 ? sum / count : refset.ranges[0].min_mm;
}

// Each bilabial's closure: the minimum of LA over its neighbourhood, from the centre of the phoneme
// before it to the centre of the phoneme after it (from its own start after a pause, to its own end
// before one: the lips rest near closure in a pause). Stopped at lip contact, the minimum is a
// plateau; its time is the plateau's frame nearest the bilabial's centre.
struct Closure {
  double start_s, end_s;  // the bilabial's interval, espeak-ng's timing
  double at_s, la_mm;     // the minimum of LA around it
};

std::vector<Closure> BilabialClosures(const PhoneSequence& phones, const ParamTracks& tracks) {
  std::vector<Closure> out;
  const std::vector<Phone>& ph = phones.phones;
  for (std::size_t i = 0; i < ph.size(); ++i) {
    const Phone& b = ph[i];
    if (b.symbol != "p" && b.symbol != "b" && b.symbol != "m") continue;
    const double from =
        i > 0 && !ph[i - 1].pause ? 0.5 * (ph[i - 1].start_s + ph[i - 1].end_s) : b.start_s;
    const double to = i + 1 < ph.size() && !ph[i + 1].pause
                          ? 0.5 * (ph[i + 1].start_s + ph[i + 1].end_s)
                          : b.end_s;
    Closure c{b.start_s, b.end_s, 0.0, 1e300};
    for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
      const double t = tracks.time(f);
      const double v = tracks.values(static_cast<Eigen::Index>(f), 0);
      if (t >= from && t <= to && v < c.la_mm) c = {b.start_s, b.end_s, t, v};
    }
    const double centre = 0.5 * (b.start_s + b.end_s);
    for (std::size_t f = 0; f < tracks.num_frames(); ++f) {
      const double t = tracks.time(f);
      const double v = tracks.values(static_cast<Eigen::Index>(f), 0);
      if (t >= from && t <= to && v <= c.la_mm + 1e-9 &&
          std::abs(t - centre) < std::abs(c.at_s - centre)) {
        c.at_s = t;
      }
    }
    out.push_back(c);
  }
  return out;
}

TEST(SpeechSync, EveryBilabialClosureFallsInsideItsBilabialInEspeakTiming) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(7);
  const ReferenceSet refset = speaker.Train(speaker.Corpus(8, 0, &rng));
  PhonemizeOptions options;
  options.language = "fr";
  const SpokenText spoken = Speak(
      "Papa a bu du bon vin. Maman mange une pomme, puis Bob imite un mime.", inventory, options);
  const Synthesizer synthesizer(refset, inventory);
  const ParamTracks tracks = synthesizer.Synthesize(spoken.phones).tracks;
  const double closure = ClosureValue(refset, inventory);
  const double frame = 1.0 / tracks.rate_hz;

  const std::vector<Closure> closures = BilabialClosures(spoken.phones, tracks);
  ASSERT_GE(closures.size(), 12u);
  for (const Closure& c : closures) {
    EXPECT_LE(c.la_mm, closure + 1.0) << "the bilabial at " << c.start_s << " s does not close";
    EXPECT_GE(c.at_s, c.start_s - frame) << "closure at " << c.at_s << " s, before its bilabial ("
                                         << c.start_s << " .. " << c.end_s << " s)";
    EXPECT_LE(c.at_s, c.end_s + frame) << "closure at " << c.at_s << " s, after its bilabial ("
                                       << c.start_s << " .. " << c.end_s << " s)";
  }
}

}  // namespace
}  // namespace labial
