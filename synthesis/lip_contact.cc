#include "synthesis/lip_contact.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "training/training.h"

namespace labial {

std::vector<ContactHold> ContactHolds(const ClosureMeasure& closure, const PhoneSequence& phones,
                                      const Inventory& inventory) {
  std::vector<ContactHold> holds;
  if (!std::isfinite(closure.la_mm) || closure.timing.empty()) return holds;
  const std::vector<Phone>& p = phones.phones;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!IsBilabial(p[k], inventory)) continue;
    const auto [before, before_class] =
        ContactNeighbourKeys(k > 0 ? &p[k - 1] : nullptr, inventory);
    const auto [after, after_class] =
        ContactNeighbourKeys(k + 1 < p.size() ? &p[k + 1] : nullptr, inventory);
    ContactHold h;
    h.phone = k;
    h.symbol = p[k].symbol;
    h.start_s = p[k].start_s + ContactTiming::Lookup(closure.timing.onset, before, before_class) -
                closure.timing.margin_s;
    h.end_s = p[k].end_s + ContactTiming::Lookup(closure.timing.release, after, after_class) +
              closure.timing.margin_s;
    // A bilabial shorter than the speaker's offsets (onset after release): the lips touch once,
    // midway between the two, not at the onset (after the phone, when the onset is late).
    if (h.end_s < h.start_s) h.start_s = h.end_s = 0.5 * (h.start_s + h.end_s);
    h.closing_mm_per_s = closure.timing.closing_mm_per_s;
    h.opening_mm_per_s = closure.timing.opening_mm_per_s;
    holds.push_back(h);
  }
  return holds;
}

ContactBounds::ContactBounds(const std::vector<ContactHold>& holds) {
  if (holds.empty()) return;
  closing_mm_per_s_ = holds.front().closing_mm_per_s;
  opening_mm_per_s_ = holds.front().opening_mm_per_s;
  std::vector<std::pair<double, double>> by_start;  // (start, end)
  by_start.reserve(holds.size());
  for (const ContactHold& h : holds) by_start.emplace_back(h.start_s, h.end_s);
  std::sort(by_start.begin(), by_start.end());
  double latest = -std::numeric_limits<double>::infinity();
  for (const auto& [start, end] : by_start) {
    latest = std::max(latest, end);
    start_s_.push_back(start);
    max_end_s_.push_back(latest);
  }
}

double ContactBounds::Opening(double t) const {
  // The speeds are the same for every contact, so the least bound is that of the latest end
  // among the contacts started by t (0 if it is not before t: one of them holds t), or of the
  // earliest start after t.
  double opening = std::numeric_limits<double>::infinity();
  const std::size_t after = static_cast<std::size_t>(
      std::upper_bound(start_s_.begin(), start_s_.end(), t) - start_s_.begin());
  if (after > 0) {
    const double end = max_end_s_[after - 1];
    if (t <= end) return 0.0;
    opening = opening_mm_per_s_ * (t - end);
  }
  if (after < start_s_.size()) {
    opening = std::min(opening, closing_mm_per_s_ * (start_s_[after] - t));
  }
  return opening;
}

void ApplyLipContact(const ClosureMeasure& closure, const PhoneSequence& phones,
                     const Inventory& inventory, ParamTracks* tracks) {
  ApplyLipContactOnGrid(closure, phones, inventory, tracks->start_s, 0, tracks);
}

void ApplyLipContactOnGrid(const ClosureMeasure& closure, const PhoneSequence& phones,
                           const Inventory& inventory, double grid_start_s, std::size_t first_frame,
                           ParamTracks* tracks) {
  const int la = static_cast<int>(LabialParam::kLA);
  if (!std::isfinite(closure.la_mm) || !tracks->available[la]) return;
  const ContactBounds bounds(ContactHolds(closure, phones, inventory));
  for (std::size_t f = 0; f < tracks->num_frames(); ++f) {
    const double t = grid_start_s + static_cast<double>(first_frame + f) / tracks->rate_hz;
    double& v = tracks->values(static_cast<Eigen::Index>(f), la);
    v = ContactValue(v, closure.la_mm, bounds.Opening(t));
  }
}

void StopAtLipContact(const ClosureMeasure& closure, ParamTracks* tracks) {
  const int la = static_cast<int>(LabialParam::kLA);
  if (!std::isfinite(closure.la_mm) || !tracks->available[la]) return;
  for (Eigen::Index f = 0; f < tracks->values.rows(); ++f) {
    double& v = tracks->values(f, la);
    v = ContactValue(v, closure.la_mm, std::numeric_limits<double>::infinity());
  }
}

}  // namespace labial
