#ifndef LABIAL_SYNTHESIS_INCREMENTAL_H_
#define LABIAL_SYNTHESIS_INCREMENTAL_H_

#include <cstddef>
#include <string>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "synthesis/synthesizer.h"

namespace labial {

// Incremental synthesis for a live talking head: phones arrive in order (from a TTS front end, a
// phone recogniser...), and the head asks for the trajectory up to its clock time t.
//
//   IncrementalSynthesizer live(synthesizer, "fr");
//   live.Push(phone);                 // as phones become known, with their times
//   ParamTracks chunk = live.EmitUntil(now);   // the frames since the last call, up to now
//
// Every emitted frame lies on the offline grid (first phone's start + k / rate) and is computed
// from the phones known at the time of the call. A frame at time tau depends on the sigmoids of
// its phrase (the amplitude adaptation couples a phrase, the stretch between two phrase-boundary
// pauses, SynthesisOptions::phrase_pause_s) and on spline knots within 2 knot spacings. So once
// the phones pushed reach the phrase-boundary pause that follows tau (or Finish() was called),
// the frame equals the offline Synthesize() one exactly; FinalUntil() says up to when that holds.
// Before that, frames are provisional: computed with the phrase known so far, never revised.
//
// The synthesizer is NOT owned and must outlive this object. Not thread-safe.
class IncrementalSynthesizer {
 public:
  IncrementalSynthesizer(const Synthesizer& synthesizer, std::string language);
  // With the synthesizer's inventory (NOT owned, must outlive this object), Update synthesises
  // only the phrases that still matter.
  IncrementalSynthesizer(const Synthesizer& synthesizer, const Inventory& inventory);

  // Appends a phone. Throws DataError when it starts before the previous phone ends, or after
  // Finish().
  void Push(const Phone& phone);
  // No more phones: the whole pushed sequence is final.
  void Finish();

  // The frames after the last emitted one up to time t (output clock, inclusive), at the
  // synthesizer's rate. Empty (0 frames) when nothing new is due or no phone is known. Frames
  // beyond the end of the known phones are not emitted.
  ParamTracks EmitUntil(double t);

  // Frames at times below this are final (equal to the offline synthesis of any continuation).
  double FinalUntil() const;

  // For a live stream that writes every frame as soon as the phones known reach it, and writes it
  // again once it is final (labial live): one synthesis of the phones known, from the last phrase
  // that still matters (the frames after a phrase-boundary pause do not depend on the phones
  // before it, so the phrases before it are replaced by one pause: the work per call stays that
  // of a phrase or two, however long the stream). `final_frames`: the
  // frames that became final since the last call, from grid index `first_final` (some of them
  // were provisional before); `provisional`: the frames after them up to the known phones' end not
  // returned before, from grid index `first_provisional`. Grid index k is at time
  // phones().phones.front().start_s + k / rate. Use either EmitUntil or Update on one object.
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

 private:
  // The phones that give the frames at times >= t exactly as the whole sequence does, with the
  // phrases that end before t replaced by one pause from the first phone's start; false when the
  // whole sequence is needed.
  bool Tail(double t, PhoneSequence* tail) const;
  bool Constrains(const Phone& phone, LabialParam param) const;

  const Synthesizer& synthesizer_;
  const Inventory* inventory_ = nullptr;
  PhoneSequence phones_;
  bool finished_ = false;
  std::size_t next_frame_ = 0;
  std::size_t final_next_ = 0;        // Update: first frame not yet returned as final
  std::size_t provisional_next_ = 0;  // Update: first frame not yet returned at all
  double emitted_until_;
};

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_INCREMENTAL_H_
