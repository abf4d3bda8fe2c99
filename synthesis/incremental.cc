#include "synthesis/incremental.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <fmt/format.h>

#include "core/error.h"

namespace labial {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// How far before the previous phone's end a phone may start (Push, LiveStream, CheckPhones).
constexpr double kOverlapS = 1e-6;
// Margin of the dominance and window models' finality bounds, s (far above the rounding of a
// time's sum, far below a frame).
constexpr double kMarginS = 1e-9;

ParamTracks NoFrames(double rate_hz) {
  ParamTracks t;
  t.rate_hz = rate_hz;
  t.values.resize(0, kNumLabialParams);
  return t;
}

ParamTracks Rows(const ParamTracks& t, std::size_t from, std::size_t count) {
  ParamTracks out;
  out.rate_hz = t.rate_hz;
  for (int p = 0; p < kNumLabialParams; ++p) out.available[p] = t.available[p];
  out.values =
      t.values.middleRows(static_cast<Eigen::Index>(from), static_cast<Eigen::Index>(count));
  return out;
}

}  // namespace

IncrementalSynthesizer::IncrementalSynthesizer(const Synthesizer& synthesizer,
                                               const Inventory& inventory, ModelRequest request)
    : synthesizer_(synthesizer),
      virtual_paper_(synthesizer.reference_set(), inventory,
                     [&] {
                       SynthesisOptions o = synthesizer.options();
                       o.stop_at_lip_contact = false;
                       return o;
                     }()),
      inventory_(inventory),
      predictor_(synthesizer.reference_set(), inventory, synthesizer.options()),
      emitted_until_(-kInf) {
  phones_.language = inventory.language();
  const ReferenceSet& set = synthesizer.reference_set();
  models_ = predictor_.Resolve(request);
  if (Uses(SynthesisModel::kDominance)) dominance_reach_s_ = set.dominance.window_s;
  if (!set.closure.timing.empty() && set.ranges[0].available) {
    // A contact's bound reaches (the largest opening LA can have) / closing speed before it (and
    // as far after it at the opening speed); the largest opening is taken as twice the range.
    const ContactTiming& t = set.closure.timing;
    double earliest = 0.0, farthest = 0.0;
    for (const auto* table : {&t.onset, &t.release}) {
      for (const auto& [key, m] : *table) {
        earliest = std::min(earliest, m.s);
        farthest = std::max(farthest, std::abs(m.s));
      }
    }
    const double span = 2.0 * (set.ranges[0].max_mm - set.ranges[0].min_mm);
    const double ramp = span / std::min(t.closing_mm_per_s, t.opening_mm_per_s);
    contact_reach_s_ = -earliest + t.margin_s + ramp;
    contact_window_s_ = farthest + t.margin_s + ramp;
  }
  if (Uses(SynthesisModel::kWindow)) {
    for (int p = 0; p < kNumLabialParams; ++p) {
      const WindowParamModel& m = set.window.params[p];
      if (!m.fitted) continue;
      // As WindowModel::Predict reads the phones: at t + m step, m an integer.
      const int steps = m.context_steps + m.output_steps;
      const double reach = static_cast<double>(steps) * set.window.step_s;
      window_all_steps_ = std::max(window_all_steps_, steps);
      if (models_.Uses(p, SynthesisModel::kWindow)) {
        window_reach_s_ = std::max(window_reach_s_, reach);
      }
    }
  }
}

bool IncrementalSynthesizer::Uses(SynthesisModel model) const { return models_.Uses(model); }

void IncrementalSynthesizer::Push(const Phone& phone) {
  if (finished_) throw DataError("incremental synthesis: phone pushed after Finish()");
  const std::vector<Phone>& ph = phones_.phones;
  if (!ph.empty() && phone.start_s < ph.back().end_s - kOverlapS) {
    throw DataError("", fmt::format("phone {}", ph.size()),
                    "starts before the previous phone ends");
  }
  // A phone within the tolerated overlap, ending before the previous one: the earliest start
  // of the next phone would go back in time, and frames already final could change.
  if (!ph.empty() && phone.end_s < ph.back().end_s) {
    throw DataError("", fmt::format("phone {}", ph.size()), "ends before the previous phone ends");
  }
  const std::size_t k = ph.size();
  phones_.phones.push_back(phone);
  if (!phone.pause && first_phoneme_ == kNone) first_phoneme_ = k;
  for (const LabialParam param : kAllLabialParams) {
    std::size_t& first = first_constraining_[static_cast<int>(param)];
    if (first == kNone && Constrains(phone, param)) first = k;
  }
  {
    // As ScalePhones (which SynthesizeWithModel applies for the other models and for lip contact):
    // unchanged at speech rate 1, else scaled about the first phone's start.
    Phone scaled = phone;
    const double rate = synthesizer_.options().speech_rate;
    if (rate != 1.0) {
      const double origin = ph.front().start_s;
      scaled.start_s = origin + (phone.start_s - origin) / rate;
      scaled.end_s = origin + (phone.end_s - origin) / rate;
    }
    scaled_.push_back(scaled);
    centres_.push_back(0.5 * (scaled.start_s + scaled.end_s));
  }
}

void IncrementalSynthesizer::Finish() { finished_ = true; }

double IncrementalSynthesizer::GridTime(std::size_t k) const {
  return phones_.phones.front().start_s + static_cast<double>(k) / synthesizer_.options().rate_hz;
}

double IncrementalSynthesizer::EarliestNextStart() const {
  const std::vector<Phone>& ph = phones_.phones;
  const double raw = ph.back().end_s - kOverlapS;
  const double rate = synthesizer_.options().speech_rate;
  const double origin = ph.front().start_s;
  return rate == 1.0 ? raw : origin + (raw - origin) / rate;
}

double IncrementalSynthesizer::PaperFinalUntil() const {
  const std::vector<Phone>& ph = phones_.phones;
  const SynthesisOptions& o = synthesizer_.options();
  const double origin = ph.front().start_s;
  auto out = [&](double t) { return origin + (t - origin) / o.speech_rate; };
  // The last phrase-boundary pause known after a phoneme: everything before its anchor as a
  // pause between phrases (its centre, or pause_reach_s into it for a long pause; less the
  // spline's support) is decided, whatever follows. A leading pause decides nothing: its anchor
  // and the frames in it depend on the phrase that follows.
  for (std::size_t k = ph.size(); k-- > first_phoneme_ + 1;) {
    if (ph[k].pause && ph[k].duration_s() >= o.phrase_pause_s) {
      const double anchor = std::min(out(0.5 * (ph[k].start_s + ph[k].end_s)),
                                     out(ph[k].start_s) + synthesizer_.pause_reach_s());
      return anchor - 3.0 * o.knot_spacing_s;
    }
  }
  return -kInf;
}

double IncrementalSynthesizer::FinalUntil() const {
  if (first_phoneme_ == kNone) return -kInf;
  if (finished_) return kInf;
  double until = kInf;
  if (Uses(SynthesisModel::kPaper)) until = std::min(until, PaperFinalUntil());
  // The dominance and window models: a phone pushed later starts at EarliestNextStart() or
  // after, and its centre is not before its start.
  if (Uses(SynthesisModel::kDominance)) {
    until = std::min(until, EarliestNextStart() - dominance_reach_s_ - kMarginS);
  }
  if (Uses(SynthesisModel::kWindow)) {
    until = std::min(until, EarliestNextStart() - window_reach_s_ - kMarginS);
  }
  // Lip contact: a phone pushed later moves the release of a bilabial before it, or starts a
  // contact of its own, at most contact_reach_s_ before its start, with what that bounds.
  until = std::min(until, EarliestNextStart() - contact_reach_s_ - kMarginS);
  return until;
}

std::size_t IncrementalSynthesizer::KnownFrames() const {
  if (first_phoneme_ == kNone) return 0;
  // The grid as the offline synthesis of the phones known lays it out (Synthesizer::Synthesize).
  const std::vector<Phone>& ph = phones_.phones;
  const SynthesisOptions& o = synthesizer_.options();
  const double duration = (ph.back().end_s - ph.front().start_s) / o.speech_rate;
  return static_cast<std::size_t>(std::floor(std::max(0.0, duration) * o.rate_hz + 1e-9)) + 1;
}

std::size_t IncrementalSynthesizer::FinalFrames(std::size_t known) const {
  if (finished_) return known;
  const double until = FinalUntil();
  if (!(until > -kInf)) return 0;
  const double k =
      std::ceil((until - phones_.phones.front().start_s) * synthesizer_.options().rate_hz);
  std::size_t n = k <= 0.0 ? 0 : std::min(known, static_cast<std::size_t>(k));
  // Exactly: the frames whose time is before `until`.
  while (n > 0 && !(GridTime(n - 1) < until)) --n;
  while (n < known && GridTime(n) < until) ++n;
  return n;
}

ParamTracks IncrementalSynthesizer::EmitUntil(double t) {
  const SynthesisOptions& o = synthesizer_.options();
  ParamTracks chunk = NoFrames(o.rate_hz);
  const std::size_t known = KnownFrames();
  if (known == 0) return chunk;
  const double origin = phones_.phones.front().start_s;
  const double known_end = origin + (phones_.phones.back().end_s - origin) / o.speech_rate;
  const double frames_f = std::floor((std::min(t, known_end) - origin) * o.rate_hz + 1e-9);
  if (frames_f < 0.0) return chunk;
  const std::size_t last = std::min(known - 1, static_cast<std::size_t>(frames_f));
  if (last + 1 <= next_frame_) return chunk;
  ParamTracks unused;
  Frames(next_frame_, last + 1 - next_frame_, 0, 0, &chunk, &unused);
  chunk.start_s = GridTime(next_frame_);
  next_frame_ = last + 1;
  emitted_until_ = GridTime(last);
  return chunk;
}

IncrementalSynthesizer::LiveUpdate IncrementalSynthesizer::Update() {
  LiveUpdate update;
  const double rate_hz = synthesizer_.options().rate_hz;
  update.final_frames = update.provisional = NoFrames(rate_hz);
  const std::size_t known = KnownFrames();
  if (known == 0) return update;
  const std::size_t final = std::max(FinalFrames(known), final_next_);
  const std::size_t provisional_from = std::max(provisional_next_, final);
  const std::size_t provisional_to = std::max(provisional_from, known);
  if (final == final_next_ && provisional_to == provisional_from) return update;
  Frames(final_next_, final - final_next_, provisional_from, provisional_to - provisional_from,
         &update.final_frames, &update.provisional);
  update.first_final = final_next_;
  update.final_frames.start_s = GridTime(final_next_);
  update.first_provisional = provisional_from;
  update.provisional.start_s = GridTime(provisional_from);
  final_next_ = final;
  provisional_next_ = provisional_to;
  return update;
}

void IncrementalSynthesizer::Frames(std::size_t a, std::size_t na, std::size_t b, std::size_t nb,
                                    ParamTracks* first, ParamTracks* second) const {
  const double rate_hz = synthesizer_.options().rate_hz;
  const double origin = phones_.phones.front().start_s;
  std::array<ParamTracks, kNumSynthesisModels> one, two;
  std::array<const ParamTracks*, kNumSynthesisModels> one_of{}, two_of{};
  const auto put = [&](SynthesisModel m, ParamTracks t, bool in_first) {
    const int mi = static_cast<int>(m);
    (in_first ? one : two)[mi] = std::move(t);
    (in_first ? one_of : two_of)[mi] = &(in_first ? one : two)[mi];
  };
  if (Uses(SynthesisModel::kPaper)) {
    // One synthesis over both ranges: the sigmoids and the adaptation cost more than the frames
    // between them.
    if (na > 0 && nb > 0) {
      const ParamTracks both = PaperFrames(a, b + nb - a);
      put(SynthesisModel::kPaper, Rows(both, 0, na), true);
      put(SynthesisModel::kPaper, Rows(both, b - a, nb), false);
    } else if (na > 0) {
      put(SynthesisModel::kPaper, PaperFrames(a, na), true);
    } else if (nb > 0) {
      put(SynthesisModel::kPaper, PaperFrames(b, nb), false);
    }
  }
  for (const auto& [from, count, in_first] : {std::tuple{a, na, true}, std::tuple{b, nb, false}}) {
    if (count == 0) continue;
    if (Uses(SynthesisModel::kDominance)) {
      put(SynthesisModel::kDominance,
          predictor_.VirtualFrames(SynthesisModel::kDominance, DominancePhones(GridTime(from)),
                                   origin, from, count, rate_hz),
          in_first);
    }
    if (Uses(SynthesisModel::kWindow)) {
      put(SynthesisModel::kWindow,
          predictor_.VirtualFrames(SynthesisModel::kWindow, WindowPhones(GridTime(from)), origin,
                                   from, count, rate_hz),
          in_first);
    }
  }
  *first = na > 0 ? ComposeTracks(models_, one_of) : NoFrames(rate_hz);
  *second = nb > 0 ? ComposeTracks(models_, two_of) : NoFrames(rate_hz);
  // Lip contact once, on the blends, as SynthesizeWithModel applies it (its paper-alone LA is at
  // contact by the same rule, on the same scaled phones).
  const PhoneSequence near =
      ContactPhones(GridTime(na > 0 ? a : b), GridTime(nb > 0 ? b + nb - 1 : a + na - 1));
  ApplyLipContactOnGrid(predictor_.closure(), near, inventory_, origin, a, first);
  ApplyLipContactOnGrid(predictor_.closure(), near, inventory_, origin, b, second);
}

PhoneSequence IncrementalSynthesizer::ContactPhones(double from_s, double to_s) const {
  // A bilabial farther than contact_window_s_ from every frame bounds none of them (its bound
  // there is above twice LA's range), whatever its neighbours' keys: the phones from one before
  // the first that ends after from_s - window to one after the last that starts before to_s +
  // window, so that those within keep their neighbours (so the CPU per call does not grow with
  // the stream).
  PhoneSequence out;
  out.language = phones_.language;
  if (predictor_.closure().timing.empty() || scaled_.empty()) return out;
  const double lo = from_s - contact_window_s_ - kMarginS, hi = to_s + contact_window_s_ + kMarginS;
  const auto begin = std::partition_point(scaled_.begin(), scaled_.end(),
                                          [&](const Phone& p) { return p.end_s < lo; });
  const auto end =
      std::partition_point(begin, scaled_.end(), [&](const Phone& p) { return p.start_s <= hi; });
  out.phones.assign(begin == scaled_.begin() ? begin : begin - 1,
                    end == scaled_.end() ? end : end + 1);
  return out;
}

ParamTracks IncrementalSynthesizer::PaperFrames(std::size_t first, std::size_t count) const {
  PhoneSequence tail;
  const bool trimmed = Tail(GridTime(first), &tail);
  return virtual_paper_
      .SynthesizeGridFrames(trimmed ? tail : phones_, phones_.phones.front().start_s, first, count)
      .tracks;
}

PhoneSequence IncrementalSynthesizer::DominancePhones(double t) const {
  // CohenMassaroModel::PredictFrames sums, at each frame t, the segments whose centre lies in
  // [t - window_s, t + window_s], found by a scan that skips the centres before t - window_s: so
  // the phones from the first centre at or after that of the first frame on (less two, should two
  // centres be out of order within Push's tolerance) give the frames of the whole sequence.
  const double x = t - dominance_reach_s_;
  const auto it =
      std::partition_point(centres_.begin(), centres_.end(), [x](double c) { return c < x; });
  const std::size_t from = static_cast<std::size_t>(std::max<long>(0, (it - centres_.begin()) - 2));
  PhoneSequence out;
  out.language = phones_.language;
  out.phones.assign(scaled_.begin() + static_cast<long>(from), scaled_.end());
  return out;
}

PhoneSequence IncrementalSynthesizer::WindowPhones(double t) const {
  // WindowModel::PredictFrames reads, at each frame t, the phone that holds t + m step (the last
  // one starting at or before it): the phones from the one that holds the first frame's earliest
  // reading on (less one) give the frames of the whole sequence.
  const double x =
      t + static_cast<double>(-window_all_steps_) * synthesizer_.reference_set().window.step_s;
  const auto it = std::upper_bound(scaled_.begin(), scaled_.end(), x,
                                   [](double v, const Phone& p) { return v < p.start_s; });
  const std::size_t from = static_cast<std::size_t>(std::max<long>(0, (it - scaled_.begin()) - 2));
  PhoneSequence out;
  out.language = phones_.language;
  out.phones.assign(scaled_.begin() + static_cast<long>(from), scaled_.end());
  return out;
}

// As Synthesizer::Constrains (the reference set's refined constraints, else the inventory's prior).
bool IncrementalSynthesizer::Constrains(const Phone& phone, LabialParam param) const {
  if (phone.pause) return false;
  const ReferenceSet& refset = synthesizer_.reference_set();
  if (refset.constraints.Find(phone.symbol, param) != nullptr) {
    return refset.constraints.Constrains(phone.symbol, param);
  }
  const Phoneme* p = inventory_.Find(phone.symbol);
  return p != nullptr && p->Constrains(param);
}

bool IncrementalSynthesizer::Tail(double t, PhoneSequence* tail) const {
  // A frame at time t is computed from the sigmoids whose windows reach spline knots within 2
  // knot spacings of t. After a phrase-boundary pause P that follows a phoneme, the windows start
  // at P's anchor (never later than its end), P's node decouples the amplitude adaptation (a1 = 0),
  // and its anchor is its centre as long as a phoneme precedes it: so the phones from the last
  // phoneme before P on, behind one pause from the first phone's start (which keeps the first
  // phone's start, the speech rate's origin), give the same frames after P's end + 3 spacings.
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
    bool in_tail = false;
    for (std::size_t k = kept; k < ph.size() && !in_tail; ++k) in_tail = Constrains(ph[k], param);
    if (!in_tail && first_constraining_[static_cast<int>(param)] < kept) return false;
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
