#ifndef LABIAL_SYNTHESIS_WINDOW_MODEL_H_
#define LABIAL_SYNTHESIS_WINDOW_MODEL_H_

// A data-driven anchor: sliding-window regression from windows of phonetic features to windows of
// parameter values, the overlapping predictions averaged (Kim et al. 2015; Taylor et al. 2017,
// with ridge regression in place of their network: minutes of data, not hours; see
// ../shared/reference/speaker_models.md).
//
// At a time t, the input is the phonetic features (WindowFeatures: from the inventory, plus the
// position within the phone and its duration) at t + j step for j = -K..K, concatenated, and a
// constant; the output is the parameter's values at t + l step for l = -L..L, one ridge regression
// per output column. The value at t is the mean of the 2L + 1 windows that cover it:
//   y(t) = (1 / (2L + 1)) sum_l [x(t - l step)^T 1] W.col(l + L),
// clamped to the parameter's training range. Defined at any t (the features of a time outside
// the phones are a pause's), so the model runs on any grid at any rate.
//
// Training, per speaker on the training items: K, L and the ridge lambda of each parameter are
// chosen by cross-validation over folds of the items (the held-out sentences of
// synthesis/model_selection.h); the features' Gram matrix and their products with the targets are
// accumulated once per fold, so every fold's training set is the total minus the fold, and every
// candidate K is a sub-block of the largest. Lambda is per training frame: the normal equations
// are (X^T X / n + lambda I) W = X^T Y / n, the intercept unpenalised.

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "training/reference_set.h"
#include "training/training.h"

namespace labial {

struct WindowModelOptions {
  // Spacing of the window's frames, s (> 0).
  double step_s = 0.025;
  // Candidates for K (input frames on each side) and L (output frames on each side), >= 0, and
  // for lambda (> 0). Each parameter takes the combination of least held-out RMSE; without folds,
  // the first K (the smallest set) and the middle L and lambda.
  std::vector<int> context_steps = {4, 8};
  std::vector<int> output_steps = {0, 2, 4};
  std::vector<double> ridge = {1e-5, 1e-4, 1e-3};
  // Training samples at every n-th frame of the items (>= 1); held-out errors on every frame.
  int frame_stride = 2;
  // Threads for the folds (0: one per core); the result is the same for any number.
  int threads = 0;
  bool Check() const;
  // Every option that can change the model (threads cannot), "name" -> value text.
  std::map<std::string, std::string> ToMap() const;
};

// The phonetic features of one time: pause; class (vowel, semivowel, consonant); place and manner
// (one-hot, from the inventory); voiced; a vowel's openness (close 0 .. open 1) and backness
// (front 0 .. back 1); rounded, unrounded; nasal; the position within the phone (0 .. 1) and the
// phone's duration (in 0.1 s, at most 3); then the phoneme itself, one-hot over the inventory
// (a linear model needs it to give each phoneme its own shape; the shared features carry what
// phonemes have in common, and ridge shrinks towards them).
class WindowFeatures {
 public:
  // What the features of a time depend on: the phoneme (its index in the inventory, or the
  // inventory's size for a pause), the position within the phone and its duration.
  struct Cell {
    int code = 0;
    double position = 0.5;
    double duration = 3.0;
  };
  // "pause", ..., "duration", "phoneme=a", ...
  std::vector<std::string> Names() const;
  int Size() const { return static_cast<int>(static_.cols()); }
  static constexpr int kPosition = 30;  // index of the position feature
  static constexpr int kDuration = 31;  // index of the duration feature

  // The inventory is NOT owned and must outlive this object.
  explicit WindowFeatures(const Inventory& inventory);
  // The cell at t of `phones` (sorted, non-overlapping; a time outside every phone is a pause).
  // Throws DataError for a symbol that is not in the inventory.
  Cell At(const std::vector<Phone>& phones, double t) const;
  // codes x Size(): each code's features, position and duration 0.
  const Eigen::MatrixXd& Static() const { return static_; }
  int PauseCode() const { return static_cast<int>(static_.rows()) - 1; }

 private:
  const Inventory& inventory_;
  Eigen::MatrixXd static_;
};

// One combination tried, with its held-out figures per parameter.
struct WindowCandidate {
  int context_steps = 0;
  int output_steps = 0;
  double ridge = 0.0;
  std::array<double, kNumLabialParams> sse_mm2{};  // pooled over the held-out frames
  std::array<std::size_t, kNumLabialParams> frames{};
  std::string Name() const;  // "K 6, L 2, lambda 0.001"
};

struct WindowModelSummary {
  int folds = 0;             // 0: no cross-validation (first K, middle L and lambda)
  std::size_t samples = 0;   // training windows of the final fit
  std::size_t features = 0;  // inputs of the largest window
  std::vector<WindowCandidate> candidates;
  std::array<std::size_t, kNumLabialParams> chosen{};  // index into candidates
  double time_s = 0.0;
  // The chosen candidate's pooled held-out RMSE of parameter p, mm (NaN without folds).
  double HeldOutRmseMm(int p) const;
  std::string BriefReport() const;
};

// Fits the model on `items`. `fold_of[i]` is the fold in which items[i] is held out (0 ..
// folds - 1) or -1 (always trained on); with folds >= 2, K, L and lambda are chosen per parameter
// by the pooled held-out error, then the model is refitted on every item. A parameter is modelled
// when every item with frames has it. With `held_out` (and folds >= 2), (*held_out)[i] is item
// i's prediction by the model trained without its fold, at each parameter's chosen K, L and
// lambda, on the item's own grid (what the chosen candidate's held-out error was measured on; the
// stacking of auto, synthesis/model_selection.h; LA not stopped at lip contact); empty for an item
// never held out. `fold_contact_mm`, empty or one per fold: the speaker's closure measured on
// each fold's training items, where the held-out LA stops before its error is counted, as
// synthesis stops every model's LA at lip contact (NaN: not stopped). Throws UsageError for
// invalid options, fold numbers or contacts, DataError when no item gives a training window.
WindowModelData FitWindowModel(const std::vector<const TrainingItem*>& items,
                               const std::vector<int>& fold_of, int folds,
                               const Inventory& inventory, const WindowModelOptions& options,
                               WindowModelSummary* summary = nullptr,
                               std::vector<ParamTracks>* held_out = nullptr,
                               const std::vector<double>& fold_contact_mm = {});

// The folds FitWindowModel and the model selection use: the items' sentences (category sentence,
// with phonemes and frames) sorted by id and dealt round-robin into `folds`; other items -1. With
// fewer sentences than folds, every item with phonemes and frames is dealt so instead; with fewer
// such items than folds, all -1.
std::vector<int> ItemFolds(const std::vector<const TrainingItem*>& items, int folds);

// The fitted model, ready to predict. Keeps a copy of the data; the inventory is NOT owned and
// must outlive the model. Thread-safe.
class WindowModel {
 public:
  // Throws DataError when `data` is not fitted or its feature names are not this labial's and
  // this inventory's.
  WindowModel(const WindowModelData& data, const Inventory& inventory);

  // Predicted tracks of `phones` on the grid start_s + k / rate_hz, k < num_frames (parameters
  // without a fitted model are unavailable).
  ParamTracks Predict(const PhoneSequence& phones, double start_s, std::size_t num_frames,
                      double rate_hz) const;
  // Frames first_frame .. first_frame + num_frames - 1 of that grid, the values Predict gives
  // them bit for bit (start_s of the result: the first one's time), at the cost of those frames
  // (the live stream, synthesis/incremental.h).
  ParamTracks PredictFrames(const PhoneSequence& phones, double start_s, std::size_t first_frame,
                            std::size_t num_frames, double rate_hz) const;

 private:
  WindowModelData data_;
  WindowFeatures features_;
  // Per parameter the averaged window as one filter: filters_[p](m + K + L, f) weighs feature f
  // at t + m step, m = -(K + L) .. K + L; bias_[p] the mean intercept.
  std::array<Eigen::MatrixXd, kNumLabialParams> filters_;
  // filters_[p] applied to every static feature row, once (FilterValue's lookup table).
  std::array<Eigen::MatrixXd, kNumLabialParams> tables_;
  std::array<double, kNumLabialParams> bias_{};
};

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_WINDOW_MODEL_H_
