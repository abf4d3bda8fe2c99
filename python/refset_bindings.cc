// labial.ReferenceSet: a speaker's reference set (training/reference_set.h), read-only.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "python/arrays.h"
#include "python/bindings.h"
#include "python/refset_handle.h"

namespace labial::python {
namespace {

py::dict Metadata(const ReferenceSetHandle& h) {
  const ReferenceSetMetadata& m = h.set->metadata;
  py::dict d;
  d["format_version"] = m.format_version;
  d["speaker"] = m.speaker;
  d["language"] = m.language;
  d["tool_version"] = m.tool_version;
  d["manifest_sha256"] = m.manifest_sha256;
  d["created_utc"] = m.created_utc;
  d["training_options"] = m.training_options;
  return d;
}

py::object Range(const ParamRange& r) {
  if (!r.available) return py::none();
  return py::make_tuple(r.min_mm, r.max_mm);
}

py::dict SigmoidDict(const ReferenceSigmoid& s) {
  py::dict d;
  d["key"] = s.key.ToString();
  d["param"] = LabialParamName(s.key.param);
  d["phonemes"] = s.key.phonemes;
  d["vi"] = s.vi;
  d["vf"] = s.vf;
  d["c"] = s.c;
  d["t0_fraction"] = s.t0.t0_fraction;
  d["t0_offset_s"] = s.t0.t0_offset_s;
  d["gap_s"] = s.t0.gap_s;
  d["first_duration_s"] = s.first_duration_s;
  d["last_duration_s"] = s.last_duration_s;
  d["rms_mm"] = s.rms_mm;
  d["rms_percent"] = s.rms_percent;
  d["max_rms_percent"] = s.max_rms_percent;
  d["num_samples"] = s.num_samples;
  d["source_items"] = s.source_items;
  d["vi_sd"] = s.vi_sd;
  d["vf_sd"] = s.vf_sd;
  d["c_sd"] = s.c_sd;
  d["t0_fraction_sd"] = s.t0_fraction_sd;
  d["t0_offset_sd"] = s.t0_offset_sd;
  return d;
}

// Columns of equal length, numbers as numpy arrays: pandas.DataFrame(table) makes the table.
template <typename Row>
py::array_t<double> NumberColumn(const std::vector<const Row*>& rows, double (*get)(const Row&)) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (const Row* r : rows) out.push_back(get(*r));
  return VectorArray(std::move(out));
}

py::dict SigmoidTable(const ReferenceSetHandle& h) {
  std::vector<const ReferenceSigmoid*> rows;
  for (const auto& [key, s] : h.set->sigmoids) rows.push_back(&s);
  py::list keys, params, recordings;
  for (const ReferenceSigmoid* s : rows) {
    keys.append(s->key.PhonemeString());
    params.append(LabialParamName(s->key.param));
    recordings.append(s->num_recordings());
  }
  using S = ReferenceSigmoid;
  py::dict d;
  d["param"] = params;
  d["key"] = keys;
  d["vi"] = NumberColumn<S>(rows, [](const S& s) { return s.vi; });
  d["vf"] = NumberColumn<S>(rows, [](const S& s) { return s.vf; });
  d["c"] = NumberColumn<S>(rows, [](const S& s) { return s.c; });
  d["t0_fraction"] = NumberColumn<S>(rows, [](const S& s) { return s.t0.t0_fraction; });
  d["t0_offset_s"] = NumberColumn<S>(rows, [](const S& s) { return s.t0.t0_offset_s; });
  d["gap_s"] = NumberColumn<S>(rows, [](const S& s) { return s.t0.gap_s; });
  d["rms_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.rms_mm; });
  d["rms_percent"] = NumberColumn<S>(rows, [](const S& s) { return s.rms_percent; });
  d["num_recordings"] = recordings;
  return d;
}

py::dict Statistics(const ReferenceSetHandle& h) {
  std::vector<const PhonemeStats*> rows;
  for (const PhonemeStats& s : h.set->phoneme_stats) rows.push_back(&s);
  py::list phonemes, params, counts;
  for (const PhonemeStats* s : rows) {
    phonemes.append(s->phoneme);
    params.append(LabialParamName(s->param));
    counts.append(s->all.count);
  }
  using S = PhonemeStats;
  py::dict d;
  d["phoneme"] = phonemes;
  d["param"] = params;
  d["count"] = counts;
  d["min_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.all.min_mm; });
  d["max_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.all.max_mm; });
  d["mean_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.all.mean_mm; });
  d["centre_mean_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.all.centre_mean_mm; });
  d["centre_sd_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.all.centre_sd_mm; });
  d["context_sd_mm"] = NumberColumn<S>(rows, [](const S& s) { return s.context_sd_mm; });
  return d;
}

py::dict Vowels(const ReferenceSetHandle& h) {
  py::dict d;
  for (const auto& [name, v] : h.set->vowels) {
    py::dict row;
    row["mean_mm"] = VectorArray(std::vector<double>(v.mean_mm.begin(), v.mean_mm.end()));
    row["sd_mm"] = VectorArray(std::vector<double>(v.sd_mm.begin(), v.sd_mm.end()));
    row["count"] = v.count;
    row["source_items"] = v.source_items;
    d[py::str(name)] = row;
  }
  return d;
}

py::dict Constraints(const ReferenceSetHandle& h) {
  const ConstraintTable& table = h.set->constraints;
  py::list entries;
  for (const ConstraintEntry& e : table.entries) {
    py::dict row;
    row["phoneme"] = e.phoneme;
    row["param"] = LabialParamName(e.param);
    row["prior"] = e.prior;
    row["constrains"] = table.Constrains(e.phoneme, e.param);
    row["spread_percent"] = e.spread_percent;
    row["context_spread_percent"] = e.context_spread_percent;
    row["count"] = e.count;
    row["reason"] = e.reason;
    entries.append(row);
  }
  const StOnPrDependency& st = table.st_on_pr;
  py::dict st_on_pr;
  st_on_pr["used"] = st.used;
  st_on_pr["slope"] = st.slope;
  st_on_pr["intercept_mm"] = st.intercept_mm;
  st_on_pr["correlation"] = st.correlation;
  st_on_pr["num_samples"] = st.num_samples;
  py::dict d;
  d["entries"] = entries;
  d["st_on_pr"] = st_on_pr;
  return d;
}

// The speaker's closure and the lips' contact timing (format 5; contact None before).
py::dict Closure(const ReferenceSetHandle& h) {
  const ClosureMeasure& c = h.set->closure;
  py::dict d;
  d["la_mm"] = c.la_mm;
  d["segments"] = c.segments;
  if (c.timing.empty()) {
    d["contact"] = py::none();
    return d;
  }
  const auto table = [](const std::map<std::string, ContactTiming::Median>& t) {
    py::dict out;
    for (const auto& [key, m] : t) out[py::str(key)] = py::make_tuple(m.s, m.count);
    return out;
  };
  py::dict contact;
  contact["onset_s"] = table(c.timing.onset);
  contact["release_s"] = table(c.timing.release);
  contact["closing_mm_per_s"] = c.timing.closing_mm_per_s;
  contact["opening_mm_per_s"] = c.timing.opening_mm_per_s;
  contact["margin_s"] = c.timing.margin_s;
  d["contact"] = contact;
  return d;
}

// The paper's model: the reference sigmoids and the Eq. 2 settings training chose.
py::dict PaperModel(const ReferenceSet& set) {
  const SynthesisSettings& s = set.synthesis;
  py::dict d;
  d["sigmoids"] = set.sigmoids.size();
  d["selected"] = s.selected;
  d["method"] = s.method;
  py::dict scale, stiffness, context, junction, blend, relevel;
  for (LabialParam p : kAllLabialParams) {
    const auto i = static_cast<std::size_t>(p);
    scale[LabialParamName(p)] = s.paradigmatic_scale[i];
    stiffness[LabialParamName(p)] = s.stiffness[i];
    context[LabialParamName(p)] = s.context_vowel_targets[i];
    junction[LabialParamName(p)] = s.junction_incoming_weight[i];
    blend[LabialParamName(p)] = s.junction_blend[i];
    relevel[LabialParamName(p)] = s.junction_relevel[i];
  }
  d["paradigmatic_scale"] = scale;
  d["stiffness"] = stiffness;
  d["context_vowel_targets"] = context;
  d["junction_incoming_weight"] = junction;
  d["junction_blend"] = blend;
  d["junction_relevel"] = relevel;
  return d;
}

// Cohen & Massaro's dominance model as fitted in training: per parameter its phonemes' targets and
// dominance parameters (columns).
py::object DominanceModel(const ReferenceSet& set) {
  const DominanceModelData& m = set.dominance;
  if (!m.fitted) return py::none();
  py::dict d, params;
  d["exponent"] = m.exponent;
  d["window_s"] = m.window_s;
  for (LabialParam p : kAllLabialParams) {
    const auto i = static_cast<std::size_t>(p);
    if (!m.available[i]) continue;
    py::list phoneme, target, log_alpha, anticipation, carryover, offset, resistant;
    for (const DominancePhoneme& ph : m.phonemes[i]) {
      phoneme.append(ph.phoneme);
      target.append(ph.target_mm);
      log_alpha.append(ph.log_alpha);
      anticipation.append(ph.log_theta_anticipation);
      carryover.append(ph.log_theta_carryover);
      offset.append(ph.offset_s);
      resistant.append(ph.resistant);
    }
    py::dict t;
    t["phoneme"] = phoneme;
    t["target_mm"] = target;
    t["log_alpha"] = log_alpha;
    t["log_theta_anticipation"] = anticipation;
    t["log_theta_carryover"] = carryover;
    t["offset_s"] = offset;
    t["resistant"] = resistant;
    params[LabialParamName(p)] = t;
  }
  d["parameters"] = params;
  return d;
}

// The sliding-window regression: its frame step, features and, per parameter, K, L, lambda.
py::object WindowModelDict(const ReferenceSet& set) {
  const WindowModelData& m = set.window;
  if (!m.fitted) return py::none();
  py::dict d, params;
  d["step_s"] = m.step_s;
  d["features"] = m.features;
  d["method"] = m.method;
  for (LabialParam p : kAllLabialParams) {
    const WindowParamModel& w = m.params[static_cast<std::size_t>(p)];
    if (!w.fitted) continue;
    py::dict t;
    t["context_steps"] = w.context_steps;
    t["output_steps"] = w.output_steps;
    t["ridge"] = w.ridge;
    params[LabialParamName(p)] = t;
  }
  d["parameters"] = params;
  return d;
}

// One entry per synthesis model the set can hold: name -> what describes it. A model the set
// does not hold returns None and is left out. Add a line here for each new model.
const std::vector<std::pair<const char*, py::object (*)(const ReferenceSet&)>>& ModelTable() {
  static const std::vector<std::pair<const char*, py::object (*)(const ReferenceSet&)>> table = {
      {"paper", [](const ReferenceSet& set) -> py::object { return PaperModel(set); }},
      {"dominance", DominanceModel},
      {"window", WindowModelDict},
  };
  return table;
}

py::dict Models(const ReferenceSetHandle& h) {
  py::dict d;
  for (const auto& [name, describe] : ModelTable()) {
    py::object model = describe(*h.set);
    if (!model.is_none()) d[name] = model;
  }
  // What `auto` uses per parameter (its main model and every model's weight), with each model's
  // cross-validated RMSE (% of range) and auto's.
  const ModelChoice& choice = h.set->choice;
  py::dict automatic;
  for (LabialParam p : kAllLabialParams) {
    const auto i = static_cast<std::size_t>(p);
    py::dict entry, cv, weights;
    const ModelMix mix = choice.decided ? choice.mix : ModelMix::Single(SynthesisModel::kPaper);
    entry["model"] = SynthesisModelName(mix.Main(static_cast<int>(i)));
    for (SynthesisModel m : kAllSynthesisModels) {
      cv[SynthesisModelName(m)] = choice.cv_rmse_percent[i][static_cast<std::size_t>(m)];
      weights[SynthesisModelName(m)] = mix.weight[i][static_cast<std::size_t>(m)];
    }
    cv["auto"] = choice.auto_cv_rmse_percent[i];
    entry["cv_rmse_percent"] = cv;
    entry["weights"] = weights;
    automatic[LabialParamName(p)] = entry;
  }
  d["auto"] = automatic;
  return d;
}

}  // namespace

void BindReferenceSet(py::module_& m) {
  py::class_<ReferenceSetHandle>(
      m, "ReferenceSet", "A speaker's reference set (HDF5, from `labial train`), read-only.")
      .def(py::init([](const std::filesystem::path& path) {
             ReferenceSetHandle h;
             h.path = path;
             py::gil_scoped_release release;
             h.set = std::make_shared<const ReferenceSet>(ReadReferenceSet(path));
             return h;
           }),
           py::arg("path"),
           "Reads a reference set. Raises labial.DataError naming the file and the object for a "
           "missing, truncated or foreign file.")
      .def_property_readonly("path", [](const ReferenceSetHandle& h) { return h.path; })
      .def_property_readonly("metadata", &Metadata)
      .def_property_readonly("speaker",
                             [](const ReferenceSetHandle& h) { return h.set->metadata.speaker; })
      .def_property_readonly("language",
                             [](const ReferenceSetHandle& h) { return h.set->metadata.language; })
      .def_property_readonly(
          "params",
          [](const ReferenceSetHandle& h) {
            std::vector<std::string> out;
            for (LabialParam p : kAllLabialParams) {
              if (h.set->ranges[static_cast<std::size_t>(p)].available) {
                out.push_back(LabialParamName(p));
              }
            }
            return out;
          },
          "The parameters the set was trained on (LA, PR, ST, JA when all were available).")
      .def_property_readonly(
          "ranges",
          [](const ReferenceSetHandle& h) {
            py::dict d;
            for (LabialParam p : kAllLabialParams) {
              d[LabialParamName(p)] = Range(h.set->ranges[static_cast<std::size_t>(p)]);
            }
            return d;
          },
          "Per parameter, (min_mm, max_mm) over the training data, or None when unavailable.")
      .def_property_readonly(
          "keys",
          [](const ReferenceSetHandle& h) {
            std::vector<std::string> out;
            for (const auto& [key, s] : h.set->sigmoids) out.push_back(key.ToString());
            return out;
          },
          "The reference sigmoids' keys, \"PR:i k y\".")
      .def_property_readonly(
          "sigmoids",
          [](const ReferenceSetHandle& h) {
            py::dict d;
            for (const auto& [key, s] : h.set->sigmoids)
              d[py::str(key.ToString())] = SigmoidDict(s);
            return d;
          },
          "key -> the reference sigmoid (vi, vf mm; c 1/s; t0; fit errors; source items).")
      .def(
          "sigmoid",
          [](const ReferenceSetHandle& h, const std::string& key) {
            ReferenceKey parsed;
            if (!ReferenceKey::Parse(key, &parsed)) {
              throw py::value_error(fmt::format("'{}': a key reads \"PR:i k y\"", key));
            }
            const ReferenceSigmoid* s = h.set->Find(parsed);
            if (s == nullptr) throw py::key_error(key);
            return SigmoidDict(*s);
          },
          py::arg("key"), "The reference sigmoid of one key; KeyError when absent.")
      .def("sigmoid_table", &SigmoidTable,
           "Every sigmoid as columns (param, key, vi, vf, c, t0..., numbers as numpy arrays): "
           "pandas.DataFrame(refset.sigmoid_table()).")
      .def_property_readonly("statistics", &Statistics,
                             "The phoneme statistics as columns (phoneme, param, count, min_mm, "
                             "max_mm, mean_mm, centre_mean_mm, centre_sd_mm, context_sd_mm).")
      .def_property_readonly("vowels", &Vowels,
                             "Isolated vowels: phoneme -> mean_mm and sd_mm (LA PR ST JA), count.")
      .def_property_readonly("constraints", &Constraints,
                             "The constraint table (entries) and the ST-on-PR dependency.")
      .def_property_readonly("models", &Models,
                             "The synthesis models the set holds: name -> their settings.")
      .def_property_readonly(
          "closure", &Closure,
          "The speaker's closure (la_mm, over `segments` training bilabials) and the lips' "
          "contact (None in sets before format 5): onset_s and release_s map a neighbour's "
          "symbol, class (*vowel, *semivowel, *consonant, *pause) or * to (median offset s, "
          "bilabials), closing_mm_per_s and opening_mm_per_s the lips' speeds, margin_s how "
          "much longer synthesis holds a contact on each side (0 before format 9).")
      .def_property_readonly(
          "lag",
          [](const ReferenceSetHandle& h) {
            py::dict d;
            for (LabialParam p : kAllLabialParams) {
              d[LabialParamName(p)] = h.set->lag_s[static_cast<std::size_t>(p)];
            }
            return d;
          },
          "Per parameter, its lag behind the phones in seconds, measured in training: the "
          "paper's model reads and places the parameter that much after each phone (0 in sets "
          "before format 7 and with measure_lag=False).")
      .def("__len__", [](const ReferenceSetHandle& h) { return h.set->sigmoids.size(); })
      .def("__repr__", [](const ReferenceSetHandle& h) {
        return fmt::format("<labial.ReferenceSet {} speaker={} language={} sigmoids={}>",
                           h.path.string(), h.set->metadata.speaker, h.set->metadata.language,
                           h.set->sigmoids.size());
      });
}

}  // namespace labial::python
