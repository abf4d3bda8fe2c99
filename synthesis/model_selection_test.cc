#include "synthesis/model_selection.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"
#include "synthesis/evaluation.h"
#include "synthesis/testing/synthetic_speaker.h"

namespace labial {
namespace {

TEST(ModelSelectionOptions, DefaultsAreValid) { EXPECT_TRUE(ModelSelectionOptions().Check()); }

TEST(ModelSelectionOptions, RejectsOneFoldAndNegativeCandidates) {
  ModelSelectionOptions o;
  o.folds = 1;
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.stiffness = {-1.0};
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.junction_incoming_weight = {0.5, 1.5};
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.junction_blend = {2.5};
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.junction_relevel = {0.0, 1.5};
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.closed_frames_target = 1.5;
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.closed_frames_z = -1.0;
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.contact_margin_step_s = 0.0;
  EXPECT_FALSE(o.Check());
  o = ModelSelectionOptions();
  o.max_contact_margin_s = -0.001;
  EXPECT_FALSE(o.Check());
}

// 3 folds, 2 adopt thresholds x 2 scales x 2 stiffnesses x 2 junction weights x 2 re-levellings
// (the widest junction): small enough for a unit test.
ModelSelectionOptions SmallGrid() {
  ModelSelectionOptions options;
  options.folds = 3;
  options.adopt_spread_percent = {5.0, 15.0};
  options.paradigmatic_scale = {0.5, 1.0};
  options.stiffness = {0.01, 1.0};
  options.context_vowel_targets = {false};
  options.junction_incoming_weight = {0.5, 1.0};
  options.junction_blend = {2.0};
  options.junction_relevel = {0.0, 1.0};
  return options;
}

ReferenceSetMetadata Meta() {
  ReferenceSetMetadata m;
  m.speaker = "synthetic";
  m.language = "fr";
  return m;
}

// The selection sees the training split only: the test sentences' tracks may be anything (here:
// garbage) without changing a single choice; each parameter takes its least held-out RMSE; the
// final set carries the choices and synthesis applies them.
// Training runs are fingerprinted with ToMap(): a change to any option that can change the
// choice must show in it, the thread count must not.
TEST(ModelSelectionOptions, ToMapChangesWithEachOptionButThreads) {
  const std::map<std::string, std::string> reference = ModelSelectionOptions().ToMap();
  const std::vector<std::pair<std::string, std::function<void(ModelSelectionOptions&)>>> changes = {
      {"folds", [](ModelSelectionOptions& o) { o.folds = 3; }},
      {"adopt_spread_percent", [](ModelSelectionOptions& o) { o.adopt_spread_percent[1] = 11; }},
      {"paradigmatic_scale", [](ModelSelectionOptions& o) { o.paradigmatic_scale.pop_back(); }},
      {"stiffness", [](ModelSelectionOptions& o) { o.stiffness[0] = 0.02; }},
      {"context_vowel_targets", [](ModelSelectionOptions& o) { o.context_vowel_targets = {true}; }},
      {"junction_incoming_weight",
       [](ModelSelectionOptions& o) { o.junction_incoming_weight = {0.5}; }},
      {"junction_blend",
       [](ModelSelectionOptions& o) {
         o.junction_blend = {1.0, 2.0};
       }},
      {"junction_relevel", [](ModelSelectionOptions& o) { o.junction_relevel = {1.0}; }},
      {"other_models", [](ModelSelectionOptions& o) { o.other_models = false; }},
      {"window.ridge", [](ModelSelectionOptions& o) { o.window.ridge = {0.5}; }},
      {"window.step_s", [](ModelSelectionOptions& o) { o.window.step_s = 0.03; }},
      {"dominance.max_frames", [](ModelSelectionOptions& o) { o.dominance.max_frames = 10; }},
      {"dominance.lip_contact", [](ModelSelectionOptions& o) { o.dominance.lip_contact = false; }},
      {"closure_tolerance_mm", [](ModelSelectionOptions& o) { o.closure_tolerance_mm = 0.5; }},
      {"closed_frames_target", [](ModelSelectionOptions& o) { o.closed_frames_target = 0.9; }},
      {"closed_frames_z", [](ModelSelectionOptions& o) { o.closed_frames_z = 0.0; }},
      {"max_contact_margin_s", [](ModelSelectionOptions& o) { o.max_contact_margin_s = 0.01; }},
      {"contact_margin_step_s", [](ModelSelectionOptions& o) { o.contact_margin_step_s = 0.002; }},
  };
  for (const auto& [name, change] : changes) {
    ModelSelectionOptions options;
    change(options);
    ASSERT_TRUE(options.Check()) << name;
    EXPECT_NE(options.ToMap(), reference) << name;
  }
  ModelSelectionOptions threads;
  threads.threads = 7;
  EXPECT_EQ(threads.ToMap(), reference);
}

TEST(ModelSelection, ChoosesOnTrainingFoldsOnlyAndRecordsTheChoice) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(5);
  std::vector<TrainingItem> items = speaker.Corpus(12, 3, &rng);
  ModelSelectionOptions options = SmallGrid();
  ModelSelectionSummary summary;
  TrainingSummary training_summary;
  const ReferenceSet set =
      TrainWithModelSelection(items, inventory, TrainingOptions(), SynthesisOptions(), options,
                              Meta(), nullptr, &training_summary, &summary);
  EXPECT_EQ(summary.folds, 3);
  EXPECT_EQ(summary.held_out_items, 9u);  // the 12 - 3 training sentences
  ASSERT_EQ(summary.candidates.size(), 2u * 2u * 2u * 2u * 2u);
  EXPECT_TRUE(set.synthesis.selected);
  for (int p = 0; p < kNumLabialParams; ++p) {
    const SelectionCandidate& chosen = summary.candidates[summary.chosen[p]];
    for (const SelectionCandidate& c : summary.candidates) {
      EXPECT_LE(chosen.rmse_percent[p], c.rmse_percent[p] + 1e-12);
    }
    EXPECT_EQ(set.synthesis.paradigmatic_scale[p], chosen.paradigmatic_scale);
    EXPECT_EQ(set.synthesis.stiffness[p], chosen.stiffness);
    EXPECT_EQ(set.synthesis.junction_incoming_weight[p], chosen.junction_incoming_weight);
    EXPECT_EQ(set.synthesis.junction_blend[p], chosen.junction_blend);
    EXPECT_EQ(set.synthesis.junction_relevel[p], chosen.junction_relevel);
    EXPECT_EQ(set.metadata.training_options.at(std::string("adopt_spread_percent.") +
                                               LabialParamName(static_cast<LabialParam>(p))),
              fmt::format("{}", chosen.adopt_spread_percent));
    EXPECT_TRUE(std::isfinite(summary.no_adaptation_rmse_percent[p]));
  }
  EXPECT_NE(summary.BriefReport().find("held-out RMSE"), std::string::npos);
  // The contact's margin: one of the candidates, the least reaching the target (or the best).
  ASSERT_EQ(summary.contact_margin_candidates_s.size(), 16u);  // 0, 1, ..., 15 ms
  ASSERT_EQ(summary.closed_frames_held.size(), 16u);
  EXPECT_EQ(set.closure.timing.margin_s, summary.contact_margin_s);
  EXPECT_NE(summary.BriefReport().find("contact margin"), std::string::npos);

  // Test tracks replaced: the same choices.
  for (TrainingItem& item : items) {
    if (item.split == Split::kTest) item.params.values.setConstant(1e3);
  }
  ModelSelectionSummary again;
  TrainWithModelSelection(items, inventory, TrainingOptions(), SynthesisOptions(), options, Meta(),
                          nullptr, nullptr, &again);
  for (int p = 0; p < kNumLabialParams; ++p) {
    EXPECT_EQ(again.chosen[p], summary.chosen[p]);
    EXPECT_DOUBLE_EQ(again.candidates[again.chosen[p]].rmse_percent[p],
                     summary.candidates[summary.chosen[p]].rmse_percent[p]);
  }
  EXPECT_EQ(again.contact_margin_s, summary.contact_margin_s);
  EXPECT_EQ(again.closed_frames_lower_bound, summary.closed_frames_lower_bound);

  // Synthesis applies the stored settings unless told not to.
  const PhoneSequence phones = speaker.Phones({"a", "p", "u", "i", "m", "a"});
  SynthesisOptions off;
  off.use_reference_set_settings = false;
  ReferenceSet modified = set;
  modified.synthesis.stiffness.fill(1e3);  // every sigmoid pinned at its recorded amplitude
  const SynthesisResult pinned = Synthesizer(modified, inventory).Synthesize(phones);
  for (const TransitionProvenance& t : pinned.transitions) EXPECT_NEAR(t.shift_mm, 0.0, 1e-9);
  const SynthesisResult free = Synthesizer(modified, inventory, off).Synthesize(phones);
  double moved = 0.0;
  for (const TransitionProvenance& t : free.transitions) moved += std::abs(t.shift_mm);
  EXPECT_GT(moved, 0.0);
}

// The folds run in parallel, each into its own sums: one thread or three give the very same
// held-out figures, bit for bit.
TEST(ModelSelection, ResultDoesNotDependOnTheNumberOfThreads) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(7);
  const std::vector<TrainingItem> items = speaker.Corpus(9, 0, &rng);
  ModelSelectionOptions options = SmallGrid();
  std::vector<ModelSelectionSummary> summaries(2);
  for (int k = 0; k < 2; ++k) {
    options.threads = k == 0 ? 1 : 3;
    TrainWithModelSelection(items, inventory, TrainingOptions(), SynthesisOptions(), options,
                            Meta(), nullptr, nullptr, &summaries[k]);
  }
  ASSERT_EQ(summaries[0].candidates.size(), summaries[1].candidates.size());
  int finite = 0;
  for (std::size_t c = 0; c < summaries[0].candidates.size(); ++c) {
    for (int p = 0; p < kNumLabialParams; ++p) {
      const double one = summaries[0].candidates[c].rmse_percent[p];
      finite += std::isfinite(one) ? 1 : 0;
      EXPECT_EQ(std::memcmp(&one, &summaries[1].candidates[c].rmse_percent[p], sizeof one), 0)
          << summaries[0].candidates[c].Name() << " "
          << LabialParamName(static_cast<LabialParam>(p));
    }
  }
  EXPECT_GT(finite, 0);
  EXPECT_EQ(summaries[0].chosen, summaries[1].chosen);
  EXPECT_EQ(summaries[0].choice.mix.weight, summaries[1].choice.mix.weight);
  EXPECT_EQ(summaries[0].choice.auto_cv_rmse_percent, summaries[1].choice.auto_cv_rmse_percent);
}

// The goal "the test split is never seen by training", for the whole reference set: with the test
// items' tracks replaced by garbage (huge values, NaN, noise), training writes the very same file,
// byte for byte: the paper's model, the dominance and window models, auto's choice and the
// closure.
TEST(ModelSelection, GarbageTestTracksGiveTheSameReferenceSetBitForBit) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(13);
  std::vector<TrainingItem> items = speaker.Corpus(12, 4, &rng);
  ModelSelectionOptions options = SmallGrid();
  options.window.context_steps = {2, 5};
  options.window.output_steps = {0, 2};
  options.window.ridge = {1e-3, 1e-1};
  labial::testing::TempDir dir;
  const auto train = [&](const std::string& name) {
    ReferenceSet set;
    ModelSelectionSummary summary;
    EXPECT_TRUE(TrainSelectingModelWhenPossible(items, inventory, TrainingOptions(),
                                                SynthesisOptions(), options, Meta(), nullptr, &set,
                                                nullptr, &summary));
    WriteReferenceSet(dir / name, set);
    return set;
  };
  const ReferenceSet clean = train("clean.h5");
  EXPECT_TRUE(clean.dominance.fitted);
  EXPECT_TRUE(clean.window.fitted);
  EXPECT_TRUE(clean.choice.decided);
  EXPECT_TRUE(std::isfinite(clean.closure.la_mm));
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (int m = 0; m < kNumSynthesisModels; ++m) {
      EXPECT_TRUE(std::isfinite(clean.choice.cv_rmse_percent[p][m])) << p << " " << m;
    }
    // Auto's weights are on the simplex, and every single model is one of its vertices: the
    // weights' held-out error is at most the best single model's.
    const auto& cv = clean.choice.cv_rmse_percent[p];
    EXPECT_TRUE(clean.choice.mix.Valid());
    EXPECT_LE(clean.choice.auto_cv_rmse_percent[p], *std::min_element(cv.begin(), cv.end()) + 1e-9)
        << LabialParamName(static_cast<LabialParam>(p));
  }
  int garbage = 0;
  std::mt19937 noise(99);
  std::uniform_real_distribution<double> any(-1e4, 1e4);
  for (TrainingItem& item : items) {
    if (item.split != Split::kTest) continue;
    for (Eigen::Index f = 0; f < item.params.values.rows(); ++f) {
      for (int p = 0; p < kNumLabialParams; ++p) {
        item.params.values(f, p) = f % 7 == 0 ? std::nan("") : any(noise);
      }
    }
    ++garbage;
  }
  ASSERT_EQ(garbage, 4);
  train("garbage.h5");
  const std::string a = ReadFile(dir / "clean.h5"), b = ReadFile(dir / "garbage.h5");
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the test split changed the reference set";
}

// Auto's weights: where two models err independently their mean beats either (least squares on
// the simplex); on LA, a blend that would open lips one model closes is refused, and the blend
// is stopped at contact before its error is counted.
TEST(ModelSelection, StackWeightsBlendWhereErrorsDifferAndKeepClosuresHeld) {
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<StackFrame> frames;
  for (int f = 0; f < 2000; ++f) {
    StackFrame x;
    x.y = 5.0 + 3.0 * std::sin(0.05 * f);
    x.x[0] = x.y + noise(rng);
    x.x[1] = x.y + noise(rng);
    frames.push_back(x);
  }
  const Eigen::VectorXd w = FitStackWeights(frames, {}, 1.0, 2);
  EXPECT_NEAR(w[0], 0.5, 0.05);
  EXPECT_NEAR(w.sum(), 1.0, 1e-12);

  // LA: contact at 0; 40 bilabials of 10 frames at contact. Model 0 closes them (its virtual
  // trajectory 3 mm beyond contact) but is noisy elsewhere (SD 4 mm); model 1 is exact elsewhere
  // but stays 2.5 mm open at every closure. The least stopped squared error is near w1 = 0.78,
  // which leaves every closure 5.5 w1 - 3 = 1.3 mm open: beyond the 1 mm tolerance.
  std::vector<StackFrame> la;
  std::vector<StackClosure> closures;
  for (int b = 0; b < 40; ++b) {
    for (int f = 0; f < 30; ++f) {
      StackFrame x;
      x.contact = 0.0;
      const bool closed = f >= 10 && f < 20;
      x.y = closed ? 0.0 : 8.0;
      x.x[0] = closed ? -3.0 : 8.0 + 4.0 * noise(rng);
      x.x[1] = closed ? 2.5 : 8.0;
      la.push_back(x);
    }
    closures.push_back({la.size() - 20, la.size() - 10});
  }
  const Eigen::VectorXd v = FitStackWeights(la, closures, 1.0, 2);
  EXPECT_NEAR(v.sum(), 1.0, 1e-12);
  // Every closure held: the blend reaches within 1 mm of contact, 2.5 w1 - 3 w0 <= 1.
  EXPECT_LE(2.5 * v[1] - 3.0 * v[0], 1.0 + 1e-12) << v.transpose();
  // And it still uses model 1 as far as the closures allow (w1 <= 0.727; the grid's 0.70).
  EXPECT_GE(v[1], 0.65) << v.transpose();
}

// The contact's margin: one bilabial /p/ (0.30 to 0.40 s, 10 ms frames) whose measured lips are
// closed from 0.28 to 0.43 s, a contact timed at the bilabial's edges (medians 0) that opens at
// 80 mm/s (1 mm in 12.5 ms), and a model whose virtual LA stays open (10 mm) throughout: its
// frames are the contact's bound. Frames 28 and 42 are held from a margin of 7.5 ms, frame 43
// from 17.5 ms. A second model holds every frame: the least share is the first model's.
PhoneSequence APA() {
  PhoneSequence phones;
  for (const auto& [symbol, a, b] :
       {std::tuple<const char*, double, double>{"a", 0.0, 0.3}, {"p", 0.3, 0.4}, {"a", 0.4, 0.8}}) {
    Phone p;
    p.symbol = symbol;
    p.start_s = a;
    p.end_s = b;
    phones.phones.push_back(p);
  }
  return phones;
}

ParamTracks LaClosedFrom(int first, int last) {
  ParamTracks t;
  t.rate_hz = 100.0;
  t.values = Eigen::MatrixXd::Constant(81, kNumLabialParams, 10.0);
  for (int f = first; f <= last; ++f) t.values(f, 0) = 2.0;
  return t;
}

ClosureMeasure ContactAtTheEdges() {
  ClosureMeasure closure;
  closure.la_mm = 2.0;
  closure.timing.onset["*"] = {0.0, 1};
  closure.timing.release["*"] = {0.0, 1};
  closure.timing.closing_mm_per_s = closure.timing.opening_mm_per_s = 80.0;
  return closure;
}

TEST(ChooseContactMargin, TheLeastMarginWhoseClosedFramesAreHeldByEveryModel) {
  const Inventory inventory = Inventory::Load("fr");
  const PhoneSequence phones = APA();
  const ParamTracks measured = LaClosedFrom(28, 43);
  ParamTracks wide = measured, closed = measured;
  wide.values.col(0).setConstant(10.0);
  closed.values.col(0).setConstant(2.0);
  const ClosureMeasure closure = ContactAtTheEdges();
  const std::vector<MarginItem> items = {{&measured, &phones, &closure, {&wide, &closed}}};
  std::vector<double> candidates;
  for (int ms = 0; ms <= 20; ++ms) candidates.push_back(ms / 1000.0);
  ClosedFrameRule rule;
  rule.target = 0.8;
  const MarginChoice at_80 = ChooseContactMargin(items, inventory, candidates, rule);
  EXPECT_EQ(at_80.margin_s, 0.0);
  ASSERT_EQ(at_80.held.size(), candidates.size());
  EXPECT_DOUBLE_EQ(at_80.held[0], 13.0 / 16.0);  // frames 28, 42, 43 open
  EXPECT_DOUBLE_EQ(at_80.held[7], 13.0 / 16.0);
  EXPECT_DOUBLE_EQ(at_80.held[8], 15.0 / 16.0);
  EXPECT_DOUBLE_EQ(at_80.held[18], 1.0);
  EXPECT_EQ(at_80.lower_bound, at_80.held);  // one item: no spread between items
  rule.target = 0.9;
  EXPECT_EQ(ChooseContactMargin(items, inventory, candidates, rule).margin_s, 0.008);
  rule.target = 1.0;
  EXPECT_EQ(ChooseContactMargin(items, inventory, candidates, rule).margin_s, 0.018);
  // No candidate reaches the target: no margin (it would cost error and not reach it).
  const std::vector<double> short_list(candidates.begin(), candidates.begin() + 11);
  EXPECT_EQ(ChooseContactMargin(items, inventory, short_list, rule).margin_s, 0.0);
  // The second model alone holds every frame at any margin.
  const std::vector<MarginItem> held = {{&measured, &phones, &closure, {&closed}}};
  EXPECT_EQ(ChooseContactMargin(held, inventory, candidates, rule).margin_s, 0.0);
  // Without a closed frame there is nothing to hold: no margin, and no share.
  ParamTracks open = measured;
  open.values.col(0).setConstant(10.0);
  const std::vector<MarginItem> none = {{&open, &phones, &closure, {&wide}}};
  const MarginChoice nothing = ChooseContactMargin(none, inventory, candidates, rule);
  EXPECT_EQ(nothing.margin_s, 0.0);
  EXPECT_TRUE(std::isnan(nothing.held[0]));
}

// Two sentences: the first as above (13 of its 16 closed frames held without a margin, 15 from
// 8 ms), the second closed exactly over its /p/ (11 of 11 held at any margin). Pooled, 24 of 27
// (0.889) reach a target of 0.85 without a margin; but the two differ, and the share less 1.645
// standard errors over the sentences (0.889 - 1.645 x 0.091 = 0.74) reaches it only at 8 ms
// (26 of 27, 0.963 - 1.645 x 0.030 = 0.913).
TEST(ChooseContactMargin, ASharesSpreadOverTheSentencesAsksForMore) {
  const Inventory inventory = Inventory::Load("fr");
  const PhoneSequence phones = APA();
  const ParamTracks first = LaClosedFrom(28, 43), second = LaClosedFrom(30, 40);
  ParamTracks wide = first;
  wide.values.col(0).setConstant(10.0);
  const ClosureMeasure closure = ContactAtTheEdges();
  const std::vector<MarginItem> items = {{&first, &phones, &closure, {&wide}},
                                         {&second, &phones, &closure, {&wide}}};
  std::vector<double> candidates;
  for (int ms = 0; ms <= 20; ++ms) candidates.push_back(ms / 1000.0);
  ClosedFrameRule rule;
  rule.target = 0.85;
  rule.z = 0.0;
  EXPECT_EQ(ChooseContactMargin(items, inventory, candidates, rule).margin_s, 0.0);
  rule.z = 1.645;
  const MarginChoice c = ChooseContactMargin(items, inventory, candidates, rule);
  EXPECT_EQ(c.margin_s, 0.008);
  EXPECT_DOUBLE_EQ(c.held[0], 24.0 / 27.0);
  EXPECT_NEAR(c.lower_bound[0], 0.740, 0.001);
  EXPECT_DOUBLE_EQ(c.held[8], 26.0 / 27.0);
  EXPECT_NEAR(c.lower_bound[8], 0.913, 0.001);
}

TEST(ModelSelection, TooFewSentencesForTheFoldsIsADataError) {
  const Inventory inventory = Inventory::Load("fr");
  testing::SyntheticSpeaker speaker(inventory);
  std::mt19937 rng(2);
  const std::vector<TrainingItem> items = speaker.Corpus(3, 1, &rng);
  ModelSelectionOptions options;
  options.folds = 4;
  EXPECT_THROW(TrainWithModelSelection(items, inventory, TrainingOptions(), SynthesisOptions(),
                                       options, Meta(), nullptr, nullptr, nullptr),
               DataError);
}

}  // namespace
}  // namespace labial
