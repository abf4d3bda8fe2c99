#ifndef LABIAL_SYNTHESIS_MODEL_SELECTION_H_
#define LABIAL_SYNTHESIS_MODEL_SELECTION_H_

// Model selection by cross-validation INSIDE the training split: the choices that training and
// synthesis leave open (which neutral phonemes the speaker's data make constraining: the adopt
// threshold of each parameter; the weights of Eq. 2's paradigmatic terms) are made on held-out
// folds of the training items, never on the test split.
//
// The training items' sentences are dealt round-robin (sorted by id) into `folds` folds. For each
// fold and each adopt candidate, a reference set is trained on every other training item (all the
// logatoms and isolated vowels, the other folds' sentences); the fold's sentences are synthesised
// with it under each synthesis candidate, on their measured grids, and the errors pooled per
// parameter. Each parameter takes the (adopt, synthesis) pair of least pooled RMSE (% of the
// parameter's range over the training items): synthesis treats the parameters independently, and
// so does training except that ST follows the phonemes that constrain PR (ST-on-PR), which the
// selection does not model. The final set is then trained on every training item with the chosen
// adopt thresholds, and carries the chosen synthesis settings (ReferenceSet::synthesis). With
// other_models, the dominance and window models are fitted too, and auto's weights are fitted to
// the three models' held-out predictions on the same folds (ModelSelectionOptions::other_models).

#include <array>
#include <cstddef>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/phonetics/inventory.h"
#include "core/progress.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/synthesizer.h"
#include "synthesis/window_model.h"
#include "training/reference_set.h"
#include "training/training.h"

namespace labial {

struct ModelSelectionOptions {
  // Folds of the training sentences (>= 2).
  int folds = 4;
  // Candidate adopt thresholds, % of range (each >= 0; the release threshold is raised to the
  // largest). Empty: the training options' threshold is kept.
  std::vector<double> adopt_spread_percent = {5.0, 10.0, 15.0, 20.0};
  // Candidate Eq. 2 settings, every combination tried: scales of the paradigmatic weights (a2, a3
  // of vowels and resistant consonants; >= 0), the stiffness that keeps each sigmoid at its
  // recorded amplitude (the ridge weight, >= 0), and the vowels' paradigmatic targets (false: the
  // isolated-vowel means, as the paper; true: the vowels' means in the training contexts). Empty:
  // synthesis's own setting.
  std::vector<double> paradigmatic_scale = {0.5, 1.0};
  std::vector<double> stiffness = {0.01, 0.3, 1.0, 3.0};
  std::vector<bool> context_vowel_targets = {false, true};
  // Candidate junctions, every combination tried: weights of the incoming sigmoid at the node
  // (SynthesisOptions::junction_incoming_weight; each in [0, 1]) and cross-fade widths
  // (SynthesisOptions::junction_blend; each in [0, 2]). Empty: synthesis's own. The width is not
  // chosen by default: widths 1 and 2 lowered the paper's RMSE on 10 of the 12 runs of three
  // speaker models (70 training sentences each) by 0.02 to 0.13 points, but raised it on the
  // demo's 4-sentence folds by 0.05 and 0.34 (training/REFSET.md, "Model selection").
  std::vector<double> junction_incoming_weight = {0.5, 0.75, 0.9, 1.0};
  std::vector<double> junction_blend = {1.0};
  // Candidate re-levellings of the junctions (SynthesisOptions::junction_relevel; each in
  // [0, 1]), with every weight and width.
  std::vector<double> junction_relevel = {0.0, 0.5, 1.0};
  // Threads for the folds' trainings and syntheses (0: one per core); the result is the same for
  // any number.
  int threads = 0;
  // The other two models (ReferenceSet::dominance, ::window) fitted beside the paper's, on the
  // same folds, and auto's weights (ReferenceSet::choice): per parameter, the convex combination
  // of the three models' held-out predictions (the paper's model at its best candidate) of least
  // pooled squared error (stacking; ties go to fewer models, then to the paper's).
  bool other_models = true;
  // At most 4000 training frames per parameter for the dominance fits (5 of them: one per fold
  // and the final one), half the evaluation's default: the training time.
  CohenMassaroOptions dominance = [] {
    CohenMassaroOptions o;
    o.max_frames = 4000;
    return o;
  }();
  WindowModelOptions window;
  // Auto's LA weights hold, on the held-out sentences, as many bilabials within this of the
  // closure (mm, > 0; the evaluation's closure tolerance) as the best of the candidates does,
  // before they minimise the error.
  double closure_tolerance_mm = 1.0;
  // The contact's margin (ContactTiming::margin_s), chosen on the held-out sentences: the least
  // of 0, step, 2 step, ... max_contact_margin_s at which the paper's model holds at least this
  // share (in [0, 1]; 0: no margin) of the closed frames, those whose measured LA is within
  // ContactTiming::kContactMm of the fold's closure, within closure_tolerance_mm of it (the
  // evaluation's "closed frames held"), with confidence: the share less closed_frames_z standard
  // errors over the sentences (1.645: one-sided 95 %; sets of sentences of one speaker differ by
  // points); no margin where none reaches it. A closure shown open is the error a viewer sees; a
  // contact held a few ms longer costs a little squared error (ChooseContactMargin).
  double closed_frames_target = 0.95;
  double closed_frames_z = 1.645;
  double max_contact_margin_s = 0.015;
  double contact_margin_step_s = 0.001;
  bool Check() const;
  // Every option that can change the choice, one "name" -> "value" each (threads cannot): the
  // selection's part of a training run's fingerprint.
  std::map<std::string, std::string> ToMap() const;
};

// One candidate's cross-validated figures.
struct SelectionCandidate {
  double adopt_spread_percent = 0.0;
  double paradigmatic_scale = 1.0;
  double stiffness = 0.01;
  bool context_vowel_targets = false;
  double junction_incoming_weight = 0.5;
  double junction_blend = 1.0;
  double junction_relevel = 0.0;
  std::array<double, kNumLabialParams> rmse_percent{};  // pooled over the held-out sentences
  // "adopt 10 %, paradigmatic scale 1, stiffness 0.3, isolated vowel targets, junction 0.9
  // blend 2 relevel 1".
  std::string Name() const;
};

struct ModelSelectionSummary {
  int folds = 0;
  std::size_t held_out_items = 0;  // training sentences, each held out once
  std::vector<SelectionCandidate> candidates;
  // Per parameter: the index of the chosen candidate, and the best held-out RMSE without the
  // amplitude adaptation (the ablation, for comparison).
  std::array<std::size_t, kNumLabialParams> chosen{};
  std::array<double, kNumLabialParams> no_adaptation_rmse_percent{};
  // The three models' pooled held-out RMSE (% of range) per parameter (ReferenceSet::choice).
  ModelChoice choice;
  WindowModelSummary window;
  // The contact's margin chosen, s, and at each candidate the paper's model's held-out share of
  // closed frames held and its lower confidence bound (NaN: no closed frame held out).
  double contact_margin_s = 0.0;
  std::vector<double> contact_margin_candidates_s, closed_frames_held, closed_frames_lower_bound;
  double time_s = 0.0;
  std::string BriefReport() const;
};

// The training sentences the selection would hold out (items of category sentence, with phonemes
// and frames, in the training split when training.train_split_only).
std::size_t NumSelectionSentences(const std::vector<TrainingItem>& items,
                                  const TrainingOptions& training);

// Cross-validates and trains the final reference set (see the top of this file). `training` gives
// every other training option; `synthesis` the synthesis options the candidates vary. Throws
// DataError when fewer than `folds` training sentences are given (nothing to hold out),
// UsageError for invalid options.
ReferenceSet TrainWithModelSelection(const std::vector<TrainingItem>& items,
                                     const Inventory& inventory, const TrainingOptions& training,
                                     const SynthesisOptions& synthesis,
                                     const ModelSelectionOptions& options,
                                     const ReferenceSetMetadata& metadata, Progress* progress,
                                     TrainingSummary* training_summary,
                                     ModelSelectionSummary* summary);

// One held-out sentence for the contact's margin: its measured tracks and phones, the models'
// virtual predictions on its grid (LA not at lip contact), and its fold's closure, with the
// contact timing measured on the fold's training items.
struct MarginItem {
  const ParamTracks* measured = nullptr;
  const PhoneSequence* phones = nullptr;
  const ClosureMeasure* closure = nullptr;
  std::vector<const ParamTracks*> predicted;
};

// What makes a frame closed and held, and the share to reach.
struct ClosedFrameRule {
  double closed_mm = ContactTiming::kContactMm;  // measured LA within this of the closure
  double tolerance_mm = 1.0;                     // held: predicted within this of it
  double target = 0.95;                          // the share to reach, in [0, 1]
  double z = 1.645;  // standard errors below the share that must still reach it (0: the share)
};

struct MarginChoice {
  double margin_s = 0.0;
  // Per candidate: the least over the models of the pooled share of closed frames held, and of
  // its lower bound, share - z * its standard error as a ratio estimate over the items (the
  // model of the least bound's share); NaN without a closed frame.
  std::vector<double> held, lower_bound;
};

// The contact's margin (ContactTiming::margin_s): the least of `candidates` (ascending, >= 0)
// at which every model's lower bound reaches the target. A closed frame has measured LA within
// rule.closed_mm of its item's closure; it is held when the prediction, at lip contact with that
// margin (ApplyLipContact's rule), is within rule.tolerance_mm of it. Without such a candidate
// (or a closed frame), 0.
MarginChoice ChooseContactMargin(const std::vector<MarginItem>& items, const Inventory& inventory,
                                 const std::vector<double>& candidates,
                                 const ClosedFrameRule& rule);

// One held-out frame of one parameter, for auto's weights: the models' virtual predictions (LA
// not at lip contact; the first k entries used), the measured value, and where the blend meets
// contact (the fold's closure for LA; NaN: nowhere) with the most it may open there
// (ContactBounds::Opening of the fold's contact timing; +infinity: unbounded).
struct StackFrame {
  std::array<double, kNumSynthesisModels> x{};
  double y = 0.0;
  double contact = std::numeric_limits<double>::quiet_NaN();
  double opening = std::numeric_limits<double>::infinity();
};

// A held-out bilabial (a phoneme whose prior LA target is a closure): its frames, [begin, end) in
// the parameter's StackFrame list (all with the same contact).
struct StackClosure {
  std::size_t begin = 0, end = 0;
};

// Auto's weights of one parameter over k <= kNumSynthesisModels models: on the simplex, the best
// for the blend Stop(x . w), Stop(v) = ContactValue(v, contact, opening) (lip_contact.h: v
// between contact and contact + opening): most bilabials whose lowest stopped value is within
// `tolerance` of contact (closure is salient: a blend must not open lips that one of its models
// closes), then least sum of (Stop(x . w) - y)^2. Without a contact (PR, ST, JA) it is the least
// squares over the simplex, exact (SimplexLeastSquares). With one (LA), frames whose blend is
// bounded have an error the weights do not change, locally: the least squares is solved again
// without them until that set no longer changes (at most 20 times); these, the k single models
// and the simplex grid of step 1/20 are the candidates. So the result is never worse, on these
// frames, than the best single model (also at contact).
Eigen::VectorXd FitStackWeights(const std::vector<StackFrame>& frames,
                                const std::vector<StackClosure>& closures, double tolerance,
                                Eigen::Index k);

// The other two models without cross-validation (the window model's first K, middle L and lambda)
// and an undecided choice (auto = paper), for a set trained without selection (its closure is
// measured by TrainReferenceSet). Items of
// the test split are skipped when training.train_split_only.
void FitOtherModels(const std::vector<TrainingItem>& items, const Inventory& inventory,
                    const TrainingOptions& training, const ModelSelectionOptions& options,
                    ReferenceSet* set);

// What `labial train` and `labial run` do: TrainWithModelSelection when the items hold at least
// `options.folds` training sentences, else (too few to hold out, said in the log) TrainReferenceSet
// with the training options as given and FitOtherModels (with options.other_models). Returns
// whether the selection ran (*summary is filled then).
bool TrainSelectingModelWhenPossible(const std::vector<TrainingItem>& items,
                                     const Inventory& inventory, const TrainingOptions& training,
                                     const SynthesisOptions& synthesis,
                                     const ModelSelectionOptions& options,
                                     const ReferenceSetMetadata& metadata, Progress* progress,
                                     ReferenceSet* set, TrainingSummary* training_summary,
                                     ModelSelectionSummary* summary);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_MODEL_SELECTION_H_
