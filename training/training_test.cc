#include "training/training.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

constexpr LabialParam LA = LabialParam::kLA, PR = LabialParam::kPR, ST = LabialParam::kST,
                      JA = LabialParam::kJA;

// A small inventory built in code: vowels a i u y, consonants p k t; with `closed_p`, /p/'s LA
// target is a closure (what measures the speaker's closure).
Inventory TestInventory(bool closed_p = false) {
  Inventory inv;
  auto add = [&](const char* s, PhonemeClass cls, std::set<LabialParam> constrains) {
    Phoneme p;
    p.symbol = s;
    p.phoneme_class = cls;
    for (LabialParam q : constrains) p.prior[static_cast<int>(q)].constrains = true;
    if (closed_p && p.symbol == "p") p.prior[static_cast<int>(LA)].target = TargetHint::kClosed;
    inv.Add(p);
  };
  add("a", PhonemeClass::kVowel, {LA, PR, ST, JA});
  add("i", PhonemeClass::kVowel, {LA, PR, ST, JA});
  add("u", PhonemeClass::kVowel, {LA, PR, ST, JA});
  add("y", PhonemeClass::kVowel, {LA, PR, JA});  // ST only through the ST-on-PR dependency
  add("p", PhonemeClass::kConsonant, {LA});
  add("k", PhonemeClass::kConsonant, {});    // JA: learnt from the data below
  add("t", PhonemeClass::kConsonant, {LA});  // LA: released by the data below
  return inv;
}

// The generating truth: per parameter the constraining phonemes and their targets (mm).
struct Truth {
  std::map<std::string, double> target[4];
  double c_per_s[4] = {60.0, 40.0, 40.0, 80.0};
  double fraction = 0.4;   // t0 between the end of the first phoneme and the onset of the last
  double offset_s = 0.01;  // t0 after the boundary of adjacent phonemes
};

Truth MakeTruth() {
  Truth t;
  t.target[0] = {{"a", 16.0}, {"i", 8.0}, {"u", 3.0}, {"y", 2.0}, {"p", 0.0}};
  t.target[1] = {{"a", 1.0}, {"i", 0.0}, {"u", 8.0}, {"y", 9.0}};
  t.target[3] = {{"a", 12.0}, {"i", 4.0}, {"u", 5.0}, {"y", 4.5}, {"k", 3.0}};
  return t;  // ST = 30 - 0.8 PR (interdependency); t constrains nothing in the truth
}

// Tracks at 120 Hz for phones with the given durations, from the truth (sigmoids between
// consecutive constraining phonemes) plus noise.
TrainingItem MakeItem(const std::string& id, const std::vector<std::string>& symbols,
                      const std::vector<double>& durations, const Truth& truth, std::mt19937* rng,
                      ItemCategory category = ItemCategory::kVcv, Split split = Split::kTrain) {
  TrainingItem item;
  item.id = id;
  item.category = category;
  item.split = split;
  item.phones.language = "xx";
  double t = 0.0;
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    Phone p;
    p.symbol = symbols[i];
    p.pause = symbols[i] == "_";
    p.start_s = t;
    p.end_s = t + durations[i];
    t = p.end_s;
    item.phones.phones.push_back(p);
  }
  const double rate = 120.0;
  const int frames = static_cast<int>(std::floor(t * rate)) + 1;
  item.params.rate_hz = rate;
  item.params.values.setZero(frames, 4);
  std::normal_distribution<double> noise(0.0, 0.03);
  for (int c : {0, 1, 3}) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < symbols.size(); ++i) {
      if (truth.target[c].count(symbols[i])) idx.push_back(i);
    }
    for (int f = 0; f < frames; ++f) {
      const double time = f / rate;
      double v = truth.target[c].at(symbols[idx.front()]);
      for (std::size_t k = 0; k + 1 < idx.size(); ++k) {
        const Phone& a = item.phones.phones[idx[k]];
        const Phone& b = item.phones.phones[idx[k + 1]];
        const double gap = b.start_s - a.end_s;
        const double t0 = gap > 0 ? a.end_s + truth.fraction * gap : a.end_s + truth.offset_s;
        const Sigmoid s{truth.target[c].at(a.symbol), truth.target[c].at(b.symbol),
                        truth.c_per_s[c], t0};
        const double ca = 0.5 * (a.start_s + a.end_s);
        if (time >= ca) v = s.Eval(time);
      }
      item.params.values(f, c) = v + noise(*rng);
    }
  }
  for (int f = 0; f < frames; ++f) {
    item.params.values(f, 2) = 30.0 - 0.8 * item.params.values(f, 1) + noise(*rng);
  }
  return item;
}

std::vector<TrainingItem> MakeCorpus(const Truth& truth, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(0.85, 1.15);
  std::vector<TrainingItem> items;
  const std::vector<std::string> vowels = {"a", "i", "u", "y"};
  int n = 0;
  for (int rep = 0; rep < 3; ++rep) {
    for (const auto& v1 : vowels) {
      for (const auto& v2 : vowels) {
        for (const std::string cons : {"p", "k", "t"}) {
          items.push_back(MakeItem(
              fmt::format("vcv_{}{}{}_{}", v1, cons, v2, rep), {"_", v1, cons, v2, "_"},
              {0.1, 0.12 * jitter(rng), 0.09 * jitter(rng), 0.12 * jitter(rng), 0.1}, truth, &rng));
          ++n;
        }
      }
      items.push_back(MakeItem(fmt::format("vowel_{}_{}", v1, rep), {"_", v1, "_"}, {0.1, 0.3, 0.1},
                               truth, &rng, ItemCategory::kVowel));
    }
  }
  // Test items must be ignored.
  items.push_back(MakeItem("test_iky", {"_", "i", "k", "y", "_"}, {0.1, 0.1, 0.1, 0.1, 0.1}, truth,
                           &rng, ItemCategory::kVcv, Split::kTest));
  return items;
}

ReferenceSetMetadata Meta() {
  ReferenceSetMetadata m;
  m.speaker = "synthetic";
  m.language = "xx";
  return m;
}

TEST(TrainingOptions, DefaultsAreValid) { EXPECT_TRUE(TrainingOptions().Check()); }

TEST(TrainingOptions, RejectsAdoptAboveRelease) {
  TrainingOptions o;
  o.adopt_spread_percent = 30.0;
  EXPECT_FALSE(o.Check());
}

TEST(TrainingOptions, RejectsLagSearchesOutOfRange) {
  TrainingOptions o;
  o.lag_step_s = 0.0;  // an endless search
  EXPECT_FALSE(o.Check());
  o = TrainingOptions();
  o.max_lag_s = 1.5;
  EXPECT_FALSE(o.Check());
  o.max_lag_s = 0.0;  // no lag tried: valid
  EXPECT_TRUE(o.Check());
}

TEST(RelevantTransitions, IkyHasOneProtrusionTransition) {
  const Inventory inv = TestInventory();
  const ConstraintTable prior = PriorConstraintTable(inv);
  PhoneSequence seq;
  for (const char* s : {"i", "k", "y"}) seq.phones.push_back(Phone{0, 0, s, false, s});
  const auto pr = RelevantTransitions(seq, PR, prior);
  ASSERT_EQ(pr.size(), 1u);
  EXPECT_EQ(pr[0], std::make_pair(std::size_t{0}, std::size_t{2}));
  PhoneSequence apa;
  for (const char* s : {"a", "p", "a"}) apa.phones.push_back(Phone{0, 0, s, false, s});
  EXPECT_EQ(RelevantTransitions(apa, LA, prior).size(), 2u);  // a -> p -> a
  EXPECT_EQ(RelevantTransitions(apa, PR, prior).size(), 1u);  // a p a across the neutral p
  PhoneSequence paused;
  for (const char* s : {"a", "_", "i"}) {
    paused.phones.push_back(Phone{0, 0, s, std::string(s) == "_", s});
  }
  EXPECT_TRUE(RelevantTransitions(paused, PR, prior).empty());  // a pause ends the chain
}

TEST(RelevantTransitions, LongPausesArePhraseBoundaryNodes) {
  const Inventory inv = TestInventory();
  const ConstraintTable prior = PriorConstraintTable(inv);
  // _ (0.3 s) i k y _ (0.1 s) a _ (0.3 s)
  PhoneSequence seq;
  double t = 0.0;
  for (const auto& [s, d] : std::vector<std::pair<const char*, double>>{
           {"_", 0.3}, {"i", 0.1}, {"k", 0.1}, {"y", 0.1}, {"_", 0.1}, {"a", 0.1}, {"_", 0.3}}) {
    seq.phones.push_back(Phone{t, t + d, s, std::string(s) == "_", s});
    t += d;
  }
  const auto pr = RelevantTransitions(seq, PR, prior, 0.15);
  // _ -> i, i (k) y; the short pause ends the chain without being a node; a -> _.
  ASSERT_EQ(pr.size(), 3u);
  EXPECT_EQ(pr[0], std::make_pair(std::size_t{0}, std::size_t{1}));
  EXPECT_EQ(pr[1], std::make_pair(std::size_t{1}, std::size_t{3}));
  EXPECT_EQ(pr[2], std::make_pair(std::size_t{5}, std::size_t{6}));
  // Without the boundary length every pause only ends a chain.
  EXPECT_EQ(RelevantTransitions(seq, PR, prior).size(), 1u);
  // Anchors: the leading pause where it is farthest from speech (within the reach), the trailing
  // one likewise, a pause between phonemes at its centre.
  EXPECT_DOUBLE_EQ(PauseAnchor(seq.phones, 0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(PauseAnchor(seq.phones, 0, 0.1), 0.2);
  EXPECT_DOUBLE_EQ(PauseAnchor(seq.phones, 4, 0.5), 0.65);
  EXPECT_DOUBLE_EQ(PauseAnchor(seq.phones, 6, 0.5), 1.1);
  EXPECT_DOUBLE_EQ(PauseAnchor(seq.phones, 6, 0.2), 1.0);
}

TEST(TrainReferenceSet, LearnsTransitionsOutOfAndBackToRest) {
  const Truth truth = MakeTruth();
  const std::vector<TrainingItem> items = MakeCorpus(truth, 37);
  TrainingOptions options;
  options.rest_min_pause_s = 0.09;  // the corpus's pauses last 0.1 s
  TrainingSummary summary;
  const ReferenceSet set =
      TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr, &summary);
  std::size_t from_rest = 0, to_rest = 0;
  for (const auto& [key, sig] : set.sigmoids) {
    if (key.phonemes.front() == "_") ++from_rest;
    if (key.phonemes.back() == "_") ++to_rest;
    // Never a pause inside a key.
    for (std::size_t k = 1; k + 1 < key.phonemes.size(); ++k) EXPECT_NE(key.phonemes[k], "_");
  }
  EXPECT_GT(from_rest, 0u);
  EXPECT_GT(to_rest, 0u);
  options.pause_transitions = false;
  const ReferenceSet without =
      TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr, nullptr);
  for (const auto& [key, sig] : without.sigmoids) {
    EXPECT_NE(key.phonemes.front(), "_");
    EXPECT_NE(key.phonemes.back(), "_");
  }
  EXPECT_EQ(set.metadata.training_options.at("pause_transitions"), "true");
}

TEST(TrainReferenceSet, RecoversGeneratingSigmoids) {
  const Truth truth = MakeTruth();
  const std::vector<TrainingItem> items = MakeCorpus(truth, 17);
  TrainingSummary summary;
  const ReferenceSet set =
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, &summary);

  const ReferenceSigmoid* iky = set.Find(PR, "i k y");
  ASSERT_NE(iky, nullptr);
  EXPECT_EQ(iky->num_recordings(), 3u);
  EXPECT_NEAR(iky->vi, 0.0, 0.15);
  EXPECT_NEAR(iky->vf, 9.0, 0.15);
  EXPECT_NEAR(iky->c, 40.0, 4.0);
  EXPECT_NEAR(iky->t0.t0_fraction, truth.fraction, 0.06);
  EXPECT_LT(iky->rms_percent, 1.0);
  for (const std::string& src : iky->source_items) EXPECT_EQ(src.rfind("vcv_iky_", 0), 0u) << src;

  // Adjacent phonemes: t0 as an offset from the boundary.
  const ReferenceSigmoid* ap = set.Find(LA, "a p");
  ASSERT_NE(ap, nullptr);
  EXPECT_NEAR(ap->t0.gap_s, 0.0, 1e-12);
  EXPECT_NEAR(ap->t0.t0_offset_s, truth.offset_s, 0.006);
  EXPECT_NEAR(ap->c, 60.0, 6.0);
  EXPECT_NEAR(ap->vf, 0.0, 0.15);

  // Every transition is either fitted or rejected with a reason; the fits are good.
  for (LabialParam p : {LA, PR, JA}) {
    const ParamTrainingSummary& s = summary.params[static_cast<int>(p)];
    EXPECT_GT(s.transitions_found, 0u);
    EXPECT_EQ(s.transitions_found, s.transitions_fitted + s.transitions_rejected);
    EXPECT_LT(s.FitErrorPercentile(50), 1.0) << LabialParamName(p);
  }
  for (const TransitionRecord& r : summary.transitions) {
    EXPECT_EQ(r.accepted, r.reason.empty()) << r.item_id << " " << r.key.ToString();
    EXPECT_NE(r.item_id, "test_iky");
  }
  EXPECT_EQ(summary.items_used, items.size() - 1);
  EXPECT_EQ(summary.vowel_items, 12u);
  EXPECT_NE(summary.BriefReport().find("PR:"), std::string::npos) << summary.BriefReport();
  EXPECT_EQ(set.metadata.training_options.at("fit.loss"), "huber");
}

// Lip contact: the corpus's lips stopped at 3 mm, 3 mm above where its LA into /p/ aims (0 mm).
// Training measures that closure and fits LA as the movement stopped there: the reference into
// /p/ keeps its aim beyond contact. Fitted as measured (lip_contact off), it ends at contact.
TEST(TrainReferenceSet, MeasuresTheClosureAndFitsLaAsTheMovementStoppedThere) {
  std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 17);
  for (TrainingItem& item : items) {
    for (Eigen::Index f = 0; f < item.params.values.rows(); ++f) {
      double& la = item.params.values(f, 0);
      if (std::isfinite(la)) la = std::max(la, 3.0);
    }
  }
  TrainingOptions stopped;
  stopped.lip_contact = true;
  const TrainingOptions as_measured;  // the default
  const Inventory inventory = TestInventory(/*closed_p=*/true);
  const ReferenceSet a = TrainReferenceSet(items, inventory, stopped, Meta(), nullptr, nullptr);
  const ReferenceSet b = TrainReferenceSet(items, inventory, as_measured, Meta(), nullptr, nullptr);
  EXPECT_NEAR(a.closure.la_mm, 3.0, 1e-9);
  EXPECT_GT(a.closure.segments, 0u);
  EXPECT_EQ(a.metadata.training_options.at("lip_contact"), "true");
  EXPECT_EQ(b.metadata.training_options.at("lip_contact"), "false");
  const ReferenceSigmoid* virtual_ap = a.Find(LA, "a p");
  const ReferenceSigmoid* measured_ap = b.Find(LA, "a p");
  ASSERT_NE(virtual_ap, nullptr);
  ASSERT_NE(measured_ap, nullptr);
  EXPECT_NEAR(virtual_ap->vf, 0.0, 0.5);
  EXPECT_GT(measured_ap->vf, 1.0);  // bent towards the plateau
  EXPECT_LT(virtual_ap->rms_mm, measured_ap->rms_mm);
  // The other parameters are not stopped: their references are the same.
  const ReferenceSigmoid* iky_a = a.Find(PR, "i k y");
  const ReferenceSigmoid* iky_b = b.Find(PR, "i k y");
  ASSERT_NE(iky_a, nullptr);
  ASSERT_NE(iky_b, nullptr);
  EXPECT_EQ(iky_a->vf, iky_b->vf);
  EXPECT_EQ(iky_a->c, iky_b->c);
}

// The contact's timing: the lips (LA at 2 mm, open at 10) meet from the bilabial's start plus an
// offset that depends on the phone before it, and part at its end plus one that depends on the
// phone after it. Each median is found by the neighbour's symbol, by its class and over every
// bilabial; a bilabial whose lowest LA is not at the closure has no contact. A contact's edges
// are where LA crosses the closure + 0.5 mm between its edge frame and the next one out: here
// 0.5 / 8 of a 10 ms frame outside the frames at the closure.
TEST(MeasureContactTiming, MediansByTheNeighbourItsClassAndEveryBilabial) {
  const Inventory inventory = Inventory::Load("fr");
  // (before, bilabial, after, onset, release, closed): times in 10 ms frames.
  struct Case {
    const char* before;
    const char* after;
    int onset, release;
    bool closed;
  };
  const std::vector<Case> cases = {{"a", "a", 1, 2, true},
                                   {"a", "i", 2, 4, true},
                                   {"a", "i", 3, 3, true},
                                   {"R", "_", -4, 20, true},
                                   {"u", "a", 9, 9, false}};
  std::vector<const TrainingItem*> items;
  std::vector<TrainingItem> store(cases.size());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    TrainingItem& item = store[k];
    item.id = fmt::format("item{}", k);
    // 0.30 s before, 0.10 s bilabial from 0.30, 0.40 s after.
    const auto phone = [](const char* symbol, double a, double b) {
      Phone p;
      p.symbol = symbol;
      p.pause = std::string(symbol) == "_";
      p.start_s = a;
      p.end_s = b;
      return p;
    };
    item.phones.phones = {phone(c.before, 0.0, 0.3), phone("p", 0.3, 0.4),
                          phone(c.after, 0.4, 0.8)};
    item.params.rate_hz = 100.0;
    item.params.values = Eigen::MatrixXd::Constant(81, kNumLabialParams, 10.0);
    for (int f = 30 + c.onset; f <= 40 + c.release; ++f) item.params.values(f, 0) = 2.0;
    if (!c.closed) item.params.values.col(0).array() += 1.0;  // its lowest is 3 mm
    items.push_back(&item);
  }
  const ContactTiming t = MeasureContactTiming(items, inventory, 2.0);
  ASSERT_FALSE(t.empty());
  constexpr double e = 0.01 * 0.5 / 8.0;  // the crossing, outside the edge frames
  EXPECT_EQ(t.onset.at("*").count, 4u);
  EXPECT_NEAR(t.onset.at("a").s, 0.02 - e, 1e-9);  // 1, 2, 3 frames
  EXPECT_EQ(t.onset.at("a").count, 3u);
  EXPECT_NEAR(t.onset.at("*vowel").s, 0.02 - e, 1e-9);
  EXPECT_NEAR(t.onset.at("R").s, -0.04 - e, 1e-9);
  EXPECT_NEAR(t.onset.at("*consonant").s, -0.04 - e, 1e-9);
  EXPECT_NEAR(t.onset.at("*").s, 0.015 - e, 1e-9);  // -4, 1, 2, 3
  EXPECT_EQ(t.onset.count("u"), 0u);                // not closed
  EXPECT_NEAR(t.release.at("i").s, 0.035 + e, 1e-9);
  EXPECT_NEAR(t.release.at("_").s, 0.20 + e, 1e-9);
  EXPECT_NEAR(t.release.at("*pause").s, 0.20 + e, 1e-9);
  EXPECT_NEAR(t.release.at("*").s, 0.035 + e, 1e-9);  // 2, 3, 4, 20
  // The most specific key measured.
  EXPECT_NEAR(ContactTiming::Lookup(t.release, "i", "*vowel"), 0.035 + e, 1e-9);
  EXPECT_NEAR(ContactTiming::Lookup(t.release, "o", "*vowel"), 0.03 + e, 1e-9);  // 2, 3, 4
  EXPECT_NEAR(ContactTiming::Lookup(t.release, "j", "*semivowel"), 0.035 + e, 1e-9);

  // Lips that part slowly: 2.0 mm at the last frame in contact, 3.0 at the next; they cross
  // 2.5 mm half a frame after the last one (a frame's own time would put the release 5 ms early).
  // They close as slowly: 3.0 mm, then 2.0 from frame 31.
  TrainingItem slow = store[0];
  slow.params.values.col(0).setConstant(10.0);
  for (int f = 31; f <= 41; ++f) slow.params.values(f, 0) = 2.0;
  slow.params.values(30, 0) = 3.0;
  slow.params.values(42, 0) = 3.0;
  const ContactTiming parted = MeasureContactTiming({&slow}, inventory, 2.0);
  EXPECT_NEAR(parted.release.at("*").s, 0.01 + 0.005, 1e-9);  // frame 41 is 10 ms after the end
  EXPECT_NEAR(parted.onset.at("*").s, 0.01 - 0.005, 1e-9);    // frame 31, 10 ms after the start
  // The closure of these items is measured with its timing.
  const ClosureMeasure closure = MeasureClosure(items, inventory);
  EXPECT_NEAR(closure.la_mm, 2.0, 1e-12);
  EXPECT_EQ(closure.timing.onset.at("*").count, 4u);
}

// Trainings of the same items under other adopt thresholds share their fits through a
// SigmoidFitCache, and give the very reference set they give without it.
TEST(TrainReferenceSet, FitCacheGivesTheSameSetAndServesTheNextTraining) {
  const std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 17);
  SigmoidFitCache cache;
  for (const double adopt : {5.0, 10.0}) {
    TrainingOptions options;
    options.release_spread_percent = 10.0;
    options.adopt_spread_percent = adopt;
    const std::size_t kept_before = cache.size();
    TrainingSummary plain_summary, cached_summary;
    const ReferenceSet plain =
        TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr, &plain_summary);
    const ReferenceSet cached = TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr,
                                                  &cached_summary, &cache);
    ASSERT_EQ(plain.sigmoids.size(), cached.sigmoids.size());
    for (auto ia = plain.sigmoids.begin(), ib = cached.sigmoids.begin(); ia != plain.sigmoids.end();
         ++ia, ++ib) {
      const ReferenceSigmoid& a = ia->second;
      const ReferenceSigmoid& b = ib->second;
      EXPECT_EQ(ia->first, ib->first);
      EXPECT_EQ(a.vi, b.vi);
      EXPECT_EQ(a.vf, b.vf);
      EXPECT_EQ(a.c, b.c);
      EXPECT_EQ(a.rms_percent, b.rms_percent);
    }
    ASSERT_EQ(plain_summary.transitions.size(), cached_summary.transitions.size());
    for (std::size_t k = 0; k < plain_summary.transitions.size(); ++k) {
      EXPECT_EQ(plain_summary.transitions[k].reason, cached_summary.transitions[k].reason);
    }
    if (adopt == 5.0) {
      EXPECT_EQ(cache.hits(), 0u);
      EXPECT_GT(cache.size(), 0u);
    } else {
      // The second threshold meets the first one's transitions again: only new ones are fitted.
      EXPECT_GT(cache.hits(), 0u);
      EXPECT_LT(cache.size() - kept_before, cached_summary.transitions.size());
    }
  }
}

// Speakers whose every movement comes 50 and 100 ms after the phones (the same corpus, its tracks
// delayed): training measures the delay in each parameter's lag, 50 ms more for the later one, and
// learns the same references from both; without the lag (measure_lag off) the references differ.
// (The undelayed corpus's best lag is slightly below 0, where no lag is tried: its sigmoids' t0 sit
// early in the gap.)
TEST(TrainReferenceSet, ADelayedSpeakerGivesItsDelayAsTheLagAndTheSameReferences) {
  const std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 17);
  auto delayed_by = [&](double delay) {
    std::vector<TrainingItem> out = items;
    for (TrainingItem& item : out) {
      item.params = AdvanceTracks(item.params, {-delay, -delay, -delay, -delay});
    }
    return out;
  };
  constexpr double kDelay = 0.05;  // 6 frames at 120 Hz
  const ReferenceSet early = TrainReferenceSet(delayed_by(kDelay), TestInventory(),
                                               TrainingOptions(), Meta(), nullptr, nullptr);
  const std::vector<TrainingItem> delayed = delayed_by(2.0 * kDelay);
  const ReferenceSet late =
      TrainReferenceSet(delayed, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_GT(early.lag_s[p], 0.025) << p;
    EXPECT_LE(early.lag_s[p], kDelay + 1e-9) << p;
    EXPECT_NEAR(late.lag_s[p], early.lag_s[p] + kDelay, 1e-9) << p;
  }
  // A delay beyond the lags tried (150 ms) is not measured at the search's end: no lag.
  const std::vector<TrainingItem> far = delayed_by(0.2);
  std::vector<const TrainingItem*> far_items;
  for (const TrainingItem& item : far) far_items.push_back(&item);
  for (double lag : MeasureLag(far_items, TrainingOptions())) EXPECT_EQ(lag, 0.0);
  ASSERT_EQ(early.sigmoids.size(), late.sigmoids.size());
  for (auto a = early.sigmoids.begin(), b = late.sigmoids.begin(); a != early.sigmoids.end();
       ++a, ++b) {
    ASSERT_EQ(a->first, b->first);
    EXPECT_NEAR(a->second.vi, b->second.vi, 0.02) << a->first.ToString();
    EXPECT_NEAR(a->second.vf, b->second.vf, 0.02) << a->first.ToString();
    EXPECT_NEAR(a->second.c, b->second.c, 0.5) << a->first.ToString();
  }
  const ReferenceSigmoid* iky = late.Find(PR, "i k y");
  ASSERT_NE(iky, nullptr);
  EXPECT_NEAR(iky->vf, 9.0, 0.15);
  // The phones' own clock reads the delayed /y/ before PR reaches it.
  TrainingOptions no_lag;
  no_lag.measure_lag = false;
  const ReferenceSet unlagged =
      TrainReferenceSet(delayed, TestInventory(), no_lag, Meta(), nullptr, nullptr);
  for (double lag : unlagged.lag_s) EXPECT_EQ(lag, 0.0);
  const PhonemeStats* y_late = late.FindStats("y", PR);
  const PhonemeStats* y_unlagged = unlagged.FindStats("y", PR);
  ASSERT_NE(y_late, nullptr);
  ASSERT_NE(y_unlagged, nullptr);
  EXPECT_LT(y_late->all.centre_sd_mm, 0.5 * y_unlagged->all.centre_sd_mm);
  // The ranges stay on the measured clock: an extreme in an item's first frame, which the tracks
  // advanced by the lag no longer hold, is the range's end.
  std::vector<TrainingItem> first_frame_low = delayed;
  first_frame_low.front().params.values(0, 0) = -5.0;
  const ReferenceSet low = TrainReferenceSet(first_frame_low, TestInventory(), TrainingOptions(),
                                             Meta(), nullptr, nullptr);
  ASSERT_GT(low.lag_s[0], 0.0);
  EXPECT_EQ(low.ranges[0].min_mm, -5.0);
}

TEST(AdvanceTracks, ReadsEachParameterItsLagLater) {
  ParamTracks t;
  t.rate_hz = 100.0;
  t.values.resize(5, 4);
  for (int f = 0; f < 5; ++f) t.values.row(f) << f, 10 * f, 100 * f, 1000 * f;
  const ParamTracks a = AdvanceTracks(t, {0.0, 0.01, 0.025, -0.01});
  for (int f = 0; f < 5; ++f) {
    EXPECT_EQ(a.values(f, 0), f);
    EXPECT_DOUBLE_EQ(a.values(f, 1), 10.0 * std::min(f + 1, 4));
    EXPECT_NEAR(a.values(f, 2), 100.0 * std::min(f + 2.5, 4.0), 1e-9);
    EXPECT_DOUBLE_EQ(a.values(f, 3), 1000.0 * std::max(f - 1, 0));
  }
}

TEST(TrainReferenceSet, RefinesThePriorWithTheSpeakersData) {
  const std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 23);
  const ReferenceSet set =
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
  const ConstraintTable& table = set.constraints;
  // /k/ holds JA at 3 mm in every context: learnt as constraining although the prior says neutral.
  const ConstraintEntry* kja = table.Find("k", JA);
  ASSERT_NE(kja, nullptr);
  EXPECT_FALSE(kja->prior);
  EXPECT_TRUE(kja->constrains) << kja->reason;
  EXPECT_LT(kja->spread_percent, TrainingOptions().adopt_spread_percent);
  // /t/ does not hold LA (it takes its neighbours' value): released although the prior says so.
  const ConstraintEntry* tla = table.Find("t", LA);
  ASSERT_NE(tla, nullptr);
  EXPECT_TRUE(tla->prior);
  EXPECT_FALSE(tla->constrains) << tla->reason;
  EXPECT_GT(tla->spread_percent, TrainingOptions().release_spread_percent);
  // /k/ stays neutral for PR; /p/ keeps LA.
  EXPECT_FALSE(table.Constrains("k", PR));
  EXPECT_TRUE(table.Constrains("p", LA));
  // Consequences for the transitions: JA of "a k i" is two sigmoids, LA of "a t i" is one.
  EXPECT_NE(set.Find(JA, "a k"), nullptr);
  EXPECT_EQ(set.Find(JA, "a k i"), nullptr);
  EXPECT_NE(set.Find(LA, "a t i"), nullptr);
}

// The corpus of the two tests below: /a/'s aperture drawn per item from 5 to 21 mm.
std::vector<TrainingItem> VariableVowelCorpus() {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> aperture(5.0, 21.0);
  std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 31);
  for (TrainingItem& item : items) {
    if (item.category == ItemCategory::kVowel) continue;
    bool has_a = false;
    for (const Phone& p : item.phones.phones) has_a = has_a || p.symbol == "a";
    if (!has_a) continue;
    Truth truth = MakeTruth();
    truth.target[0]["a"] = aperture(rng);
    std::vector<std::string> symbols;
    std::vector<double> durations;
    for (const Phone& p : item.phones.phones) {
      symbols.push_back(p.pause ? "_" : p.symbol);
      durations.push_back(p.duration_s());
    }
    item = MakeItem(item.id, symbols, durations, truth, &rng, item.category, item.split);
  }
  return items;
}

// An /a/ whose aperture varies widely with the item (as a vowel pulled towards its neighbours'
// closures does) but always stays far above the consonants': its spread exceeds the release
// threshold, yet its values are distinct from the parameter's over all phonemes, so it keeps its
// node; released on the spread alone, the sigmoids would run across it.
TEST(TrainReferenceSet, KeepsAVariableVowelThatIsDistinct) {
  const std::vector<TrainingItem> items = VariableVowelCorpus();
  // The divergence rule as it applies to any phoneme: vowels may be released too.
  TrainingOptions options;
  options.release_vowels = true;
  const ReferenceSet kept =
      TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr, nullptr);
  const ConstraintEntry* ala = kept.constraints.Find("a", LA);
  ASSERT_NE(ala, nullptr);
  EXPECT_GT(ala->spread_percent, TrainingOptions().release_spread_percent);
  EXPECT_TRUE(ala->constrains) << ala->reason;
  EXPECT_NE(ala->reason.find("divergence"), std::string::npos) << ala->reason;
  // On the spread alone (no divergence test) /a/ is released.
  TrainingOptions spread_only = options;
  spread_only.release_max_divergence = std::numeric_limits<double>::infinity();
  const ReferenceSet released =
      TrainReferenceSet(items, TestInventory(), spread_only, Meta(), nullptr, nullptr);
  EXPECT_FALSE(released.constraints.Constrains("a", LA));
  // Its transitions: from /a/ to the closure when kept, none starting on it when released.
  EXPECT_NE(kept.Find(LA, "a p"), nullptr);
  EXPECT_EQ(released.Find(LA, "a p"), nullptr);
}

// A vowel keeps the targets the prior gives it (release_vowels false, the default), however
// much its value varies with its context and even without the divergence test: on Ohman's
// speakers a released /E/ let one LA sigmoid run from /p/ to /a/ across it (LA RMSE 11.4 % -> 8.1
// % with vowels kept, accuracy_bench ohman seed 1).
TEST(TrainReferenceSet, AVowelKeepsItsPriorTargetsByDefault) {
  const std::vector<TrainingItem> items = VariableVowelCorpus();
  TrainingOptions spread_only;
  spread_only.release_max_divergence = std::numeric_limits<double>::infinity();
  ASSERT_FALSE(spread_only.release_vowels);
  const ReferenceSet kept =
      TrainReferenceSet(items, TestInventory(), spread_only, Meta(), nullptr, nullptr);
  const ConstraintEntry* ala = kept.constraints.Find("a", LA);
  ASSERT_NE(ala, nullptr);
  EXPECT_GT(ala->spread_percent, spread_only.release_spread_percent);
  EXPECT_TRUE(ala->constrains) << ala->reason;
  EXPECT_NE(ala->reason.find("vowel"), std::string::npos) << ala->reason;
  EXPECT_NE(kept.Find(LA, "a p"), nullptr);
  TrainingOptions vowels_too = spread_only;
  vowels_too.release_vowels = true;
  const ReferenceSet released =
      TrainReferenceSet(items, TestInventory(), vowels_too, Meta(), nullptr, nullptr);
  EXPECT_FALSE(released.constraints.Constrains("a", LA));
  EXPECT_EQ(kept.metadata.training_options.at("release_vowels"), "false");
  EXPECT_EQ(released.metadata.training_options.at("release_vowels"), "true");
}

TEST(TrainReferenceSet, StretchingFollowsProtrusion) {
  const std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 29);
  const ReferenceSet set =
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
  const StOnPrDependency& d = set.constraints.st_on_pr;
  EXPECT_TRUE(d.used);
  EXPECT_NEAR(d.slope, -0.8, 0.02);
  EXPECT_LT(d.correlation, -0.99);
  // /y/ constrains ST only through PR.
  EXPECT_FALSE(set.constraints.Find("y", ST)->prior);
  EXPECT_TRUE(set.constraints.Constrains("y", ST));
  const ReferenceSigmoid* st = set.Find(ST, "i k y");
  ASSERT_NE(st, nullptr);
  EXPECT_NEAR(st->vf - st->vi, -0.8 * 9.0, 0.3);

  // Without the dependency, the prior alone leaves /y/ neutral for ST...
  TrainingOptions off;
  off.use_st_on_pr = false;
  off.refine_constraints = false;
  const ReferenceSet prior_only =
      TrainReferenceSet(items, TestInventory(), off, Meta(), nullptr, nullptr);
  EXPECT_FALSE(prior_only.constraints.Constrains("y", ST));
  EXPECT_EQ(prior_only.Find(ST, "i k y"), nullptr);
  // ...and the speaker's data alone find it: its ST varies little across contexts.
  off.refine_constraints = true;
  const ReferenceSet data_only =
      TrainReferenceSet(items, TestInventory(), off, Meta(), nullptr, nullptr);
  const ConstraintEntry* yst = data_only.constraints.Find("y", ST);
  EXPECT_TRUE(yst->constrains);
  EXPECT_EQ(yst->reason.rfind("learnt", 0), 0u) << yst->reason;
}

TEST(TrainReferenceSet, PhonemeStatisticsAndVowelReferences) {
  const Truth truth = MakeTruth();
  const ReferenceSet set = TrainReferenceSet(MakeCorpus(truth, 31), TestInventory(),
                                             TrainingOptions(), Meta(), nullptr, nullptr);
  const VowelReference* a = set.FindVowel("a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->count, 3u);
  EXPECT_NEAR(a->mean_mm[0], 16.0, 0.1);
  EXPECT_NEAR(a->mean_mm[1], 1.0, 0.1);
  EXPECT_NEAR(a->mean_mm[2], 30.0 - 0.8, 0.1);
  EXPECT_NEAR(a->mean_mm[3], 12.0, 0.1);
  const PhonemeStats* p = set.FindStats("p", LA);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->all.count, 3u * 16u);
  // Near closure at the centre of /p/ (the generating sigmoids approach 0 asymptotically).
  EXPECT_LT(p->all.centre_mean_mm, 1.5);
  EXPECT_LT(p->all.centre_mean_mm, set.FindStats("y", LA)->all.centre_mean_mm);
  EXPECT_LE(p->all.min_mm, p->all.mean_mm);
  EXPECT_GE(p->all.max_mm, p->all.mean_mm);
  ASSERT_EQ(p->by_context.count("a_i"), 1u);
  EXPECT_EQ(p->by_context.at("a_i").count, 3u);
  EXPECT_NEAR(set.ranges[0].min_mm, 0.0, 0.2);
  EXPECT_NEAR(set.ranges[0].max_mm, 16.0, 0.2);
}

TEST(TrainReferenceSet, LongPausesGiveTheRestPostureAsPauseStatistics) {
  const Truth truth = MakeTruth();
  const std::vector<TrainingItem> items = MakeCorpus(truth, 31);
  // The corpus's pauses last 0.1 s: shorter than the default, so no rest posture.
  const ReferenceSet by_default =
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
  EXPECT_EQ(by_default.FindStats("_", LA), nullptr);
  TrainingOptions options;
  options.rest_min_pause_s = 0.09;
  const ReferenceSet set =
      TrainReferenceSet(items, TestInventory(), options, Meta(), nullptr, nullptr);
  std::size_t train_items = 0;
  for (const TrainingItem& item : items) train_items += item.split == Split::kTrain;
  for (LabialParam p : kAllLabialParams) {
    const PhonemeStats* rest = set.FindStats("_", p);
    ASSERT_NE(rest, nullptr) << LabialParamName(p);
    EXPECT_EQ(rest->all.count, 2 * train_items);  // a pause at either end of every item
    const ParamRange& r = set.ranges[static_cast<int>(p)];
    EXPECT_GE(rest->all.centre_mean_mm, r.min_mm - 0.2);
    EXPECT_LE(rest->all.centre_mean_mm, r.max_mm + 0.2);
  }
  // The pause is no phoneme of the inventory: it takes no part in the constraint table.
  for (const ConstraintEntry& e : set.constraints.entries) EXPECT_NE(e.phoneme, "_");
  // It survives the file.
  labial::testing::TempDir dir;
  WriteReferenceSet(dir / "rest.h5", set);
  const ReferenceSet back = ReadReferenceSet(dir / "rest.h5");
  ASSERT_NE(back.FindStats("_", LA), nullptr);
  EXPECT_DOUBLE_EQ(back.FindStats("_", LA)->all.centre_mean_mm,
                   set.FindStats("_", LA)->all.centre_mean_mm);
}

TEST(TrainReferenceSet, UnknownPhonemeNamesTheItem) {
  std::mt19937 rng(1);
  std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 3);
  items[4].phones.phones[2].symbol = "Q";
  try {
    TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("item " + items[4].id), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'Q'"), std::string::npos) << e.what();
  }
}

TEST(TrainReferenceSet, NoTrainingItemIsAnError) {
  std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 3);
  for (TrainingItem& item : items) item.split = Split::kTest;
  EXPECT_THROW(
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr),
      DataError);
}

TEST(TrainReferenceSet, ParallelFitsGiveTheSameSet) {
  const std::vector<TrainingItem> items = MakeCorpus(MakeTruth(), 37);
  TrainingOptions two;
  two.num_threads = 2;
  const ReferenceSet a =
      TrainReferenceSet(items, TestInventory(), TrainingOptions(), Meta(), nullptr, nullptr);
  const ReferenceSet b = TrainReferenceSet(items, TestInventory(), two, Meta(), nullptr, nullptr);
  ASSERT_EQ(a.sigmoids.size(), b.sigmoids.size());
  for (const auto& [key, s] : a.sigmoids) {
    const ReferenceSigmoid* o = b.Find(key);
    ASSERT_NE(o, nullptr) << key.ToString();
    EXPECT_EQ(s.c, o->c);
    EXPECT_EQ(s.t0.t0_fraction, o->t0.t0_fraction);
  }
}

}  // namespace
}  // namespace labial
