#ifndef LABIAL_SYNTHESIS_LIVE_STREAM_H_
#define LABIAL_SYNTHESIS_LIVE_STREAM_H_

// The protocol of `labial live`: timed phones in as JSON lines, frames out as JSON lines as soon
// as they become due, through the incremental synthesizer (synthesis/incremental.h), each
// parameter by the model `labial synth --model` gives it (paper, dominance, window, or auto: the
// reference set's choice per parameter).
//
// In, one object per line (blank lines are skipped):
//   {"phone": "p", "start": 0.25, "end": 0.33}     a phoneme of the language's inventory, or "_"
//                                                   for a pause; times in s, in order (a phone
//                                                   may start at most 1 us before the previous
//                                                   one ends, and not end before it)
//   {"end_of_input": true}                          the last line: every frame becomes final
// Out, one object per frame:
//   {"time_s": 0.25, "LA": 11.2, "PR": -0.4, "ST": 1.3, "JA": 8.1, "final": false}
// A frame is written as soon as the phones known reach its time. Written before the phones it
// needs are all known, it is provisional ("final": false), computed from the phones known, and
// is written again, with "final": true, once no later phone can change it; a frame already final
// when first due is written once. When that is depends on the models (IncrementalSynthesizer):
// the paper's model needs the frame's phrase complete (the phones reach the next
// phrase-boundary pause); the dominance model needs the phones up to its reach (0.6 s) after
// the frame, the window model up to its window (K + L steps, 0.1 to 0.3 s). end_of_input makes
// every frame final. Every final frame equals the offline synthesis (`labial synth --model M`) of
// the same phones exactly, time_s included. Numbers are written in their shortest form that reads
// back to the same double; an unavailable parameter is null. The frames of one WriteDue are in
// time order: first those that became final, then the new provisional ones.
//
//   LiveStream live(synthesizer, inventory, ModelRequest::kAuto);
//   for each line: live.ReadLine(line, n);   // after a batch of lines:
//   live.WriteDue(&out);                      // then write `out` and flush

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "core/phonetics/inventory.h"
#include "synthesis/incremental.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"

namespace labial {

// The synthesizer and the inventory are NOT owned and must outlive the stream. Not thread-safe.
class LiveStream {
 public:
  // Throws UsageError when the reference set holds no model that `request` names.
  LiveStream(const Synthesizer& synthesizer, const Inventory& inventory,
             ModelRequest request = ModelRequest::kAuto);

  // Reads one input line (`line_number` from 1, for errors). Throws DataError naming `source`,
  // the line and what was expected: not JSON, not one of the two objects, a phone unknown to the
  // inventory, times that are not an interval, that start before the previous phone ends or end
  // before it, a line after end_of_input.
  void ReadLine(std::string_view line, std::size_t line_number);
  // The frames due since the last call, as JSON lines appended to *out. Returns how many.
  std::size_t WriteDue(std::string* out);

  bool ended() const { return ended_; }
  std::size_t final_frames() const { return final_frames_; }
  std::size_t provisional_frames() const { return provisional_frames_; }
  void set_source(std::string source) { source_ = std::move(source); }
  // The models of each parameter and their weights.
  const ModelMix& models() const { return incremental_.models(); }

 private:
  const Inventory& inventory_;
  IncrementalSynthesizer incremental_;
  std::string source_ = "stdin";
  bool ended_ = false;
  double last_end_s_ = -1e300;
  std::size_t final_frames_ = 0;
  std::size_t provisional_frames_ = 0;
};

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_LIVE_STREAM_H_
