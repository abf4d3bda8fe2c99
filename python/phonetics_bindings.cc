// read_annotation, phonemize, and the phones <-> Python conversion the other bindings share.
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/annotation/annotation.h"
#include "core/error.h"
#include "core/phonetics/phonemize.h"
#include "python/bindings.h"
#include "python/logging_bridge.h"
#include "synthesis/trajectory_io.h"

namespace labial::python {
namespace {

double AsDouble(PyObject* value, std::size_t index, const char* what) {
  const double d = PyFloat_AsDouble(value);
  if (d == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw py::type_error(fmt::format("phones[{}]: the {} time must be a number", index, what));
  }
  return d;
}

py::list TierToList(const Tier& tier) {
  py::list out;
  for (const Interval& i : tier.intervals) {
    out.append(
        py::make_tuple(i.start_s, i.end_s, i.label.empty() ? std::string(kPauseSymbol) : i.label));
  }
  return out;
}

py::list ReadAnnotationPy(const std::filesystem::path& path, const std::optional<std::string>& tier,
                          const std::optional<std::string>& lang,
                          const std::optional<std::filesystem::path>& map) {
  SyncLogLevel();
  if (!lang) {
    if (map) throw UsageError("read_annotation: map= needs lang= (the inventory to map onto)");
    Tier phones;
    {
      py::gil_scoped_release release;
      phones = ReadPhoneTier(path, tier.value_or(""));
    }
    return TierToList(phones);
  }
  PhoneSequence phones;
  {
    py::gil_scoped_release release;
    const Inventory inventory = Inventory::Load(*lang);
    phones = ReadPhonesFile(path, inventory, tier.value_or(""), map.value_or(""));
  }
  return PhonesToList(phones);
}

py::list PhonemizePy(const std::string& text, const std::string& lang, int rate, bool pauses,
                     const std::optional<std::string>& voice,
                     const std::optional<std::filesystem::path>& lexicon) {
  SyncLogLevel();
  PhonemizeOptions options;
  options.language = lang;
  options.voice = voice.value_or("");
  options.rate_wpm = rate;
  options.keep_pauses = pauses;
  if (!options.Check()) throw UsageError("phonemize: rate must be 80..450 words per minute");
  PhoneSequence phones;
  {
    py::gil_scoped_release release;
    const Inventory inventory = Inventory::Load(options.language);
    std::unique_ptr<PronunciationLexicon> words;
    if (lexicon) {
      words = std::make_unique<PronunciationLexicon>(PronunciationLexicon::LoadFile(
          *lexicon, inventory, SymbolMap::AllBuiltin(inventory.language())));
    }
    phones = Phonemize(text, inventory, options, words.get());
  }
  return PhonesToList(phones);
}

}  // namespace

py::list PhonesToList(const PhoneSequence& phones) {
  py::list out(phones.phones.size());
  for (std::size_t i = 0; i < phones.phones.size(); ++i) {
    const Phone& p = phones.phones[i];
    out[i] = py::make_tuple(p.start_s, p.end_s, p.symbol);
  }
  return out;
}

PhoneSequence PhonesFromPython(py::handle phones, const Inventory& inventory,
                               const SymbolMap& map) {
  return MapTier(TierFromPython(phones), inventory, map);
}

Tier TierFromPython(py::handle phones) {
  // The raw C API: this runs once per synthesised sentence, and the loop must cost little next
  // to the synthesis itself (bench/python).
  py::object seq = py::reinterpret_steal<py::object>(
      PySequence_Fast(phones.ptr(), "phones: expected a sequence of (start, end, phone)"));
  if (!seq) throw py::error_already_set();
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq.ptr());
  PyObject** items = PySequence_Fast_ITEMS(seq.ptr());
  Tier tier;
  tier.name = "phones";
  tier.intervals.resize(static_cast<std::size_t>(n));
  for (Py_ssize_t i = 0; i < n; ++i) {
    const auto index = static_cast<std::size_t>(i);
    PyObject* row = items[i];
    if (!PyTuple_Check(row) && !PyList_Check(row)) {
      throw py::type_error(fmt::format("phones[{}]: expected a (start, end, phone) tuple", i));
    }
    py::object fast = py::reinterpret_steal<py::object>(PySequence_Fast(row, ""));
    if (!fast || PySequence_Fast_GET_SIZE(fast.ptr()) != 3) {
      PyErr_Clear();
      throw py::type_error(fmt::format("phones[{}]: expected a (start, end, phone) tuple", i));
    }
    PyObject** f = PySequence_Fast_ITEMS(fast.ptr());
    Interval& interval = tier.intervals[index];
    interval.start_s = AsDouble(f[0], index, "start");
    interval.end_s = AsDouble(f[1], index, "end");
    Py_ssize_t size = 0;
    const char* label = PyUnicode_Check(f[2]) ? PyUnicode_AsUTF8AndSize(f[2], &size) : nullptr;
    if (label == nullptr) {
      PyErr_Clear();
      throw py::type_error(fmt::format("phones[{}]: the phone must be a str", i));
    }
    interval.label.assign(label, static_cast<std::size_t>(size));
    if (interval.label == kPauseSymbol) interval.label.clear();
  }
  return tier;
}

void ApplyKwargs(const char* function, const py::kwargs& kwargs, const KwargSetters& setters) {
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    const auto it = setters.find(name);
    if (it == setters.end()) {
      throw py::type_error(
          fmt::format("{}() got an unexpected keyword argument '{}'", function, name));
    }
    try {
      it->second(value);
    } catch (const py::cast_error&) {
      throw py::type_error(fmt::format("{}(): {}= has the wrong type ({})", function, name,
                                       std::string(py::str(py::type::of(value)))));
    }
  }
}

void BindPhonetics(py::module_& m) {
  m.def("read_annotation", &ReadAnnotationPy, py::arg("path"), py::arg("tier") = py::none(),
        py::arg("lang") = py::none(), py::arg("map") = py::none(),
        R"doc(The phone tier of an annotation (.TextGrid, .lab, .pho, .json) as a list of
(start_s, end_s, phone). Without lang, the labels as written (pauses "_"); with lang, mapped
onto that language's inventory as `labial synth --in` maps them (built-in symbol maps, then
the user map file `map`). tier: the tier's name (default: the first interval tier).
Raises labial.DataError naming the file and line for a malformed file or unknown symbol.)doc");
  m.def("phonemize", &PhonemizePy, py::arg("text"), py::arg("lang") = "fr", py::arg("rate") = 175,
        py::arg("pauses") = true, py::arg("voice") = py::none(), py::arg("lexicon") = py::none(),
        R"doc(Text to timed phonemes through espeak-ng, as `labial phonemize`: a list of
(start_s, end_s, phone) in the language's canonical symbols, pauses "_". rate: words per
minute (80..450); lexicon: a pronunciation lexicon file overriding espeak-ng.)doc");
}

}  // namespace labial::python
