#include "synthesis/incremental.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"

namespace labial {

IncrementalSynthesizer::IncrementalSynthesizer(const Synthesizer& synthesizer, std::string language)
    : synthesizer_(synthesizer), emitted_until_(-std::numeric_limits<double>::infinity()) {
  phones_.language = std::move(language);
}

void IncrementalSynthesizer::Push(const Phone& phone) {
  if (finished_) throw DataError("incremental synthesis: phone pushed after Finish()");
  if (!phones_.phones.empty() && phone.start_s < phones_.phones.back().end_s - 1e-6) {
    throw DataError("", fmt::format("phone {}", phones_.phones.size()),
                    "starts before the previous phone ends");
  }
  phones_.phones.push_back(phone);
}

void IncrementalSynthesizer::Finish() { finished_ = true; }

double IncrementalSynthesizer::FinalUntil() const {
  const std::vector<Phone>& ph = phones_.phones;
  if (ph.empty()) return -std::numeric_limits<double>::infinity();
  const SynthesisOptions& o = synthesizer_.options();
  const double origin = ph.front().start_s;
  auto out = [&](double t) { return origin + (t - origin) / o.speech_rate; };
  if (finished_) return std::numeric_limits<double>::infinity();
  // The last phrase-boundary pause known: everything before its anchor as a pause between
  // phrases (its centre, or pause_reach_s into it for a long pause; less the spline's support) is
  // decided, whatever follows.
  for (std::size_t k = ph.size(); k-- > 0;) {
    if (ph[k].pause && ph[k].duration_s() >= o.phrase_pause_s) {
      const double anchor = std::min(out(0.5 * (ph[k].start_s + ph[k].end_s)),
                                     out(ph[k].start_s) + synthesizer_.pause_reach_s());
      return anchor - 3.0 * o.knot_spacing_s;
    }
  }
  return -std::numeric_limits<double>::infinity();
}

ParamTracks IncrementalSynthesizer::EmitUntil(double t) {
  ParamTracks chunk;
  const SynthesisOptions& o = synthesizer_.options();
  chunk.rate_hz = o.rate_hz;
  chunk.values.resize(0, kNumLabialParams);
  const std::vector<Phone>& ph = phones_.phones;
  bool any_phoneme = false;
  for (const Phone& p : ph) any_phoneme = any_phoneme || !p.pause;
  if (!any_phoneme) return chunk;
  const double origin = ph.front().start_s;
  const double known_end = origin + (ph.back().end_s - origin) / o.speech_rate;
  const double until = std::min(t, known_end);
  const double frames_f = std::floor((until - origin) * o.rate_hz + 1e-9);
  if (frames_f < 0.0) return chunk;
  const std::size_t last = static_cast<std::size_t>(frames_f);
  if (last + 1 <= next_frame_) return chunk;
  const SynthesisResult r = synthesizer_.SynthesizeOnGrid(phones_, origin, last + 1);
  const auto first = static_cast<Eigen::Index>(next_frame_);
  const auto count = static_cast<Eigen::Index>(last + 1 - next_frame_);
  chunk.start_s = origin + static_cast<double>(next_frame_) / o.rate_hz;
  chunk.values = r.tracks.values.middleRows(first, count);
  for (int p = 0; p < kNumLabialParams; ++p) chunk.available[p] = r.tracks.available[p];
  next_frame_ = last + 1;
  emitted_until_ = origin + static_cast<double>(last) / o.rate_hz;
  return chunk;
}

}  // namespace labial
