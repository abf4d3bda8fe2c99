#include "synthesis/model_choice.h"

#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "core/error.h"

namespace labial {

const char* ModelRequestName(ModelRequest request) {
  switch (request) {
    case ModelRequest::kPaper:
      return "paper";
    case ModelRequest::kDominance:
      return "dominance";
    case ModelRequest::kWindow:
      return "window";
    case ModelRequest::kAuto:
      return "auto";
  }
  return "?";
}

bool ParseModelRequest(const std::string& text, ModelRequest* request) {
  for (ModelRequest r : {ModelRequest::kPaper, ModelRequest::kDominance, ModelRequest::kWindow,
                         ModelRequest::kAuto}) {
    if (text == ModelRequestName(r)) {
      *request = r;
      return true;
    }
  }
  return false;
}

bool SingleModel(ModelRequest request, SynthesisModel* model) {
  switch (request) {
    case ModelRequest::kPaper:
      *model = SynthesisModel::kPaper;
      return true;
    case ModelRequest::kDominance:
      *model = SynthesisModel::kDominance;
      return true;
    case ModelRequest::kWindow:
      *model = SynthesisModel::kWindow;
      return true;
    case ModelRequest::kAuto:
      return false;
  }
  return false;
}

ModelPredictor::ModelPredictor(const ReferenceSet& set, const Inventory& inventory,
                               const SynthesisOptions& synthesis)
    : set_(set), inventory_(inventory), synthesis_(synthesis) {
  if (set.dominance.fitted) {
    dominance_ = std::make_unique<CohenMassaroModel>(CohenMassaroModel::FromData(set.dominance));
  }
  if (set.window.fitted) window_ = std::make_unique<WindowModel>(set.window, inventory);
}

bool ModelPredictor::Has(SynthesisModel model) const {
  switch (model) {
    case SynthesisModel::kPaper:
      return true;
    case SynthesisModel::kDominance:
      return dominance_ != nullptr;
    case SynthesisModel::kWindow:
      return window_ != nullptr;
  }
  return false;
}

ModelMix ModelPredictor::Resolve(ModelRequest request) const {
  SynthesisModel single;
  if (SingleModel(request, &single)) {
    if (!Has(single)) {
      throw UsageError(fmt::format(
          "--model {}: the reference set holds no {} model (trained by an older labial, or "
          "without it); retrain it with `labial train`",
          ModelRequestName(request), SynthesisModelName(single)));
    }
    return ModelMix::Single(single);
  }
  if (!set_.choice.decided) return ModelMix::Single(SynthesisModel::kPaper);
  ModelMix mix = set_.choice.mix;
  for (int p = 0; p < kNumLabialParams; ++p) {
    // A set read from a file holds every model its mix uses (ReadReferenceSet checks); one built
    // in memory without them falls back to the paper's model.
    bool held = true;
    for (SynthesisModel m : kAllSynthesisModels) held = held && (!mix.Uses(p, m) || Has(m));
    if (!held) {
      mix.weight[p] = {};
      mix.weight[p][static_cast<int>(SynthesisModel::kPaper)] = 1.0;
    }
  }
  return mix;
}

ParamTracks ModelPredictor::Predict(SynthesisModel model, const PhoneSequence& phones,
                                    double start_s, std::size_t num_frames, double rate_hz) const {
  return PredictFrames(model, phones, start_s, 0, num_frames, rate_hz);
}

ParamTracks ModelPredictor::PredictFrames(SynthesisModel model, const PhoneSequence& phones,
                                          double start_s, std::size_t first_frame,
                                          std::size_t num_frames, double rate_hz) const {
  ParamTracks tracks = VirtualFrames(model, phones, start_s, first_frame, num_frames, rate_hz);
  // On the model's clock: the paper's model applies the speech rate.
  ApplyLipContactOnGrid(
      set_.closure,
      model == SynthesisModel::kPaper ? ScalePhones(phones, synthesis_.speech_rate) : phones,
      inventory_, start_s, first_frame, &tracks);
  return tracks;
}

ParamTracks ModelPredictor::VirtualFrames(SynthesisModel model, const PhoneSequence& phones,
                                          double start_s, std::size_t first_frame,
                                          std::size_t num_frames, double rate_hz) const {
  switch (model) {
    case SynthesisModel::kPaper: {
      SynthesisOptions o = synthesis_;
      o.rate_hz = rate_hz;
      o.stop_at_lip_contact = false;
      return Synthesizer(set_, inventory_, o)
          .SynthesizeGridFrames(phones, start_s, first_frame, num_frames)
          .tracks;
    }
    case SynthesisModel::kDominance:
      if (dominance_ == nullptr) break;
      return dominance_->PredictFrames(phones, start_s, first_frame, num_frames, rate_hz);
    case SynthesisModel::kWindow:
      if (window_ == nullptr) break;
      return window_->PredictFrames(phones, start_s, first_frame, num_frames, rate_hz);
  }
  throw UsageError(fmt::format("the reference set holds no {} model", SynthesisModelName(model)));
}

ParamTracks ModelPredictor::Predict(ModelRequest request, const PhoneSequence& phones,
                                    double start_s, std::size_t num_frames, double rate_hz) const {
  const ModelMix mix = Resolve(request);
  std::array<ParamTracks, kNumSynthesisModels> tracks;
  std::array<const ParamTracks*, kNumSynthesisModels> pointers{};
  for (SynthesisModel m : kAllSynthesisModels) {
    if (!mix.Uses(m)) continue;
    const int mi = static_cast<int>(m);
    tracks[mi] = VirtualFrames(m, phones, start_s, 0, num_frames, rate_hz);
    pointers[mi] = &tracks[mi];
  }
  ParamTracks out = ComposeTracks(mix, pointers);
  ApplyLipContact(
      set_.closure,
      mix.Uses(SynthesisModel::kPaper) ? ScalePhones(phones, synthesis_.speech_rate) : phones,
      inventory_, &out);
  return out;
}

ParamTracks ComposeTracks(const ModelMix& mix,
                          const std::array<const ParamTracks*, kNumSynthesisModels>& tracks) {
  ParamTracks out;
  for (int p = 0; p < kNumLabialParams; ++p) {
    bool first = true;
    for (SynthesisModel m : kAllSynthesisModels) {
      if (!mix.Uses(p, m)) continue;
      const ParamTracks* t = tracks[static_cast<int>(m)];
      if (t == nullptr) throw UsageError("ComposeTracks: a chosen model's tracks are missing");
      if (out.values.size() == 0) {
        out.rate_hz = t->rate_hz;
        out.start_s = t->start_s;
        out.values = Eigen::MatrixXd::Constant(t->values.rows(), kNumLabialParams,
                                               std::numeric_limits<double>::quiet_NaN());
      }
      if (t->values.rows() != out.values.rows()) {
        throw UsageError("ComposeTracks: the models' tracks are on different grids");
      }
      const double w = mix.weight[p][static_cast<int>(m)];
      if (first) {
        out.available[p] = t->available[p];
        // Weight 1: the model's values exactly.
        out.values.col(p) = w == 1.0 ? Eigen::VectorXd(t->values.col(p)) : w * t->values.col(p);
        first = false;
      } else {
        out.available[p] = out.available[p] && t->available[p];
        out.values.col(p) += w * t->values.col(p);
      }
    }
    if (first) throw UsageError("ComposeTracks: a parameter has no model of weight above 0");
  }
  return out;
}

ParamTracks SynthesizeWithModel(const ModelPredictor& predictor, ModelRequest request,
                                const SynthesisOptions& options, const PhoneSequence& phones,
                                const SynthesisResult& paper, std::string* description) {
  const ModelMix mix = predictor.Resolve(request);
  if (description != nullptr) *description = mix.Describe();
  std::array<ParamTracks, kNumSynthesisModels> others;
  std::array<const ParamTracks*, kNumSynthesisModels> tracks{};
  const std::size_t n = paper.tracks.num_frames();
  const double start = paper.tracks.start_s, rate = paper.tracks.rate_hz;
  // The paper's tracks, at lip contact already, serve wherever they are not blended on LA
  // (contact touches LA only, and applying it twice is applying it once).
  const double paper_la = mix.weight[static_cast<int>(LabialParam::kLA)][0];
  if (paper_la > 0.0 && paper_la < 1.0) {
    others[0] = predictor.VirtualFrames(SynthesisModel::kPaper, phones, start, 0, n, rate);
    tracks[0] = &others[0];
  } else {
    tracks[0] = &paper.tracks;
  }
  const PhoneSequence scaled = ScalePhones(phones, options.speech_rate);
  for (SynthesisModel m : {SynthesisModel::kDominance, SynthesisModel::kWindow}) {
    const int mi = static_cast<int>(m);
    if (!mix.Uses(m)) continue;
    others[mi] = predictor.VirtualFrames(m, scaled, start, 0, n, rate);
    tracks[mi] = &others[mi];
  }
  ParamTracks out = ComposeTracks(mix, tracks);
  ApplyLipContact(predictor.closure(), scaled, predictor.inventory(), &out);
  return out;
}

}  // namespace labial
