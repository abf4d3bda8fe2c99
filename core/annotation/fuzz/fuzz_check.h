#ifndef LABIAL_CORE_ANNOTATION_FUZZ_FUZZ_CHECK_H_
#define LABIAL_CORE_ANNOTATION_FUZZ_FUZZ_CHECK_H_

#include <cstdio>
#include <cstdlib>

#include "core/annotation/annotation.h"
#include "core/error.h"

namespace labial::fuzz {

// An annotation a reader accepted is valid, and its TextGrid and JSON forms read back with the
// same number of tiers; anything else aborts (a finding).
// A DataError here is a finding too: labial wrote a file it cannot read back.
inline void CheckRoundTrip(const Annotation& annotation) {
  try {
    ValidateAnnotation(annotation, "fuzz");
    const Annotation json = ParseJson(JsonToText(annotation), "fuzz.json");
    if (json.tiers.size() != annotation.tiers.size()) std::abort();
    const Annotation grid = ParseTextGrid(TextGridToBytes(annotation), "fuzz.TextGrid");
    if (grid.tiers.size() != annotation.tiers.size()) std::abort();
  } catch (const DataError& e) {
    std::fprintf(stderr, "round trip failed: %s\n", e.what());
    std::abort();
  }
}

}  // namespace labial::fuzz

#endif  // LABIAL_CORE_ANNOTATION_FUZZ_FUZZ_CHECK_H_
