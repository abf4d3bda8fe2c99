#include "core/tracks.h"

namespace labial {

int MarkerTracks::MarkerIndex(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

const char* LabialParamName(LabialParam param) {
  switch (param) {
    case LabialParam::kLA:
      return "LA";
    case LabialParam::kPR:
      return "PR";
    case LabialParam::kST:
      return "ST";
    case LabialParam::kJA:
      return "JA";
  }
  return "?";
}

bool ParseLabialParam(const std::string& name, LabialParam* param) {
  for (LabialParam candidate : kAllLabialParams) {
    if (name == LabialParamName(candidate)) {
      *param = candidate;
      return true;
    }
  }
  return false;
}

}  // namespace labial
