#ifndef LABIAL_PYTHON_REFSET_HANDLE_H_
#define LABIAL_PYTHON_REFSET_HANDLE_H_

#include <filesystem>
#include <memory>

#include "training/reference_set.h"

namespace labial::python {

// What labial.ReferenceSet holds: the set is shared with every Synthesizer made from it, which
// keeps it alive (the C++ Synthesizer only references its set).
struct ReferenceSetHandle {
  std::filesystem::path path;
  std::shared_ptr<const ReferenceSet> set;
};

}  // namespace labial::python

#endif  // LABIAL_PYTHON_REFSET_HANDLE_H_
