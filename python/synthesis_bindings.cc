// labial.Synthesizer: `labial synth` from Python. Its keyword options are the command's flags.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/error.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/logging_bridge.h"
#include "python/refset_handle.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "synthesis/trajectory_io.h"

namespace labial::python {
namespace {

// What `labial synth` is given besides its input and output.
struct SynthesizerConfig {
  SynthesisOptions options;
  std::string method = "exact";
  ModelRequest model = ModelRequest::kAuto;  // --model
  std::string lang;                          // empty: the reference set's
  std::filesystem::path user_map;            // overriding the built-in symbol maps
};

// The command's flags, by their Python names: --rate, --speech-rate, --hyper, --no-adaptation,
// --adaptation-method, --model, --lang, --map.
SynthesizerConfig ReadOptions(const py::kwargs& kwargs) {
  SynthesizerConfig c;
  const KwargSetters setters = {
      {"rate", [&](py::handle v) { c.options.rate_hz = v.cast<double>(); }},
      {"speech_rate", [&](py::handle v) { c.options.speech_rate = v.cast<double>(); }},
      {"hyperarticulation", [&](py::handle v) { c.options.hyperarticulation = v.cast<double>(); }},
      {"adaptation", [&](py::handle v) { c.options.amplitude_adaptation = v.cast<bool>(); }},
      {"method", [&](py::handle v) { c.method = v.cast<std::string>(); }},
      {"model",
       [&](py::handle v) {
         const std::string name = v.cast<std::string>();
         if (!ParseModelRequest(name, &c.model)) {
           throw UsageError("Synthesizer: model='" + name +
                            "': expected paper, dominance, window or auto");
         }
       }},
      {"lang", [&](py::handle v) { c.lang = v.cast<std::string>(); }},
      {"map", [&](py::handle v) { c.user_map = v.cast<std::filesystem::path>(); }},
  };
  ApplyKwargs("Synthesizer", kwargs, setters);
  if (c.method == "exact") {
    c.options.adaptation.algorithm = AmplitudeAlgorithm::kExactChain;
  } else if (c.method == "bobyqa") {
    c.options.adaptation.algorithm = AmplitudeAlgorithm::kBobyqa;
  } else if (c.method == "newuoa") {
    c.options.adaptation.algorithm = AmplitudeAlgorithm::kNewuoa;
  } else if (c.method == "praxis") {
    c.options.adaptation.algorithm = AmplitudeAlgorithm::kPraxis;
  } else {
    throw UsageError("Synthesizer: method='" + c.method +
                     "': expected exact, bobyqa, newuoa or praxis");
  }
  if (!c.options.Check()) {
    throw UsageError(
        "Synthesizer: options out of range (rate, speech_rate, hyperarticulation > 0)");
  }
  return c;
}

// Holds what the C++ Synthesizer references: the set (shared with the ReferenceSet object), the
// inventory and the symbol map, all built once.
class PySynthesizer {
 public:
  PySynthesizer(const ReferenceSetHandle& refset, const py::kwargs& kwargs)
      : refset_(refset.set), config_(ReadOptions(kwargs)) {
    std::string lang = config_.lang;
    if (lang.empty()) lang = refset_->metadata.language.empty() ? "fr" : refset_->metadata.language;
    py::gil_scoped_release release;
    inventory_ = std::make_unique<Inventory>(Inventory::Load(lang));
    map_ = SymbolMap::AllBuiltin(inventory_->language());
    if (!config_.user_map.empty()) map_.MergeOverriding(SymbolMap::LoadFile(config_.user_map));
    synthesizer_ = std::make_unique<Synthesizer>(*refset_, *inventory_, config_.options);
    predictor_ = std::make_unique<ModelPredictor>(*refset_, *inventory_, config_.options);
    predictor_->Resolve(config_.model);  // a model the set does not hold: UsageError now
  }

  // As `labial synth --model`: the paper's synthesis, then each parameter from its model.
  ParamTracks Tracks(const PhoneSequence& sequence) const {
    const SynthesisResult paper = synthesizer_->Synthesize(sequence);
    return SynthesizeWithModel(*predictor_, config_.model, config_.options, sequence, paper,
                               nullptr);
  }

  py::dict Synthesize(py::handle phones) const {
    const Tier tier = TierFromPython(phones);
    ParamTracks tracks;
    {
      py::gil_scoped_release release;
      const PhoneSequence sequence = MapTier(tier, *inventory_, map_);
      tracks = Tracks(sequence);
    }
    return TracksDict(std::move(tracks));
  }

  // The trajectories as `labial synth --out FILE.csv` writes them.
  std::string Csv(py::handle phones) const {
    const Tier tier = TierFromPython(phones);
    py::gil_scoped_release release;
    return TrajectoryCsv(Tracks(MapTier(tier, *inventory_, map_)));
  }

  py::dict Options() const {
    py::dict d;
    d["rate"] = config_.options.rate_hz;
    d["speech_rate"] = config_.options.speech_rate;
    d["hyperarticulation"] = config_.options.hyperarticulation;
    d["adaptation"] = config_.options.amplitude_adaptation;
    d["method"] = config_.method;
    d["model"] = ModelRequestName(config_.model);
    d["lang"] = inventory_->language();
    d["map"] = config_.user_map.empty() ? py::object(py::none()) : py::cast(config_.user_map);
    return d;
  }

  // {"time_s", "LA", "PR", "ST", "JA"}: the parameters are views on the synthesised matrix.
  static py::dict TracksDict(ParamTracks&& tracks) {
    std::vector<double> time(tracks.num_frames());
    for (std::size_t f = 0; f < time.size(); ++f) time[f] = tracks.time(f);
    Eigen::MatrixXd* values = nullptr;
    const py::capsule owner = OwnMatrix(std::move(tracks.values), &values);
    py::dict out;
    out["time_s"] = VectorArray(std::move(time));
    for (LabialParam p : kAllLabialParams) {
      out[LabialParamName(p)] = ColumnView(values, static_cast<Eigen::Index>(p), owner);
    }
    return out;
  }

 private:
  std::shared_ptr<const ReferenceSet> refset_;
  SynthesizerConfig config_;
  std::unique_ptr<Inventory> inventory_;
  SymbolMap map_;
  std::unique_ptr<Synthesizer> synthesizer_;
  std::unique_ptr<ModelPredictor> predictor_;
};

}  // namespace

void BindSynthesis(py::module_& m) {
  py::class_<PySynthesizer>(m, "Synthesizer",
                            "Lip and jaw trajectories of timed phonemes, as `labial synth`.")
      .def(py::init<const ReferenceSetHandle&, const py::kwargs&>(), py::arg("refset"),
           R"doc(Synthesizer(refset, **options). Options, as `labial synth`'s flags:
rate (Hz, --rate, default 120), speech_rate (--speech-rate, 1), hyperarticulation (--hyper, 1),
adaptation (False: --no-adaptation), method ("exact", "bobyqa", "newuoa", "praxis":
--adaptation-method), model ("paper", "dominance", "window", "auto": --model, default auto),
lang (--lang, default the set's language), map (--map: a user symbol map
file). An unknown option is a TypeError; a value out of range a labial.UsageError.)doc")
      .def(
          "synthesize",
          [](const PySynthesizer& s, py::handle phones) {
            SyncLogLevel();
            return s.Synthesize(phones);
          },
          py::arg("phones"),
          R"doc(The trajectories of phones, a sequence of (start_s, end_s, phone) (canonical
symbols or labels of the language's symbol maps; "_" or "" a pause), as a dict of numpy arrays
time_s, LA, PR, ST, JA (mm; NaN where a parameter is not available). Equal to what
`labial synth` writes for the same phones.)doc")
      .def(
          "to_csv",
          [](const PySynthesizer& s, py::handle phones) {
            SyncLogLevel();
            return s.Csv(phones);
          },
          py::arg("phones"), "The trajectories as the CSV text `labial synth --out F.csv` writes.")
      .def_property_readonly("options", &PySynthesizer::Options);
}

}  // namespace labial::python
