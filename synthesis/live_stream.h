#ifndef LABIAL_SYNTHESIS_LIVE_STREAM_H_
#define LABIAL_SYNTHESIS_LIVE_STREAM_H_

// The protocol of `labial live`: timed phones in as JSON lines, frames out as JSON lines as soon
// as they become due, through the incremental synthesizer (synthesis/incremental.h).
//
// In, one object per line (blank lines are skipped):
//   {"phone": "p", "start": 0.25, "end": 0.33}     a phoneme of the language's inventory, or "_"
//                                                   for a pause; times in s, in order
//   {"end_of_input": true}                          the last line: every frame becomes final
// Out, one object per frame:
//   {"time_s": 0.25, "LA": 11.2, "PR": -0.4, "ST": 1.3, "JA": 8.1, "final": false}
// A frame is written as soon as the phones known reach its time. Written before its phrase is
// complete (before the phones reach the next phrase-boundary pause), it is provisional
// ("final": false) and is written again, with "final": true, once its phrase is complete; a frame
// already final when first due is written once. Every final frame equals the offline synthesis
// (`labial synth`) of the same phones exactly, time_s included. Numbers are written in their
// shortest form that reads back to the same double; an unavailable parameter is null.
//
//   LiveStream live(synthesizer, inventory);
//   for each line: live.ReadLine(line, n);   // after a batch of lines:
//   live.WriteDue(&out);                      // then write `out` and flush

#include <cstddef>
#include <string>
#include <string_view>

#include "core/phonetics/inventory.h"
#include "synthesis/incremental.h"
#include "synthesis/synthesizer.h"

namespace labial {

// The synthesizer and the inventory are NOT owned and must outlive the stream. Not thread-safe.
class LiveStream {
 public:
  LiveStream(const Synthesizer& synthesizer, const Inventory& inventory);

  // Reads one input line (`line_number` from 1, for errors). Throws DataError naming `source`,
  // the line and what was expected: not JSON, not one of the two objects, a phone unknown to the
  // inventory, times that are not an interval or start before the previous phone ends, a line
  // after end_of_input.
  void ReadLine(std::string_view line, std::size_t line_number);
  // The frames due since the last call, as JSON lines appended to *out. Returns how many.
  std::size_t WriteDue(std::string* out);

  bool ended() const { return ended_; }
  std::size_t final_frames() const { return final_frames_; }
  std::size_t provisional_frames() const { return provisional_frames_; }
  void set_source(std::string source) { source_ = std::move(source); }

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
