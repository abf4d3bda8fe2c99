#include "synthesis/lip_contact.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "training/training.h"

namespace labial {

std::vector<ContactHold> ContactHolds(const ClosureMeasure& closure, const PhoneSequence& phones,
                                      const Inventory& inventory) {
  std::vector<ContactHold> holds;
  if (!std::isfinite(closure.la_mm) || closure.timing.empty()) return holds;
  const std::vector<Phone>& p = phones.phones;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Phoneme* ph = p[k].pause ? nullptr : inventory.Find(p[k].symbol);
    if (ph == nullptr || ph->Target(LabialParam::kLA) != TargetHint::kClosed) continue;
    const auto [before, before_class] =
        ContactNeighbourKeys(k > 0 ? &p[k - 1] : nullptr, inventory);
    const auto [after, after_class] =
        ContactNeighbourKeys(k + 1 < p.size() ? &p[k + 1] : nullptr, inventory);
    ContactHold h;
    h.phone = k;
    h.symbol = p[k].symbol;
    h.start_s = p[k].start_s + ContactTiming::Lookup(closure.timing.onset, before, before_class);
    h.end_s = p[k].end_s + ContactTiming::Lookup(closure.timing.release, after, after_class);
    h.end_s = std::max(h.end_s, h.start_s);
    h.closing_mm_per_s = closure.timing.closing_mm_per_s;
    h.opening_mm_per_s = closure.timing.opening_mm_per_s;
    holds.push_back(h);
  }
  return holds;
}

double ContactOpening(const std::vector<ContactHold>& holds, double t) {
  double opening = std::numeric_limits<double>::infinity();
  for (const ContactHold& h : holds) {
    const double o = t < h.start_s ? h.closing_mm_per_s * (h.start_s - t)
                     : t > h.end_s ? h.opening_mm_per_s * (t - h.end_s)
                                   : 0.0;
    opening = std::min(opening, o);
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
  const std::vector<ContactHold> holds = ContactHolds(closure, phones, inventory);
  for (std::size_t f = 0; f < tracks->num_frames(); ++f) {
    const double t = grid_start_s + static_cast<double>(first_frame + f) / tracks->rate_hz;
    double& v = tracks->values(static_cast<Eigen::Index>(f), la);
    v = ContactValue(v, closure.la_mm, ContactOpening(holds, t));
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
