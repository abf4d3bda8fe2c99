#ifndef LABIAL_SYNTHESIS_LIP_CONTACT_H_
#define LABIAL_SYNTHESIS_LIP_CONTACT_H_

// Lip contact, the physical limit that no synthesis model knows, applied to every model's output
// and once to auto's blends, on LA:
//
//   1. Contact: around each bilabial (a phoneme whose prior LA target is a closure), the lips are
//      in contact from its start plus the contact onset that training measured for the phone
//      before it to its end plus the release measured for the phone after it, widened on each
//      side by the set's margin (ClosureMeasure::timing, ContactTiming::Lookup, ::margin_s); in
//      a bilabial too short for both, the midpoint of the two. There LA is the speaker's closure.
//      Around a contact the lips open no faster than the speaker's own lips closed and opened in
//      training (ContactTiming's speeds): LA is at most closure + closing speed x the time left
//      before the contact, and closure + opening speed x the time since it. The models' closures
//      open too soon or too late where their units end at phoneme centres; the contact's own
//      timing is the speaker's.
//   2. The stop: LA never below the closure (closures aim beyond contact).
//
// Both are bounds on LA, so applying them twice is applying them once. Sets without a measured
// closure or timing (older sets) get the stop or nothing.

#include <cstddef>
#include <string>
#include <vector>

#include "core/phonetics/inventory.h"
#include "core/tracks.h"
#include "training/reference_set.h"

namespace labial {

// One bilabial's contact, seconds, and how fast the lips may approach and leave it, mm/s.
struct ContactHold {
  std::size_t phone = 0;  // the bilabial's index in the phones given
  std::string symbol;
  double start_s = 0.0;
  double end_s = 0.0;
  double closing_mm_per_s = 0.0;
  double opening_mm_per_s = 0.0;
};

// The contacts of `phones` (in their order; none without a measured closure and timing).
std::vector<ContactHold> ContactHolds(const ClosureMeasure& closure, const PhoneSequence& phones,
                                      const Inventory& inventory);

// The bound that a phone sequence's contacts (ContactHolds, which share their speeds) put on LA,
// for a frame at any time in O(log n) of the contacts (synthesis asks it at every frame).
class ContactBounds {
 public:
  explicit ContactBounds(const std::vector<ContactHold>& holds);
  // How far above the closure LA may be at time t, mm: 0 within a contact, growing at the
  // closing speed before one and at the opening speed after one (the least over the contacts);
  // +infinity without contacts.
  double Opening(double t) const;

 private:
  std::vector<double> start_s_;    // the contacts' starts, sorted
  std::vector<double> max_end_s_;  // [i]: the latest end of the contacts starting at or before
                                   // start_s_[i]
  double closing_mm_per_s_ = 0.0;
  double opening_mm_per_s_ = 0.0;
};

// One frame's LA under contact: min(v, closure + opening), never below the closure (NaN stays
// NaN).
inline double ContactValue(double v, double closure_mm, double opening_mm) {
  if (v > closure_mm + opening_mm) v = closure_mm + opening_mm;
  return v < closure_mm ? closure_mm : v;
}

// The contacts, then the stop, on LA of `tracks`, frame f at tracks->time(f).
void ApplyLipContact(const ClosureMeasure& closure, const PhoneSequence& phones,
                     const Inventory& inventory, ParamTracks* tracks);
// The same for frames first_frame.. of the grid grid_start_s + k / rate: frame f at
// grid_start_s + (first_frame + f) / rate, as the whole grid times it (bit for bit).
void ApplyLipContactOnGrid(const ClosureMeasure& closure, const PhoneSequence& phones,
                           const Inventory& inventory, double grid_start_s, std::size_t first_frame,
                           ParamTracks* tracks);

// The stop alone: LA never below the speaker's closure measured in training (`closure.la_mm`;
// nothing when it is not measured).
void StopAtLipContact(const ClosureMeasure& closure, ParamTracks* tracks);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_LIP_CONTACT_H_
