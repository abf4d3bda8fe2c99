#ifndef LABIAL_PYTHON_BINDINGS_H_
#define LABIAL_PYTHON_BINDINGS_H_

// The parts of the `labial` module (module.cc calls each Bind*), and what they share: phones as
// Python lists of (start, end, phone), and keyword options read against a table so that an
// unknown keyword is a TypeError naming it.

#include <functional>
#include <map>
#include <string>

#include <pybind11/pybind11.h>

#include "core/phonetics/inventory.h"
#include "core/phonetics/symbol_map.h"

namespace labial::python {

namespace py = pybind11;

void BindPhonetics(py::module_& m);
void BindReferenceSet(py::module_& m);
void BindSynthesis(py::module_& m);
void BindNumerics(py::module_& m);
void BindTracks(py::module_& m);
void BindJobs(py::module_& m);

// [(start_s, end_s, symbol), ...]: pauses as "_".
py::list PhonesToList(const PhoneSequence& phones);

// A sequence of (start, end, label) onto `inventory` through `map`, as an annotation's tier is
// mapped (core/phonetics MapTier): a canonical symbol maps to itself, "" and "_" are pauses, any
// label of the map is mapped. Throws DataError naming the phone ("interval 3 of tier
// \"phones\"") for an unknown label, TypeError for a malformed sequence.
PhoneSequence PhonesFromPython(py::handle phones, const Inventory& inventory, const SymbolMap& map);
// The first half of PhonesFromPython (needs the GIL): the phones as an unmapped tier; MapTier
// (core/phonetics/inventory.h) does the rest without it.
Tier TierFromPython(py::handle phones);

// Keyword options: each known name with the function that reads its value.
using KwargSetters = std::map<std::string, std::function<void(py::handle)>>;
// Applies `kwargs` through `setters`; a name not in the table is a TypeError "function() got an
// unexpected keyword argument 'name'".
void ApplyKwargs(const char* function, const py::kwargs& kwargs, const KwargSetters& setters);

}  // namespace labial::python

#endif  // LABIAL_PYTHON_BINDINGS_H_
