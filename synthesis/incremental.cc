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

IncrementalSynthesizer::IncrementalSynthesizer(const Synthesizer& synthesizer,
                                               const Inventory& inventory)
    : IncrementalSynthesizer(synthesizer, inventory.language()) {
  inventory_ = &inventory;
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
  // The last phrase-boundary pause known after a phoneme: everything before its anchor as a
  // pause between phrases (its centre, or pause_reach_s into it for a long pause; less the
  // spline's support) is decided, whatever follows. A leading pause decides nothing: its anchor
  // and the frames in it depend on the phrase that follows.
  std::size_t first_phoneme = 0;
  while (first_phoneme < ph.size() && ph[first_phoneme].pause) ++first_phoneme;
  for (std::size_t k = ph.size(); k-- > first_phoneme + 1;) {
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

IncrementalSynthesizer::LiveUpdate IncrementalSynthesizer::Update() {
  LiveUpdate update;
  const SynthesisOptions& o = synthesizer_.options();
  update.final_frames.rate_hz = update.provisional.rate_hz = o.rate_hz;
  update.final_frames.values.resize(0, kNumLabialParams);
  update.provisional.values.resize(0, kNumLabialParams);
  const std::vector<Phone>& ph = phones_.phones;
  bool any_phoneme = false;
  for (const Phone& p : ph) any_phoneme = any_phoneme || !p.pause;
  if (!any_phoneme) return update;
  // The grid as the offline synthesis of the phones known lays it out.
  const double origin = ph.front().start_s;
  const double duration = (ph.back().end_s - origin) / o.speech_rate;
  const std::size_t known =
      static_cast<std::size_t>(std::floor(std::max(0.0, duration) * o.rate_hz + 1e-9)) + 1;
  const double final_until = FinalUntil();
  std::size_t final = known;
  if (!finished_) {
    const double k = std::ceil((final_until - origin) * o.rate_hz - 1e-9);
    final = k <= 0.0 ? 0 : std::min(known, static_cast<std::size_t>(k));
  }
  final = std::max(final, final_next_);
  if (final == final_next_ && known <= provisional_next_) return update;
  PhoneSequence tail;
  const bool trimmed = Tail(origin + static_cast<double>(final_next_) / o.rate_hz, &tail);
  const SynthesisResult r = synthesizer_.SynthesizeOnGrid(trimmed ? tail : phones_, origin, known);
  const auto take = [&](std::size_t from, std::size_t to, ParamTracks* out) {
    out->start_s = origin + static_cast<double>(from) / o.rate_hz;
    out->values = r.tracks.values.middleRows(static_cast<Eigen::Index>(from),
                                             static_cast<Eigen::Index>(to - from));
    for (int p = 0; p < kNumLabialParams; ++p) out->available[p] = r.tracks.available[p];
  };
  update.first_final = final_next_;
  take(final_next_, final, &update.final_frames);
  provisional_next_ = std::max(provisional_next_, final);
  update.first_provisional = provisional_next_;
  take(provisional_next_, std::max(provisional_next_, known), &update.provisional);
  final_next_ = final;
  provisional_next_ = std::max(provisional_next_, known);
  return update;
}

// As Synthesizer::Constrains (the reference set's refined constraints, else the inventory's prior).
bool IncrementalSynthesizer::Constrains(const Phone& phone, LabialParam param) const {
  if (phone.pause) return false;
  const ReferenceSet& refset = synthesizer_.reference_set();
  if (refset.constraints.Find(phone.symbol, param) != nullptr) {
    return refset.constraints.Constrains(phone.symbol, param);
  }
  const Phoneme* p = inventory_->Find(phone.symbol);
  return p != nullptr && p->Constrains(param);
}

bool IncrementalSynthesizer::Tail(double t, PhoneSequence* tail) const {
  // A frame at time t is computed from the sigmoids whose windows reach spline knots within 2
  // knot spacings of t. After a phrase-boundary pause P that follows a phoneme, the windows start
  // at P's anchor (never later than its end), P's node decouples the amplitude adaptation (a1 = 0),
  // and its anchor is its centre as long as a phoneme precedes it: so the phones from the last
  // phoneme before P on, behind one pause from the first phone's start (which keeps the first
  // phone's start, the speech rate's origin), give the same frames after P's end + 3 spacings.
  if (inventory_ == nullptr) return false;
  const std::vector<Phone>& ph = phones_.phones;
  const SynthesisOptions& o = synthesizer_.options();
  const double origin = ph.front().start_s;
  auto out = [&](double x) { return origin + (x - origin) / o.speech_rate; };
  std::size_t pause = ph.size();
  for (std::size_t k = ph.size(); k-- > 1;) {
    if (ph[k].pause && ph[k].duration_s() >= o.phrase_pause_s &&
        out(ph[k].end_s) + 3.0 * o.knot_spacing_s <= t) {
      pause = k;
      break;
    }
  }
  if (pause == ph.size()) return false;
  std::size_t kept = pause;
  while (kept > 0 && ph[kept - 1].pause) --kept;
  if (kept <= 1) return false;  // nothing to drop
  --kept;                       // the phoneme before the pause
  // A parameter that no phoneme of the tail constrains is synthesised from the phonemes'
  // statistics, unlike in the whole sequence when one there does: keep the whole sequence then.
  for (const LabialParam param : kAllLabialParams) {
    bool in_tail = false, before = false;
    for (std::size_t k = kept; k < ph.size() && !in_tail; ++k) in_tail = Constrains(ph[k], param);
    for (std::size_t k = 0; k < kept && !before && !in_tail; ++k) before = Constrains(ph[k], param);
    if (before && !in_tail) return false;
  }
  tail->language = phones_.language;
  tail->phones.clear();
  tail->phones.reserve(ph.size() - kept + 1);
  Phone lead;
  lead.pause = true;
  lead.symbol = std::string(kPauseSymbol);
  lead.start_s = origin;
  lead.end_s = ph[kept].start_s;
  tail->phones.push_back(lead);
  tail->phones.insert(tail->phones.end(), ph.begin() + static_cast<long>(kept), ph.end());
  return true;
}

}  // namespace labial
