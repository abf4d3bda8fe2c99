#include "synthesis/testing/synthetic_speaker.h"

#include <cmath>
#include <functional>

namespace labial::testing {

SyntheticSpeaker::SyntheticSpeaker(const Inventory& inventory) : inventory_(inventory) {}

bool SyntheticSpeaker::Constrains(const std::string& symbol, LabialParam param) const {
  const Phoneme* p = inventory_.Find(symbol);
  return p != nullptr && p->Constrains(param);
}

double SyntheticSpeaker::RestValue(LabialParam param) const {
  const int p = static_cast<int>(param);
  return kMin[p] + (p == 0 ? 0.1 : 0.5) * (kMax[p] - kMin[p]);
}

double SyntheticSpeaker::Target(const std::string& symbol, LabialParam param) const {
  const int p = static_cast<int>(param);
  const Phoneme* ph = inventory_.Find(symbol);
  double fraction = 0.5;
  if (ph != nullptr) {
    switch (ph->Target(param)) {
      case TargetHint::kClosed:
        return kMin[p];
      case TargetHint::kLow:
        fraction = 0.2;
        break;
      case TargetHint::kMid:
        fraction = 0.5;
        break;
      case TargetHint::kHigh:
        fraction = 0.85;
        break;
      case TargetHint::kNone:
        fraction = 0.5;
        break;
    }
  }
  // A small deterministic per-phoneme offset so that vowels sharing a hint still differ.
  const double jitter =
      static_cast<double>(std::hash<std::string>{}(symbol + std::to_string(p)) % 1000) / 1000.0;
  fraction += 0.08 * (jitter - 0.5);
  return kMin[p] + fraction * (kMax[p] - kMin[p]);
}

PhoneSequence SyntheticSpeaker::Phones(const std::vector<std::string>& symbols) const {
  PhoneSequence seq;
  seq.language = inventory_.language();
  double t = 0.0;
  for (const std::string& s : symbols) {
    Phone p;
    p.pause = s == "_";
    p.symbol = s;
    double d = 0.25;
    if (!p.pause) {
      const Phoneme* ph = inventory_.Find(s);
      d = ph != nullptr && ph->typical_duration_s > 0 ? ph->typical_duration_s : 0.08;
      if (ph != nullptr && ph->is_vowel()) d *= 1.3;
    }
    p.start_s = t;
    p.end_s = t + d;
    t += d;
    seq.phones.push_back(p);
  }
  return seq;
}

ParamTracks SyntheticSpeaker::Articulate(const PhoneSequence& phones, double rate_hz,
                                         double noise_mm, std::mt19937* rng) const {
  ParamTracks tracks;
  tracks.rate_hz = rate_hz;
  tracks.start_s = phones.phones.front().start_s;
  const double end = phones.phones.back().end_s;
  const auto frames = static_cast<Eigen::Index>(std::floor((end - tracks.start_s) * rate_hz)) + 1;
  tracks.values.resize(frames, kNumLabialParams);
  std::normal_distribution<double> noise(0.0, noise_mm);
  const std::vector<Phone>& ph = phones.phones;
  for (LabialParam param : kAllLabialParams) {
    const int pi = static_cast<int>(param);
    std::vector<std::size_t> nodes;
    for (std::size_t k = 0; k < ph.size(); ++k) {
      if (ph[k].pause ? ph[k].duration_s() >= 0.15 : Constrains(ph[k].symbol, param)) {
        nodes.push_back(k);
      }
    }
    auto value_of = [&](std::size_t k) {
      return ph[k].pause ? RestValue(param) : Target(ph[k].symbol, param);
    };
    auto centre = [&](std::size_t k) { return 0.5 * (ph[k].start_s + ph[k].end_s); };
    for (Eigen::Index f = 0; f < frames; ++f) {
      const double t = tracks.start_s + static_cast<double>(f) / rate_hz;
      double v = RestValue(param);
      if (!nodes.empty()) {
        v = value_of(nodes.front());
        for (std::size_t n = 0; n + 1 < nodes.size(); ++n) {
          const std::size_t a = nodes[n], b = nodes[n + 1];
          if (t < centre(a)) break;
          const double t0 = 0.5 * (ph[a].end_s + ph[b].start_s);
          // Look-ahead speaker: rate grows with the constraint (closures are fast).
          const double c = (pi == 0 ? 70.0 : 45.0);
          v = value_of(a) + (value_of(b) - value_of(a)) / (1.0 + std::exp(-c * (t - t0)));
          if (t < centre(b)) break;
        }
      }
      tracks.values(f, pi) = v + (noise_mm > 0 ? noise(*rng) : 0.0);
    }
  }
  return tracks;
}

std::vector<TrainingItem> SyntheticSpeaker::Corpus(int sentences, int test_sentences,
                                                   std::mt19937* rng) const {
  std::vector<TrainingItem> items;
  auto add = [&](const std::string& id, ItemCategory category, Split split,
                 const std::vector<std::string>& symbols) {
    TrainingItem item;
    item.id = id;
    item.category = category;
    item.split = split;
    item.phones = Phones(symbols);
    item.params = Articulate(item.phones, 120.0, 0.05, rng);
    items.push_back(std::move(item));
  };
  const std::vector<std::string> anchors = {"a", "i", "u", "y"};
  std::vector<std::string> vowels, consonants;
  for (const Phoneme& p : inventory_.phonemes()) {
    (p.is_vowel() ? vowels : consonants).push_back(p.symbol);
  }
  for (const std::string& v : vowels) {
    for (int r = 0; r < 3; ++r) {
      add("vowel_" + v + "_" + std::to_string(r), ItemCategory::kVowel, Split::kTrain,
          {"_", v, "_"});
    }
  }
  int n = 0;
  for (const std::string& v1 : anchors) {
    for (const std::string& c : consonants) {
      for (const std::string& v2 : anchors) {
        if (v1 != v2 && c != "p" && c != "t" && c != "k" && c != "S" && c != "m") continue;
        add("vcv_" + std::to_string(n++), ItemCategory::kVcv, Split::kTrain, {v1, c, v2});
      }
    }
  }
  for (const std::string& v : anchors) {
    for (const char* cluster : {"p R", "t R", "k s", "s t"}) {
      std::vector<std::string> s = {v};
      std::string word;
      for (char ch : std::string(cluster) + " ") {
        if (ch == ' ') {
          s.push_back(word);
          word.clear();
        } else {
          word += ch;
        }
      }
      s.push_back(v);
      add("vccv_" + std::to_string(n++), ItemCategory::kVccv, Split::kTrain, s);
    }
  }
  std::uniform_int_distribution<std::size_t> pick_v(0, vowels.size() - 1),
      pick_c(0, consonants.size() - 1);
  std::uniform_int_distribution<int> syllables(6, 12), cluster(1, 2);
  for (int s = 0; s < sentences; ++s) {
    std::vector<std::string> symbols = {"_"};
    const int count = syllables(*rng);
    for (int k = 0; k < count; ++k) {
      const int cs = cluster(*rng);
      for (int c = 0; c < cs; ++c) symbols.push_back(consonants[pick_c(*rng)]);
      symbols.push_back(vowels[pick_v(*rng)]);
    }
    symbols.push_back("_");
    add("sentence_" + std::to_string(s), ItemCategory::kSentence,
        s >= sentences - test_sentences ? Split::kTest : Split::kTrain, symbols);
  }
  return items;
}

ReferenceSet SyntheticSpeaker::Train(const std::vector<TrainingItem>& items) const {
  TrainingOptions options;
  ReferenceSetMetadata metadata;
  metadata.speaker = "synthetic";
  metadata.language = inventory_.language();
  TrainingSummary summary;
  return TrainReferenceSet(items, inventory_, options, metadata, nullptr, &summary);
}

}  // namespace labial::testing
