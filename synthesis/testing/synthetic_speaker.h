#ifndef LABIAL_SYNTHESIS_TESTING_SYNTHETIC_SPEAKER_H_
#define LABIAL_SYNTHESIS_TESTING_SYNTHETIC_SPEAKER_H_

// A small synthetic speaker for synthesis tests: per-phoneme targets from the inventory's prior
// (target hints, closure at 0 mm for bilabials), trajectories made of sigmoids between
// constraining phonemes, a seeded corpus of isolated vowels, VCV/VCCV logatoms and sentences,
// and the reference set trained on it with the real training stage (labial_training).

#include <array>
#include <random>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "training/reference_set.h"
#include "training/training.h"

namespace labial::testing {

class SyntheticSpeaker {
 public:
  explicit SyntheticSpeaker(const Inventory& inventory);

  // The speaker's target of a phoneme for a parameter, mm.
  double Target(const std::string& symbol, LabialParam param) const;
  double RestValue(LabialParam param) const;
  bool Constrains(const std::string& symbol, LabialParam param) const;

  // The speaker's ground-truth tracks of a phone sequence at rate_hz (seeded noise, SD mm).
  ParamTracks Articulate(const PhoneSequence& phones, double rate_hz, double noise_mm,
                         std::mt19937* rng) const;

  // Phones from symbols with durations (inventory typical durations when 0).
  PhoneSequence Phones(const std::vector<std::string>& symbols) const;

  // A corpus: isolated vowels, VCV/VCCV logatoms over anchor vowels, and `sentences` random
  // sentences, the last `test_sentences` of them in the test split.
  std::vector<TrainingItem> Corpus(int sentences, int test_sentences, std::mt19937* rng) const;
  // Trains the reference set on the training split of `items`.
  ReferenceSet Train(const std::vector<TrainingItem>& items) const;

  static constexpr std::array<double, 4> kMin = {0.0, -5.0, -6.0, 0.0};
  static constexpr std::array<double, 4> kMax = {20.0, 5.0, 6.0, 15.0};

 private:
  const Inventory& inventory_;
};

}  // namespace labial::testing

#endif  // LABIAL_SYNTHESIS_TESTING_SYNTHETIC_SPEAKER_H_
