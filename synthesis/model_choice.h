#ifndef LABIAL_SYNTHESIS_MODEL_CHOICE_H_
#define LABIAL_SYNTHESIS_MODEL_CHOICE_H_

// The three synthesis models of a reference set behind one interface, and `auto`: per parameter,
// the weighted sum of the models' predictions whose weights (on the simplex) gave the least
// cross-validated error on the training split (ReferenceSet::choice, fitted by `labial train`,
// synthesis/model_selection.h). Sets without the dominance or window model (older sets, format
// < 3) still synthesise with the paper's model, and auto is the paper's; in format-3 sets auto
// is one model per parameter.

#include <array>
#include <cstddef>
#include <memory>
#include <string>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/lip_contact.h"
#include "synthesis/synthesizer.h"
#include "synthesis/window_model.h"
#include "training/reference_set.h"

namespace labial {

// What `labial synth --model` asks for.
enum class ModelRequest { kPaper, kDominance, kWindow, kAuto };
// "paper", "dominance", "window", "auto".
const char* ModelRequestName(ModelRequest request);
bool ParseModelRequest(const std::string& text, ModelRequest* request);
// The single model a request names (kAuto has none: false).
bool SingleModel(ModelRequest request, SynthesisModel* model);

// The set's models, ready to predict. The reference set and the inventory are NOT owned and must
// outlive this object. Thread-safe (every method is const).
class ModelPredictor {
 public:
  // `synthesis` configures the paper's model (its rate_hz is replaced by each call's rate).
  ModelPredictor(const ReferenceSet& set, const Inventory& inventory,
                 const SynthesisOptions& synthesis = {});

  bool Has(SynthesisModel model) const;
  // The speaker's closure, where every model's LA stops (ReferenceSet::closure).
  const ClosureMeasure& closure() const { return set_.closure; }
  const Inventory& inventory() const { return inventory_; }
  // The models of each parameter under `request`, with their weights: a single model with weight
  // 1, or auto's mix (the set's ModelChoice; the paper's model where none was decided). Throws
  // UsageError naming the model when the set does not hold it.
  ModelMix Resolve(ModelRequest request) const;

  // One model on the grid start_s + k / rate_hz, k < num_frames (the phones' times as given:
  // SynthesisOptions::speech_rate is applied by the paper's model only; ScalePhones for the
  // others). Throws UsageError when the set does not hold the model, DataError for bad phones.
  ParamTracks Predict(SynthesisModel model, const PhoneSequence& phones, double start_s,
                      std::size_t num_frames, double rate_hz) const;
  // Frames first_frame .. first_frame + num_frames - 1 of that grid, the values Predict gives
  // them bit for bit, at the cost of those frames (the live stream, synthesis/incremental.h).
  // Every model's LA meets lip contact: ApplyLipContact of VirtualFrames.
  ParamTracks PredictFrames(SynthesisModel model, const PhoneSequence& phones, double start_s,
                            std::size_t first_frame, std::size_t num_frames, double rate_hz) const;
  // The same frames with LA not stopped at lip contact (the model's virtual trajectory, whose
  // closures aim beyond contact): what auto's blends combine, stopping the sum at contact once.
  ParamTracks VirtualFrames(SynthesisModel model, const PhoneSequence& phones, double start_s,
                            std::size_t first_frame, std::size_t num_frames, double rate_hz) const;
  // The request's tracks: each parameter the weighted sum of its resolved models' virtual values,
  // LA then at lip contact (ApplyLipContact) (for a single model: PredictFrames' values exactly).
  ParamTracks Predict(ModelRequest request, const PhoneSequence& phones, double start_s,
                      std::size_t num_frames, double rate_hz) const;

 private:
  const ReferenceSet& set_;
  const Inventory& inventory_;
  SynthesisOptions synthesis_;
  std::unique_ptr<CohenMassaroModel> dominance_;
  std::unique_ptr<WindowModel> window_;
};

// Each parameter's column: the weighted sum of its models' columns (tracks[SynthesisModel], same
// grid; a model of weight 0 is not read, one of weight 1 alone is copied exactly). Nothing is
// stopped at lip contact here: give virtual tracks and apply contact to the result
// (ApplyLipContact).
ParamTracks ComposeTracks(const ModelMix& mix,
                          const std::array<const ParamTracks*, kNumSynthesisModels>& tracks);

// What `labial synth --model` writes: the tracks of `request` (ModelPredictor::Predict's rule), on
// the grid of the paper's synthesis `paper` of `phones` (the paper's tracks as they are where that
// model is used alone, or virtually again where LA blends it; the others predicted with the phones
// scaled by the speech rate, as the paper's model scales them). `description` (may be null)
// receives the mix's Describe().
ParamTracks SynthesizeWithModel(const ModelPredictor& predictor, ModelRequest request,
                                const SynthesisOptions& options, const PhoneSequence& phones,
                                const SynthesisResult& paper, std::string* description);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_MODEL_CHOICE_H_
