#ifndef LABIAL_SYNTHESIS_INCREMENTAL_H_
#define LABIAL_SYNTHESIS_INCREMENTAL_H_

#include <array>
#include <cstddef>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "synthesis/cohen_massaro.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "synthesis/window_model.h"

namespace labial {

// Incremental synthesis for a live talking head: phones arrive in order (from a TTS front end, a
// phone recogniser...), and the head asks for the trajectory up to its clock time t.
//
//   IncrementalSynthesizer live(synthesizer, inventory, ModelRequest::kAuto);
//   live.Push(phone);                 // as phones become known, with their times
//   ParamTracks chunk = live.EmitUntil(now);   // the frames since the last call, up to now
//
// Each parameter is synthesised by the model `labial synth --model` gives it (ModelPredictor::
// Resolve: the paper's, the dominance or the window model, or auto's choice per parameter), on
// the offline grid (first phone's start + k / rate), from the phones known at the time of the
// call. A frame is final (equal to the offline synthesis of the same phones, SynthesizeWithModel,
// bit for bit, whatever phones follow) when no phone pushed later can change it, for the model of
// each parameter:
//   - the paper's model: a frame at time tau depends on the sigmoids of its phrase (the amplitude
//     adaptation couples a phrase, the stretch between two phrase-boundary pauses,
//     SynthesisOptions::phrase_pause_s) and on spline knots within 2 knot spacings. So it is final
//     once the phones pushed reach the phrase-boundary pause after tau: tau before that pause's
//     anchor (its centre, or pause_reach_s into it) less 3 knot spacings;
//   - the dominance model: a frame at tau sums the dominance of every segment whose centre lies
//     within its window_s (0.6 s) of tau, pauses included: final once tau + window_s is before
//     the earliest centre a later phone can have (the last phone's end, less Push's 1 us
//     tolerance);
//   - the window model: a frame at tau reads the phones at tau + m step, |m| <= K + L: final once
//     tau + (K + L) step is before the earliest start a later phone can have.
// A frame is final when its four parameters are; after Finish() every frame is. FinalUntil() says
// up to when. Frames before that are provisional: computed from the phones known.
//
// Cost: each call synthesises only what can still change. The paper's model synthesises the
// phrases from the last one that still matters (the phrases before an earlier phrase-boundary
// pause are replaced by one pause: the sigmoids and the amplitude adaptation of a phrase or two)
// and evaluates its spline at the frames asked for only (Synthesizer::SynthesizeGridFrames); the
// other models predict the frames asked for from the phones within their reach
// (PredictFrames). The CPU per frame does not grow with the stream (but a phrase without a
// phrase-boundary pause is synthesised whole, as its adaptation couples it).
//
// The synthesizer and the inventory are NOT owned and must outlive this object. Not thread-safe.
class IncrementalSynthesizer {
 public:
  // Throws UsageError when the synthesizer's reference set holds no model that `request` names.
  IncrementalSynthesizer(const Synthesizer& synthesizer, const Inventory& inventory,
                         ModelRequest request = ModelRequest::kAuto);

  // Appends a phone. Throws DataError when it starts before the previous phone ends (by more than
  // 1 us), or after Finish().
  void Push(const Phone& phone);
  // No more phones: the whole pushed sequence is final.
  void Finish();

  // The frames after the last emitted one up to time t (output clock, inclusive), at the
  // synthesizer's rate. Empty (0 frames) when nothing new is due or no phoneme is known. Frames
  // beyond the end of the known phones are not emitted. They are never revised: those after
  // FinalUntil() may differ from the offline ones.
  ParamTracks EmitUntil(double t);

  // Frames at times below this are final (equal to the offline synthesis of any continuation).
  double FinalUntil() const;

  // For a live stream that writes every frame as soon as the phones known reach it, and writes it
  // again once it is final (labial live). `final_frames`: the frames that became final since the
  // last call, from grid index `first_final` (some of them were provisional before);
  // `provisional`: the frames after them up to the known phones' end not returned before, from
  // grid index `first_provisional`. Grid index k is at time phones().phones.front().start_s +
  // k / rate. Use either EmitUntil or Update on one object.
  struct LiveUpdate {
    ParamTracks final_frames;
    std::size_t first_final = 0;
    ParamTracks provisional;
    std::size_t first_provisional = 0;
  };
  LiveUpdate Update();
  // Time of the last emitted frame (-infinity before the first).
  double emitted_until() const { return emitted_until_; }
  const PhoneSequence& phones() const { return phones_; }
  // The models of each parameter and their weights.
  const ModelMix& models() const { return models_; }

 private:
  bool Uses(SynthesisModel model) const;
  // Grid frames the known phones reach (the offline grid's, once every phone is known).
  std::size_t KnownFrames() const;
  // The first grid frame not final (at or after FinalUntil()), at most `known`.
  std::size_t FinalFrames(std::size_t known) const;
  double PaperFinalUntil() const;
  // The earliest time (output clock) at which a phone pushed later can start.
  double EarliestNextStart() const;
  // Grid frames [a, a + na) into *first and [b, b + nb) into *second (a + na <= b when both are
  // asked), each parameter by its model, from the phones known.
  void Frames(std::size_t a, std::size_t na, std::size_t b, std::size_t nb, ParamTracks* first,
              ParamTracks* second) const;
  ParamTracks PaperFrames(std::size_t first, std::size_t count) const;
  // The scaled phones whose lip contact can bound frames in [from_s, to_s] (with a neighbour).
  PhoneSequence ContactPhones(double from_s, double to_s) const;
  // The scaled phones from the one that holds (window) or reaches (dominance) the time `t` on.
  PhoneSequence DominancePhones(double t) const;
  PhoneSequence WindowPhones(double t) const;
  // The phones that give the paper's frames at times >= t exactly as the whole sequence does,
  // with the phrases that end before t replaced by one pause from the first phone's start; false
  // when the whole sequence is needed.
  bool Tail(double t, PhoneSequence* tail) const;
  bool Constrains(const Phone& phone, LabialParam param) const;
  double GridTime(std::size_t k) const;

  const Synthesizer& synthesizer_;
  // The same synthesis, LA not stopped at lip contact: every model's frames are combined
  // virtually, then stopped at contact once (ModelPredictor::Predict's rule).
  Synthesizer virtual_paper_;
  const Inventory& inventory_;
  ModelMix models_;
  ModelPredictor predictor_;  // the dominance and window models, as offline synthesis has them
  double dominance_reach_s_ = 0.0;  // window_s
  double window_reach_s_ = 0.0;     // max (K + L) step over the parameters that use it
  int window_all_steps_ = 0;        // max K + L over every fitted parameter (what Predict reads)
  // How long before a phone's start lip contact may change a frame, s (ContactTiming), and how far
  // from a bilabial its contact may bound one.
  double contact_reach_s_ = 0.0;
  double contact_window_s_ = 0.0;
  PhoneSequence phones_;         // as pushed
  std::vector<Phone> scaled_;    // on the output clock (speech rate), for the other models
  std::vector<double> centres_;  // of scaled_
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::size_t first_phoneme_ = kNone;
  // Per parameter the first phone that constrains it (the paper's Tail).
  std::array<std::size_t, kNumLabialParams> first_constraining_{kNone, kNone, kNone, kNone};
  bool finished_ = false;
  std::size_t next_frame_ = 0;
  std::size_t final_next_ = 0;        // Update: first frame not yet returned as final
  std::size_t provisional_next_ = 0;  // Update: first frame not yet returned at all
  double emitted_until_;
};

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_INCREMENTAL_H_
