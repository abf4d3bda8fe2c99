#include "training/reference_set.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/hdf5.h"

namespace labial {
namespace {

constexpr char kFormatName[] = "labial_reference_set";

std::vector<std::string> SplitSpaces(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string word;
  while (in >> word) out.push_back(word);
  return out;
}

std::string Join(const std::vector<std::string>& words, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += sep;
    out += words[i];
  }
  return out;
}

// A table of columns (parallel 1-D datasets) under one group, with a `count` attribute; a table
// with no rows has count 0 and no datasets (h5py then finds an empty group).
class TableWriter {
 public:
  TableWriter(const hdf5::Group& group, std::size_t rows) : group_(group) {
    group_.SetAttribute("count", static_cast<std::int64_t>(rows));
    rows_ = rows;
  }
  void Doubles(const std::string& name, const std::vector<double>& v, const char* unit = nullptr) {
    if (rows_ == 0) return;
    hdf5::Dataset d = group_.WriteVector(name, v);
    if (unit != nullptr) d.SetAttribute("unit", unit);
  }
  void Ints(const std::string& name, const std::vector<std::int64_t>& v) {
    if (rows_ == 0) return;
    group_.WriteVector(name, v);
  }
  void Strings(const std::string& name, const std::vector<std::string>& v) {
    if (rows_ == 0) return;
    group_.WriteStrings(name, v);
  }

 private:
  const hdf5::Group& group_;
  std::size_t rows_ = 0;
};

class TableReader {
 public:
  explicit TableReader(const hdf5::Group& group) : group_(group) {
    const std::int64_t n = group.ReadIntAttribute("count");
    if (n < 0) group.Fail(fmt::format("negative row count {}", n));
    rows_ = static_cast<std::size_t>(n);
  }
  std::size_t rows() const { return rows_; }
  std::vector<double> Doubles(const std::string& name) const {
    if (rows_ == 0) return {};
    return CheckSize(name, group_.ReadVector(name));
  }
  std::vector<std::int64_t> Ints(const std::string& name) const {
    if (rows_ == 0) return {};
    return CheckSize(name, group_.ReadIntVector(name));
  }
  std::vector<std::string> Strings(const std::string& name) const {
    if (rows_ == 0) return {};
    return CheckSize(name, group_.ReadStrings(name));
  }
  const hdf5::Group& group() const { return group_; }

 private:
  template <typename T>
  std::vector<T> CheckSize(const std::string& name, std::vector<T> v) const {
    if (v.size() != rows_) {
      group_.Fail(fmt::format("dataset '{}' has {} rows, expected {} (attribute count)", name,
                              v.size(), rows_));
    }
    return v;
  }
  const hdf5::Group& group_;
  std::size_t rows_ = 0;
};

// Ragged lists of strings: all values flattened, and row i spanning [start[i], start[i + 1]).
void WriteRagged(const hdf5::Group& group, const std::string& name,
                 const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::string> flat;
  std::vector<std::int64_t> start{0};
  for (const auto& r : rows) {
    flat.insert(flat.end(), r.begin(), r.end());
    start.push_back(static_cast<std::int64_t>(flat.size()));
  }
  if (rows.empty()) return;
  if (!flat.empty()) group.WriteStrings(name, flat);
  group.WriteVector(name + "_start", start);
}

std::vector<std::vector<std::string>> ReadRagged(const hdf5::Group& group, const std::string& name,
                                                 std::size_t rows) {
  std::vector<std::vector<std::string>> out(rows);
  if (rows == 0) return out;
  const std::vector<std::int64_t> start = group.ReadIntVector(name + "_start");
  if (start.size() != rows + 1) {
    group.Fail(
        fmt::format("dataset '{}_start' has {} values, expected {}", name, start.size(), rows + 1));
  }
  std::vector<std::string> flat;
  if (start.back() > 0) flat = group.ReadStrings(name);
  for (std::size_t i = 0; i < rows; ++i) {
    if (start[i] < 0 || start[i] > start[i + 1] ||
        start[i + 1] > static_cast<std::int64_t>(flat.size())) {
      group.Fail(fmt::format("dataset '{}_start' is not a valid index into '{}' at row {}", name,
                             name, i));
    }
    out[i].assign(flat.begin() + start[i], flat.begin() + start[i + 1]);
  }
  return out;
}

template <typename T, typename F>
std::vector<double> Column(const std::vector<T>& rows, F f) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (const T& r : rows) out.push_back(f(r));
  return out;
}

template <typename T, typename F>
std::vector<std::int64_t> IntColumn(const std::vector<T>& rows, F f) {
  std::vector<std::int64_t> out;
  out.reserve(rows.size());
  for (const T& r : rows) out.push_back(static_cast<std::int64_t>(f(r)));
  return out;
}

template <typename T, typename F>
std::vector<std::string> StringColumn(const std::vector<T>& rows, F f) {
  std::vector<std::string> out;
  out.reserve(rows.size());
  for (const T& r : rows) out.push_back(f(r));
  return out;
}

void WriteSigmoids(const hdf5::Group& root, const ReferenceSet& set) {
  hdf5::Group all = root.CreateGroup("sigmoids");
  for (LabialParam p : kAllLabialParams) {
    std::vector<const ReferenceSigmoid*> rows = set.SigmoidsOf(p);
    hdf5::Group g = all.CreateGroup(LabialParamName(p));
    TableWriter t(g, rows.size());
    t.Strings("key", StringColumn(rows, [](auto* r) { return r->key.PhonemeString(); }));
    t.Doubles("vi", Column(rows, [](auto* r) { return r->vi; }), "mm");
    t.Doubles("vf", Column(rows, [](auto* r) { return r->vf; }), "mm");
    t.Doubles("c", Column(rows, [](auto* r) { return r->c; }), "1/s");
    t.Doubles("t0_fraction", Column(rows, [](auto* r) { return r->t0.t0_fraction; }), "1");
    t.Doubles("t0_offset_s", Column(rows, [](auto* r) { return r->t0.t0_offset_s; }), "s");
    t.Doubles("gap_s", Column(rows, [](auto* r) { return r->t0.gap_s; }), "s");
    t.Doubles("first_duration_s", Column(rows, [](auto* r) { return r->first_duration_s; }), "s");
    t.Doubles("last_duration_s", Column(rows, [](auto* r) { return r->last_duration_s; }), "s");
    t.Doubles("rms_mm", Column(rows, [](auto* r) { return r->rms_mm; }), "mm");
    t.Doubles("rms_percent", Column(rows, [](auto* r) { return r->rms_percent; }), "%");
    t.Doubles("max_rms_percent", Column(rows, [](auto* r) { return r->max_rms_percent; }), "%");
    t.Ints("num_samples", IntColumn(rows, [](auto* r) { return r->num_samples; }));
    t.Ints("num_recordings", IntColumn(rows, [](auto* r) { return r->num_recordings(); }));
    t.Doubles("vi_sd", Column(rows, [](auto* r) { return r->vi_sd; }), "mm");
    t.Doubles("vf_sd", Column(rows, [](auto* r) { return r->vf_sd; }), "mm");
    t.Doubles("c_sd", Column(rows, [](auto* r) { return r->c_sd; }), "1/s");
    t.Doubles("t0_fraction_sd", Column(rows, [](auto* r) { return r->t0_fraction_sd; }), "1");
    t.Doubles("t0_offset_sd", Column(rows, [](auto* r) { return r->t0_offset_sd; }), "s");
    std::vector<std::vector<std::string>> sources;
    for (auto* r : rows) sources.push_back(r->source_items);
    WriteRagged(g, "source_items", sources);
  }
}

void ReadSigmoids(const hdf5::Group& root, ReferenceSet* set) {
  hdf5::Group all = root.OpenGroup("sigmoids");
  for (LabialParam p : kAllLabialParams) {
    hdf5::Group g = all.OpenGroup(LabialParamName(p));
    TableReader t(g);
    const std::size_t n = t.rows();
    const auto key = t.Strings("key");
    const auto vi = t.Doubles("vi"), vf = t.Doubles("vf"), c = t.Doubles("c");
    const auto frac = t.Doubles("t0_fraction"), off = t.Doubles("t0_offset_s"),
               gap = t.Doubles("gap_s");
    const auto first = t.Doubles("first_duration_s"), last = t.Doubles("last_duration_s");
    const auto rms = t.Doubles("rms_mm"), rms_pc = t.Doubles("rms_percent"),
               max_pc = t.Doubles("max_rms_percent");
    const auto samples = t.Ints("num_samples");
    const auto vi_sd = t.Doubles("vi_sd"), vf_sd = t.Doubles("vf_sd"), c_sd = t.Doubles("c_sd"),
               frac_sd = t.Doubles("t0_fraction_sd"), off_sd = t.Doubles("t0_offset_sd");
    const auto sources = ReadRagged(g, "source_items", n);
    for (std::size_t i = 0; i < n; ++i) {
      ReferenceSigmoid r;
      r.key.param = p;
      r.key.phonemes = SplitSpaces(key[i]);
      if (r.key.phonemes.size() < 2) {
        g.Fail(fmt::format("row {}: key '{}' has fewer than two phonemes", i, key[i]));
      }
      r.vi = vi[i];
      r.vf = vf[i];
      r.c = c[i];
      r.t0 = RelativeT0{frac[i], off[i], gap[i]};
      r.first_duration_s = first[i];
      r.last_duration_s = last[i];
      r.rms_mm = rms[i];
      r.rms_percent = rms_pc[i];
      r.max_rms_percent = max_pc[i];
      r.num_samples = static_cast<std::size_t>(std::max<std::int64_t>(0, samples[i]));
      r.source_items = sources[i];
      r.vi_sd = vi_sd[i];
      r.vf_sd = vf_sd[i];
      r.c_sd = c_sd[i];
      r.t0_fraction_sd = frac_sd[i];
      r.t0_offset_sd = off_sd[i];
      if (!set->sigmoids.emplace(r.key, r).second) {
        g.Fail(fmt::format("row {}: duplicate key '{}'", i, key[i]));
      }
    }
  }
}

struct ContextRow {
  std::string phoneme;
  std::string context;
  const ValueStats* stats;
};

void WriteValueStats(TableWriter& t, const std::vector<const ValueStats*>& rows) {
  t.Ints("count", IntColumn(rows, [](auto* s) { return s->count; }));
  t.Doubles("min_mm", Column(rows, [](auto* s) { return s->min_mm; }), "mm");
  t.Doubles("max_mm", Column(rows, [](auto* s) { return s->max_mm; }), "mm");
  t.Doubles("mean_mm", Column(rows, [](auto* s) { return s->mean_mm; }), "mm");
  t.Doubles("centre_mean_mm", Column(rows, [](auto* s) { return s->centre_mean_mm; }), "mm");
  t.Doubles("centre_sd_mm", Column(rows, [](auto* s) { return s->centre_sd_mm; }), "mm");
}

std::vector<ValueStats> ReadValueStats(const TableReader& t) {
  const auto count = t.Ints("count");
  const auto mn = t.Doubles("min_mm"), mx = t.Doubles("max_mm"), mean = t.Doubles("mean_mm"),
             cm = t.Doubles("centre_mean_mm"), csd = t.Doubles("centre_sd_mm");
  std::vector<ValueStats> out(t.rows());
  for (std::size_t i = 0; i < t.rows(); ++i) {
    out[i] = ValueStats{static_cast<std::size_t>(std::max<std::int64_t>(0, count[i])),
                        mn[i],
                        mx[i],
                        mean[i],
                        cm[i],
                        csd[i]};
  }
  return out;
}

void WritePhonemeStats(const hdf5::Group& root, const ReferenceSet& set) {
  hdf5::Group all = root.CreateGroup("phoneme_stats");
  for (LabialParam p : kAllLabialParams) {
    std::vector<const PhonemeStats*> rows;
    for (const PhonemeStats& s : set.phoneme_stats) {
      if (s.param == p) rows.push_back(&s);
    }
    hdf5::Group g = all.CreateGroup(LabialParamName(p));
    TableWriter t(g, rows.size());
    t.Strings("phoneme", StringColumn(rows, [](auto* s) { return s->phoneme; }));
    std::vector<const ValueStats*> values;
    for (auto* s : rows) values.push_back(&s->all);
    WriteValueStats(t, values);
    t.Doubles("context_sd_mm", Column(rows, [](auto* s) { return s->context_sd_mm; }), "mm");
    std::vector<ContextRow> ctx;
    for (auto* s : rows) {
      for (const auto& [name, stats] : s->by_context) ctx.push_back({s->phoneme, name, &stats});
    }
    hdf5::Group cg = g.CreateGroup("contexts");
    TableWriter ct(cg, ctx.size());
    ct.Strings("phoneme", StringColumn(ctx, [](const ContextRow& r) { return r.phoneme; }));
    ct.Strings("context", StringColumn(ctx, [](const ContextRow& r) { return r.context; }));
    std::vector<const ValueStats*> cvalues;
    for (const ContextRow& r : ctx) cvalues.push_back(r.stats);
    WriteValueStats(ct, cvalues);
  }
}

void ReadPhonemeStats(const hdf5::Group& root, ReferenceSet* set) {
  hdf5::Group all = root.OpenGroup("phoneme_stats");
  for (LabialParam p : kAllLabialParams) {
    hdf5::Group g = all.OpenGroup(LabialParamName(p));
    TableReader t(g);
    const auto phoneme = t.Strings("phoneme");
    const auto values = ReadValueStats(t);
    const auto context_sd = t.Doubles("context_sd_mm");
    std::map<std::string, std::size_t> index;
    const std::size_t base = set->phoneme_stats.size();
    for (std::size_t i = 0; i < t.rows(); ++i) {
      PhonemeStats s;
      s.phoneme = phoneme[i];
      s.param = p;
      s.all = values[i];
      s.context_sd_mm = context_sd[i];
      index[s.phoneme] = base + i;
      set->phoneme_stats.push_back(std::move(s));
    }
    hdf5::Group cg = g.OpenGroup("contexts");
    TableReader ct(cg);
    const auto cphoneme = ct.Strings("phoneme"), context = ct.Strings("context");
    const auto cvalues = ReadValueStats(ct);
    for (std::size_t i = 0; i < ct.rows(); ++i) {
      auto it = index.find(cphoneme[i]);
      if (it == index.end()) {
        cg.Fail(fmt::format("row {}: phoneme '{}' has no row in the parent table", i, cphoneme[i]));
      }
      set->phoneme_stats[it->second].by_context[context[i]] = cvalues[i];
    }
  }
}

Eigen::MatrixXd ArraysToMatrix(const std::vector<const std::array<double, kNumLabialParams>*>& a) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(a.size()), kNumLabialParams);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < kNumLabialParams; ++k) m(static_cast<Eigen::Index>(i), k) = (*a[i])[k];
  }
  return m;
}

void WriteVowels(const hdf5::Group& root, const ReferenceSet& set) {
  hdf5::Group g = root.CreateGroup("vowels");
  std::vector<const VowelReference*> rows;
  for (const auto& [name, v] : set.vowels) rows.push_back(&v);
  TableWriter t(g, rows.size());
  g.SetAttribute("columns", std::vector<std::string>{"LA", "PR", "ST", "JA"});
  t.Strings("phoneme", StringColumn(rows, [](auto* v) { return v->phoneme; }));
  t.Ints("count", IntColumn(rows, [](auto* v) { return v->count; }));
  if (!rows.empty()) {
    std::vector<const std::array<double, kNumLabialParams>*> mean, sd;
    for (auto* v : rows) {
      mean.push_back(&v->mean_mm);
      sd.push_back(&v->sd_mm);
    }
    g.WriteMatrix("mean_mm", ArraysToMatrix(mean)).SetAttribute("unit", "mm");
    g.WriteMatrix("sd_mm", ArraysToMatrix(sd)).SetAttribute("unit", "mm");
  }
  std::vector<std::vector<std::string>> sources;
  for (auto* v : rows) sources.push_back(v->source_items);
  WriteRagged(g, "source_items", sources);
}

void ReadVowels(const hdf5::Group& root, ReferenceSet* set) {
  hdf5::Group g = root.OpenGroup("vowels");
  TableReader t(g);
  const std::size_t n = t.rows();
  if (n == 0) return;
  const auto phoneme = t.Strings("phoneme");
  const auto count = t.Ints("count");
  const Eigen::MatrixXd mean = g.ReadMatrix("mean_mm"), sd = g.ReadMatrix("sd_mm");
  if (mean.rows() != static_cast<Eigen::Index>(n) || mean.cols() != kNumLabialParams ||
      sd.rows() != mean.rows() || sd.cols() != mean.cols()) {
    g.Fail(fmt::format("mean_mm/sd_mm must be {} x 4", n));
  }
  const auto sources = ReadRagged(g, "source_items", n);
  for (std::size_t i = 0; i < n; ++i) {
    VowelReference v;
    v.phoneme = phoneme[i];
    v.count = static_cast<std::size_t>(std::max<std::int64_t>(0, count[i]));
    for (int k = 0; k < kNumLabialParams; ++k) {
      v.mean_mm[k] = mean(static_cast<Eigen::Index>(i), k);
      v.sd_mm[k] = sd(static_cast<Eigen::Index>(i), k);
    }
    v.source_items = sources[i];
    set->vowels[v.phoneme] = v;
  }
}

void WriteConstraints(const hdf5::Group& root, const ReferenceSet& set) {
  hdf5::Group g = root.CreateGroup("constraints");
  const auto& rows = set.constraints.entries;
  TableWriter t(g, rows.size());
  t.Strings("phoneme", StringColumn(rows, [](const ConstraintEntry& e) { return e.phoneme; }));
  t.Strings("param", StringColumn(rows, [](const ConstraintEntry& e) {
              return std::string(LabialParamName(e.param));
            }));
  t.Ints("prior", IntColumn(rows, [](const ConstraintEntry& e) { return e.prior ? 1 : 0; }));
  t.Ints("constrains",
         IntColumn(rows, [](const ConstraintEntry& e) { return e.constrains ? 1 : 0; }));
  t.Doubles("spread_percent",
            Column(rows, [](const ConstraintEntry& e) { return e.spread_percent; }), "%");
  t.Doubles("context_spread_percent",
            Column(rows, [](const ConstraintEntry& e) { return e.context_spread_percent; }), "%");
  t.Ints("count", IntColumn(rows, [](const ConstraintEntry& e) { return e.count; }));
  t.Strings("reason", StringColumn(rows, [](const ConstraintEntry& e) { return e.reason; }));
  // Convenience: per parameter, the phonemes that constrain it (incl. the ST-on-PR rule).
  for (LabialParam p : kAllLabialParams) {
    std::vector<std::string> list;
    for (const ConstraintEntry& e : rows) {
      if (e.param == p && set.constraints.Constrains(e.phoneme, p)) list.push_back(e.phoneme);
    }
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    g.SetAttribute(std::string("constraining_") + LabialParamName(p), Join(list, " "));
  }
  hdf5::Group d = g.CreateGroup("st_on_pr");
  const StOnPrDependency& s = set.constraints.st_on_pr;
  d.SetAttribute("used", static_cast<std::int64_t>(s.used ? 1 : 0));
  d.SetAttribute("slope", s.slope);
  d.SetAttribute("intercept_mm", s.intercept_mm);
  d.SetAttribute("correlation", s.correlation);
  d.SetAttribute("num_samples", static_cast<std::int64_t>(s.num_samples));
}

void ReadConstraints(const hdf5::Group& root, ReferenceSet* set) {
  hdf5::Group g = root.OpenGroup("constraints");
  TableReader t(g);
  const auto phoneme = t.Strings("phoneme"), param = t.Strings("param"),
             reason = t.Strings("reason");
  const auto prior = t.Ints("prior"), constrains = t.Ints("constrains"), count = t.Ints("count");
  const auto spread = t.Doubles("spread_percent"), cspread = t.Doubles("context_spread_percent");
  for (std::size_t i = 0; i < t.rows(); ++i) {
    ConstraintEntry e;
    e.phoneme = phoneme[i];
    if (!ParseLabialParam(param[i], &e.param)) {
      g.Fail(
          fmt::format("row {}: unknown parameter '{}' (expected LA, PR, ST or JA)", i, param[i]));
    }
    e.prior = prior[i] != 0;
    e.constrains = constrains[i] != 0;
    e.spread_percent = spread[i];
    e.context_spread_percent = cspread[i];
    e.count = static_cast<std::size_t>(std::max<std::int64_t>(0, count[i]));
    e.reason = reason[i];
    set->constraints.entries.push_back(std::move(e));
  }
  hdf5::Group d = g.OpenGroup("st_on_pr");
  StOnPrDependency& s = set->constraints.st_on_pr;
  s.used = d.ReadIntAttribute("used") != 0;
  s.slope = d.ReadDoubleAttribute("slope");
  s.intercept_mm = d.ReadDoubleAttribute("intercept_mm");
  s.correlation = d.ReadDoubleAttribute("correlation");
  s.num_samples =
      static_cast<std::size_t>(std::max<std::int64_t>(0, d.ReadIntAttribute("num_samples")));
}

std::string ModelList(const std::array<SynthesisModel, kNumLabialParams>& models) {
  std::vector<std::string> names;
  for (SynthesisModel m : models) names.emplace_back(SynthesisModelName(m));
  return Join(names, " ");
}

void WriteDominance(const hdf5::Group& models, const DominanceModelData& d) {
  hdf5::Group g = models.CreateGroup("dominance");
  g.SetAttribute("fitted", static_cast<std::int64_t>(d.fitted ? 1 : 0));
  g.SetAttribute("exponent", d.exponent);
  g.SetAttribute("window_s", d.window_s);
  g.SetAttribute("available", std::vector<std::int64_t>(d.available.begin(), d.available.end()));
  g.SetAttribute("default_target_mm",
                 std::vector<double>(d.default_target_mm.begin(), d.default_target_mm.end()));
  for (LabialParam p : kAllLabialParams) {
    const auto& rows = d.phonemes[static_cast<int>(p)];
    hdf5::Group pg = g.CreateGroup(LabialParamName(p));
    TableWriter t(pg, rows.size());
    t.Strings("phoneme", StringColumn(rows, [](const DominancePhoneme& r) { return r.phoneme; }));
    t.Doubles("target_mm", Column(rows, [](const DominancePhoneme& r) { return r.target_mm; }),
              "mm");
    t.Doubles("log_alpha", Column(rows, [](const DominancePhoneme& r) { return r.log_alpha; }));
    t.Doubles("log_theta_anticipation",
              Column(rows, [](const DominancePhoneme& r) { return r.log_theta_anticipation; }));
    t.Doubles("log_theta_carryover",
              Column(rows, [](const DominancePhoneme& r) { return r.log_theta_carryover; }));
    t.Doubles("offset_s", Column(rows, [](const DominancePhoneme& r) { return r.offset_s; }), "s");
    t.Doubles("resistance_logit",
              Column(rows, [](const DominancePhoneme& r) { return r.resistance_logit; }));
    t.Ints("resistant",
           IntColumn(rows, [](const DominancePhoneme& r) { return r.resistant ? 1 : 0; }));
  }
}

void ReadDominance(const hdf5::Group& models, DominanceModelData* d) {
  hdf5::Group g = models.OpenGroup("dominance");
  d->fitted = g.ReadIntAttribute("fitted") != 0;
  d->exponent = g.ReadDoubleAttribute("exponent");
  d->window_s = g.ReadDoubleAttribute("window_s");
  const auto available = g.ReadIntVectorAttribute("available");
  const auto target = g.ReadDoubleVectorAttribute("default_target_mm");
  if (available.size() != kNumLabialParams || target.size() != kNumLabialParams) {
    g.Fail("available and default_target_mm need 4 values each (LA PR ST JA)");
  }
  if (d->fitted && !(d->exponent > 0.0 && d->window_s > 0.0)) {
    g.Fail("exponent and window_s must be > 0");
  }
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    d->available[pi] = available[pi] != 0;
    d->default_target_mm[pi] = target[pi];
    hdf5::Group pg = g.OpenGroup(LabialParamName(p));
    TableReader t(pg);
    const auto phoneme = t.Strings("phoneme");
    const auto tg = t.Doubles("target_mm"), la = t.Doubles("log_alpha"),
               ta = t.Doubles("log_theta_anticipation"), tc = t.Doubles("log_theta_carryover"),
               off = t.Doubles("offset_s"), rho = t.Doubles("resistance_logit");
    const auto resistant = t.Ints("resistant");
    for (std::size_t i = 0; i < t.rows(); ++i) {
      d->phonemes[pi].push_back(DominancePhoneme{phoneme[i], tg[i], la[i], ta[i], tc[i], off[i],
                                                 rho[i], resistant[i] != 0});
    }
  }
}

void WriteWindow(const hdf5::Group& models, const WindowModelData& w) {
  hdf5::Group g = models.CreateGroup("window");
  g.SetAttribute("fitted", static_cast<std::int64_t>(w.fitted ? 1 : 0));
  g.SetAttribute("step_s", w.step_s);
  g.SetAttribute("features", w.features.empty() ? std::vector<std::string>{""} : w.features);
  g.SetAttribute("num_features", static_cast<std::int64_t>(w.features.size()));
  g.SetAttribute("method", w.method);
  for (LabialParam p : kAllLabialParams) {
    const WindowParamModel& m = w.params[static_cast<int>(p)];
    hdf5::Group pg = g.CreateGroup(LabialParamName(p));
    pg.SetAttribute("fitted", static_cast<std::int64_t>(m.fitted ? 1 : 0));
    pg.SetAttribute("context_steps", static_cast<std::int64_t>(m.context_steps));
    pg.SetAttribute("output_steps", static_cast<std::int64_t>(m.output_steps));
    pg.SetAttribute("ridge", m.ridge);
    pg.SetAttribute("min_mm", m.min_mm);
    pg.SetAttribute("max_mm", m.max_mm);
    if (m.fitted) pg.WriteMatrix("weights", m.weights).SetAttribute("unit", "mm");
  }
}

void ReadWindow(const hdf5::Group& models, WindowModelData* w) {
  hdf5::Group g = models.OpenGroup("window");
  w->fitted = g.ReadIntAttribute("fitted") != 0;
  w->step_s = g.ReadDoubleAttribute("step_s");
  const std::int64_t num_features = g.ReadIntAttribute("num_features");
  w->features = g.ReadStringVectorAttribute("features");
  if (num_features == 0) w->features.clear();
  if (static_cast<std::int64_t>(w->features.size()) != num_features) {
    g.Fail(fmt::format("features has {} names, num_features says {}", w->features.size(),
                       num_features));
  }
  w->method = g.ReadStringAttribute("method");
  if (w->fitted && !(w->step_s > 0.0 && num_features > 0)) {
    g.Fail("a fitted window model needs step_s > 0 and at least one feature");
  }
  for (LabialParam p : kAllLabialParams) {
    WindowParamModel& m = w->params[static_cast<int>(p)];
    hdf5::Group pg = g.OpenGroup(LabialParamName(p));
    m.fitted = pg.ReadIntAttribute("fitted") != 0;
    m.context_steps = static_cast<int>(pg.ReadIntAttribute("context_steps"));
    m.output_steps = static_cast<int>(pg.ReadIntAttribute("output_steps"));
    m.ridge = pg.ReadDoubleAttribute("ridge");
    m.min_mm = pg.ReadDoubleAttribute("min_mm");
    m.max_mm = pg.ReadDoubleAttribute("max_mm");
    if (!m.fitted) continue;
    if (m.context_steps < 0 || m.output_steps < 0) pg.Fail("negative context_steps/output_steps");
    m.weights = pg.ReadMatrix("weights");
    const Eigen::Index rows = (2 * m.context_steps + 1) * num_features + 1;
    if (m.weights.rows() != rows || m.weights.cols() != 2 * m.output_steps + 1) {
      pg.Fail(fmt::format("weights is {} x {}, expected {} x {} ((2K + 1) F + 1 by 2L + 1)",
                          m.weights.rows(), m.weights.cols(), rows, 2 * m.output_steps + 1));
    }
  }
}

// A contact timing table: the medians (s, with the keys as an attribute) and the counts, in key
// order; nothing for an empty table (no bilabial measured).
void WriteContactTable(const hdf5::Group& g, const std::string& name,
                       const std::map<std::string, ContactTiming::Median>& table) {
  if (table.empty()) return;
  std::vector<std::string> keys;
  std::vector<double> medians;
  std::vector<std::int64_t> counts;
  for (const auto& [key, m] : table) {
    keys.push_back(key);
    medians.push_back(m.s);
    counts.push_back(static_cast<std::int64_t>(m.count));
  }
  const hdf5::Dataset d = g.WriteVector(name + "_s", medians);
  d.SetAttribute("keys", keys);
  d.SetAttribute("unit", "s");
  g.WriteVector(name + "_count", counts);
}

std::map<std::string, ContactTiming::Median> ReadContactTable(const hdf5::Group& g,
                                                              const std::string& name) {
  std::map<std::string, ContactTiming::Median> table;
  if (!g.HasDataset(name + "_s")) return table;
  const std::vector<double> medians = g.ReadVector(name + "_s");
  const std::vector<std::int64_t> counts = g.ReadIntVector(name + "_count");
  const std::vector<std::string> keys =
      g.OpenDataset(name + "_s").ReadStringVectorAttribute("keys");
  if (keys.size() != medians.size() || counts.size() != medians.size()) {
    g.Fail(fmt::format("{}: {} keys, {} medians and {} counts (one each per key)", name,
                       keys.size(), medians.size(), counts.size()));
  }
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (!std::isfinite(medians[i]) || counts[i] < 1) {
      g.Fail(fmt::format("{}: key '{}' needs a finite median and a count >= 1", name, keys[i]));
    }
    table[keys[i]] = {medians[i], static_cast<std::size_t>(counts[i])};
  }
  return table;
}

void WriteModels(const hdf5::Group& root, const ReferenceSet& set) {
  hdf5::Group g = root.CreateGroup("models");
  const ModelChoice& c = set.choice;
  g.SetAttribute("columns", std::string("LA PR ST JA"));
  g.SetAttribute("choice_decided", static_cast<std::int64_t>(c.decided ? 1 : 0));
  std::array<SynthesisModel, kNumLabialParams> main{};
  for (int p = 0; p < kNumLabialParams; ++p) main[p] = c.mix.Main(p);
  g.SetAttribute("choice", ModelList(main));
  g.SetAttribute("choice_method", c.method);
  g.SetAttribute("models", std::string("paper dominance window"));
  Eigen::MatrixXd cv(kNumLabialParams, kNumSynthesisModels);
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (int m = 0; m < kNumSynthesisModels; ++m) cv(p, m) = c.cv_rmse_percent[p][m];
  }
  g.WriteMatrix("cv_rmse_percent", cv).SetAttribute("unit", "%");
  Eigen::MatrixXd weights(kNumLabialParams, kNumSynthesisModels);
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (int m = 0; m < kNumSynthesisModels; ++m) weights(p, m) = c.mix.weight[p][m];
  }
  g.WriteMatrix("weights", weights);
  g.WriteVector("auto_cv_rmse_percent",
                std::vector<double>(c.auto_cv_rmse_percent.begin(), c.auto_cv_rmse_percent.end()))
      .SetAttribute("unit", "%");
  g.SetAttribute("closure_la_mm", set.closure.la_mm);
  g.SetAttribute("closure_segments", static_cast<std::int64_t>(set.closure.segments));
  WriteContactTable(g, "contact_onset", set.closure.timing.onset);
  WriteContactTable(g, "contact_release", set.closure.timing.release);
  g.SetAttribute("contact_closing_mm_per_s", set.closure.timing.closing_mm_per_s);
  g.SetAttribute("contact_opening_mm_per_s", set.closure.timing.opening_mm_per_s);
  g.SetAttribute("contact_margin_s", set.closure.timing.margin_s);
  WriteDominance(g, set.dominance);
  WriteWindow(g, set.window);
}

void ReadModels(const hdf5::Group& root, int format_version, ReferenceSet* set) {
  hdf5::Group g = root.OpenGroup("models");
  ModelChoice& c = set->choice;
  c.decided = g.ReadIntAttribute("choice_decided") != 0;
  const std::vector<std::string> names = SplitSpaces(g.ReadStringAttribute("choice"));
  if (names.size() != kNumLabialParams) g.Fail("choice needs 4 model names (LA PR ST JA)");
  std::array<SynthesisModel, kNumLabialParams> main{};
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!ParseSynthesisModel(names[p], &main[p])) {
      g.Fail(fmt::format("choice: '{}' is not paper, dominance or window", names[p]));
    }
  }
  c.method = g.ReadStringAttribute("choice_method");
  const Eigen::MatrixXd cv = g.ReadMatrix("cv_rmse_percent");
  if (cv.rows() != kNumLabialParams || cv.cols() != kNumSynthesisModels) {
    g.Fail("cv_rmse_percent must be 4 x 3 (parameters by models)");
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (int m = 0; m < kNumSynthesisModels; ++m) c.cv_rmse_percent[p][m] = cv(p, m);
  }
  if (format_version >= 4) {
    const Eigen::MatrixXd weights = g.ReadMatrix("weights");
    if (weights.rows() != kNumLabialParams || weights.cols() != kNumSynthesisModels) {
      g.Fail("weights must be 4 x 3 (parameters by models)");
    }
    for (int p = 0; p < kNumLabialParams; ++p) {
      for (int m = 0; m < kNumSynthesisModels; ++m) c.mix.weight[p][m] = weights(p, m);
    }
    if (!c.mix.Valid()) g.Fail("weights: each row must be >= 0 and sum to 1");
    const std::vector<double> auto_cv = g.ReadVector("auto_cv_rmse_percent");
    if (auto_cv.size() != kNumLabialParams) g.Fail("auto_cv_rmse_percent needs 4 values");
    std::copy(auto_cv.begin(), auto_cv.end(), c.auto_cv_rmse_percent.begin());
  } else {
    // Format 3: auto's choice alone, with weight 1, and so its held-out error.
    c.mix = ModelMix::Single(main);
    for (int p = 0; p < kNumLabialParams; ++p) {
      c.auto_cv_rmse_percent[p] = c.cv_rmse_percent[p][static_cast<int>(main[p])];
    }
  }
  set->closure.la_mm = g.ReadDoubleAttribute("closure_la_mm");
  set->closure.segments =
      static_cast<std::size_t>(std::max<std::int64_t>(0, g.ReadIntAttribute("closure_segments")));
  if (format_version >= 5) {
    set->closure.timing.onset = ReadContactTable(g, "contact_onset");
    set->closure.timing.release = ReadContactTable(g, "contact_release");
    ContactTiming& t = set->closure.timing;
    t.closing_mm_per_s = g.ReadDoubleAttribute("contact_closing_mm_per_s");
    t.opening_mm_per_s = g.ReadDoubleAttribute("contact_opening_mm_per_s");
    if (!(t.closing_mm_per_s > 0.0) || !(t.opening_mm_per_s > 0.0)) {
      g.Fail("contact_closing_mm_per_s and contact_opening_mm_per_s must be > 0");
    }
    if (format_version >= 9) {
      t.margin_s = g.ReadDoubleAttribute("contact_margin_s");
      if (!(t.margin_s >= 0.0) || !std::isfinite(t.margin_s)) {
        g.Fail(fmt::format("contact_margin_s is {}, expected a finite value >= 0 (s)", t.margin_s));
      }
    }
  }
  ReadDominance(g, &set->dominance);
  ReadWindow(g, &set->window);
  const std::array<bool, kNumSynthesisModels> present = {true, set->dominance.fitted,
                                                         set->window.fitted};
  for (int p = 0; p < kNumLabialParams; ++p) {
    for (SynthesisModel m : kAllSynthesisModels) {
      if (c.mix.Uses(p, m) && !present[static_cast<int>(m)]) {
        g.Fail(fmt::format("auto's {} uses the {} model, which the set does not hold",
                           LabialParamName(static_cast<LabialParam>(p)), SynthesisModelName(m)));
      }
    }
  }
}

}  // namespace

const char* SynthesisModelName(SynthesisModel model) {
  switch (model) {
    case SynthesisModel::kPaper:
      return "paper";
    case SynthesisModel::kDominance:
      return "dominance";
    case SynthesisModel::kWindow:
      return "window";
  }
  return "?";
}

bool ParseSynthesisModel(const std::string& text, SynthesisModel* model) {
  for (SynthesisModel m : kAllSynthesisModels) {
    if (text == SynthesisModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

ModelMix ModelMix::Single(SynthesisModel model) {
  ModelMix mix;
  for (auto& w : mix.weight) w[static_cast<int>(model)] = 1.0;
  return mix;
}

ModelMix ModelMix::Single(const std::array<SynthesisModel, kNumLabialParams>& models) {
  ModelMix mix;
  for (int p = 0; p < kNumLabialParams; ++p) mix.weight[p][static_cast<int>(models[p])] = 1.0;
  return mix;
}

bool ModelMix::Uses(int p, SynthesisModel model) const {
  return weight[p][static_cast<int>(model)] > 0.0;
}

bool ModelMix::Uses(SynthesisModel model) const {
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (Uses(p, model)) return true;
  }
  return false;
}

SynthesisModel ModelMix::Main(int p) const {
  SynthesisModel best = SynthesisModel::kPaper;
  for (SynthesisModel m : kAllSynthesisModels) {
    if (weight[p][static_cast<int>(m)] > weight[p][static_cast<int>(best)]) best = m;
  }
  return best;
}

std::string ModelMix::Describe(int p) const {
  if (weight[p][static_cast<int>(Main(p))] == 1.0) return SynthesisModelName(Main(p));
  std::string out;
  for (SynthesisModel m : kAllSynthesisModels) {
    if (!Uses(p, m)) continue;
    out += fmt::format("{}{:.2f} {}", out.empty() ? "" : " + ", weight[p][static_cast<int>(m)],
                       SynthesisModelName(m));
  }
  return out;
}

std::string ModelMix::Describe() const {
  std::string out;
  for (LabialParam param : kAllLabialParams) {
    if (!out.empty()) out += ", ";
    out += fmt::format("{} {}", LabialParamName(param), Describe(static_cast<int>(param)));
  }
  return out;
}

bool ModelMix::Valid() const {
  for (const auto& w : weight) {
    double sum = 0.0;
    for (double x : w) {
      if (!std::isfinite(x) || x < 0.0) return false;
      sum += x;
    }
    if (std::abs(sum - 1.0) > 1e-9) return false;
  }
  return true;
}

std::string ReferenceKey::PhonemeString() const { return Join(phonemes, " "); }

std::optional<double> ReferenceSetMetadata::NumericTrainingOption(const std::string& name) const {
  const auto it = training_options.find(name);
  if (it == training_options.end()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string ReferenceKey::ToString() const {
  return std::string(LabialParamName(param)) + ":" + PhonemeString();
}

bool ReferenceKey::Parse(const std::string& text, ReferenceKey* key) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  ReferenceKey k;
  if (!ParseLabialParam(text.substr(0, colon), &k.param)) return false;
  k.phonemes = SplitSpaces(text.substr(colon + 1));
  if (k.phonemes.size() < 2) return false;
  *key = std::move(k);
  return true;
}

const ConstraintEntry* ConstraintTable::Find(const std::string& phoneme, LabialParam param) const {
  for (const ConstraintEntry& e : entries) {
    if (e.param == param && e.phoneme == phoneme) return &e;
  }
  return nullptr;
}

bool ConstraintTable::Constrains(const std::string& phoneme, LabialParam param) const {
  const ConstraintEntry* e = Find(phoneme, param);
  if (e != nullptr && e->constrains) return true;
  if (param == LabialParam::kST && st_on_pr.used) {
    const ConstraintEntry* pr = Find(phoneme, LabialParam::kPR);
    return pr != nullptr && pr->constrains;
  }
  return false;
}

const ReferenceSigmoid* ReferenceSet::Find(const ReferenceKey& key) const {
  auto it = sigmoids.find(key);
  return it == sigmoids.end() ? nullptr : &it->second;
}

const ReferenceSigmoid* ReferenceSet::Find(LabialParam param,
                                           const std::vector<std::string>& phonemes) const {
  return Find(ReferenceKey{param, phonemes});
}

const ReferenceSigmoid* ReferenceSet::Find(LabialParam param,
                                           const std::string& phoneme_string) const {
  return Find(ReferenceKey{param, SplitSpaces(phoneme_string)});
}

const PhonemeStats* ReferenceSet::FindStats(const std::string& phoneme, LabialParam param) const {
  for (const PhonemeStats& s : phoneme_stats) {
    if (s.param == param && s.phoneme == phoneme) return &s;
  }
  return nullptr;
}

const VowelReference* ReferenceSet::FindVowel(const std::string& phoneme) const {
  auto it = vowels.find(phoneme);
  return it == vowels.end() ? nullptr : &it->second;
}

std::vector<const ReferenceSigmoid*> ReferenceSet::SigmoidsOf(LabialParam param) const {
  std::vector<const ReferenceSigmoid*> out;
  for (const auto& [key, s] : sigmoids) {
    if (key.param == param) out.push_back(&s);
  }
  return out;
}

void WriteReferenceSet(const std::filesystem::path& path, const ReferenceSet& set) {
  hdf5::FileWriter writer(path);
  {
    const hdf5::Group& root = writer.root();
    const ReferenceSetMetadata& m = set.metadata;
    root.SetAttribute("labial_format", kFormatName);
    root.SetAttribute("format_version", static_cast<std::int64_t>(ReferenceSet::kFormatVersion));
    root.SetAttribute("speaker", m.speaker);
    root.SetAttribute("language", m.language);
    root.SetAttribute("tool_version", m.tool_version);
    root.SetAttribute("manifest_sha256", m.manifest_sha256);
    root.SetAttribute("created_utc", m.created_utc);
    root.SetAttribute("c_unit", "1/s");
    root.SetAttribute("value_unit", "mm");
    root.SetAttribute("lag_s", std::vector<double>(set.lag_s.begin(), set.lag_s.end()));
    {
      hdf5::Group opts = root.CreateGroup("training_options");
      for (const auto& [name, value] : m.training_options) opts.SetAttribute(name, value);
    }
    {
      hdf5::Group ranges = root.CreateGroup("ranges");
      for (LabialParam p : kAllLabialParams) {
        hdf5::Group g = ranges.CreateGroup(LabialParamName(p));
        const ParamRange& r = set.ranges[static_cast<int>(p)];
        g.SetAttribute("available", static_cast<std::int64_t>(r.available ? 1 : 0));
        g.SetAttribute("min_mm", r.min_mm);
        g.SetAttribute("max_mm", r.max_mm);
      }
    }
    WriteSigmoids(root, set);
    WritePhonemeStats(root, set);
    WriteVowels(root, set);
    WriteConstraints(root, set);
    {
      hdf5::Group g = root.CreateGroup("synthesis");
      const SynthesisSettings& st = set.synthesis;
      g.SetAttribute("selected", static_cast<std::int64_t>(st.selected ? 1 : 0));
      g.SetAttribute("paradigmatic_scale", std::vector<double>(st.paradigmatic_scale.begin(),
                                                               st.paradigmatic_scale.end()));
      g.SetAttribute("stiffness", std::vector<double>(st.stiffness.begin(), st.stiffness.end()));
      g.SetAttribute("context_vowel_targets",
                     std::vector<std::int64_t>(st.context_vowel_targets.begin(),
                                               st.context_vowel_targets.end()));
      g.SetAttribute("junction_incoming_weight",
                     std::vector<double>(st.junction_incoming_weight.begin(),
                                         st.junction_incoming_weight.end()));
      g.SetAttribute("junction_blend",
                     std::vector<double>(st.junction_blend.begin(), st.junction_blend.end()));
      g.SetAttribute("junction_relevel",
                     std::vector<double>(st.junction_relevel.begin(), st.junction_relevel.end()));
      g.SetAttribute("columns", std::string("LA PR ST JA"));
      g.SetAttribute("method", st.method);
    }
    WriteModels(root, set);
  }
  writer.Commit();
}

namespace {

// /synthesis (format 2; the junctions' weights and widths from 6, their re-levelling from 8).
SynthesisSettings ReadSynthesisSettings(const hdf5::Group& g, const std::filesystem::path& path,
                                        int format_version) {
  SynthesisSettings st;
  st.selected = g.ReadIntAttribute("selected") != 0;
  const std::vector<double> scale = g.ReadDoubleVectorAttribute("paradigmatic_scale");
  if (scale.size() != kNumLabialParams) {
    throw DataError(
        path, "/synthesis",
        fmt::format("paradigmatic_scale has {} values, expected 4 (LA PR ST JA)", scale.size()));
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!(scale[p] >= 0.0) || !std::isfinite(scale[p])) {
      throw DataError(
          path, "/synthesis",
          fmt::format("paradigmatic_scale[{}] = {} is not a finite value >= 0", p, scale[p]));
    }
    st.paradigmatic_scale[p] = scale[p];
  }
  const std::vector<double> stiffness = g.ReadDoubleVectorAttribute("stiffness");
  const std::vector<std::int64_t> context = g.ReadIntVectorAttribute("context_vowel_targets");
  if (stiffness.size() != kNumLabialParams || context.size() != kNumLabialParams) {
    throw DataError(path, "/synthesis",
                    "stiffness and context_vowel_targets need 4 values each (LA PR ST JA)");
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!std::isnan(stiffness[p]) && !(stiffness[p] >= 0.0 && std::isfinite(stiffness[p]))) {
      throw DataError(
          path, "/synthesis",
          fmt::format("stiffness[{}] = {} is not NaN or a finite value >= 0", p, stiffness[p]));
    }
    if (context[p] < -1 || context[p] > 1) {
      throw DataError(
          path, "/synthesis",
          fmt::format("context_vowel_targets[{}] = {}: expected -1, 0 or 1", p, context[p]));
    }
    st.stiffness[p] = stiffness[p];
    st.context_vowel_targets[p] = static_cast<int>(context[p]);
  }
  // Format 6: the junctions' weights and widths (before: synthesis's own).
  if (format_version >= 6) {
    const auto read = [&](const char* name, double most, std::array<double, kNumLabialParams>* to) {
      const std::vector<double> v = g.ReadDoubleVectorAttribute(name);
      if (v.size() != kNumLabialParams) {
        throw DataError(path, "/synthesis",
                        fmt::format("{} has {} values, expected 4 (LA PR ST JA)", name, v.size()));
      }
      for (int p = 0; p < kNumLabialParams; ++p) {
        if (!std::isnan(v[p]) && !(v[p] >= 0.0 && v[p] <= most)) {
          throw DataError(path, "/synthesis",
                          fmt::format("{}[{}] = {} is not NaN or in [0, {}]", name, p, v[p], most));
        }
        (*to)[p] = v[p];
      }
    };
    read("junction_incoming_weight", 1.0, &st.junction_incoming_weight);
    read("junction_blend", 2.0, &st.junction_blend);
    // Format 8: their re-levelling (before: none, synthesis's own).
    if (format_version >= 8) read("junction_relevel", 1.0, &st.junction_relevel);
  }
  st.method = g.ReadStringAttribute("method");
  return st;
}

// Format 7: each parameter's lag (ReferenceSet::lag_s), in [0, 1] s.
void ReadLags(const hdf5::File& file, const std::filesystem::path& path, ReferenceSet* set) {
  const std::vector<double> lag = file.ReadDoubleVectorAttribute("lag_s");
  if (lag.size() != kNumLabialParams) {
    throw DataError(path, "/lag_s", fmt::format("{} values, expected 4 (LA PR ST JA)", lag.size()));
  }
  for (int p = 0; p < kNumLabialParams; ++p) {
    if (!(lag[p] >= 0.0 && lag[p] <= 1.0)) {
      throw DataError(path, "/lag_s", fmt::format("lag_s[{}] = {} is not in [0, 1] s", p, lag[p]));
    }
    set->lag_s[p] = lag[p];
  }
}

}  // namespace

ReferenceSet ReadReferenceSet(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw DataError(path, "", "no such file");
  if (!hdf5::IsHdf5File(path)) {
    throw DataError(path, "byte 0",
                    "not an HDF5 file (expected a reference set written by `labial train`)");
  }
  hdf5::File file = hdf5::File::OpenReadOnly(path);
  if (!file.HasAttribute("labial_format") ||
      file.ReadStringAttribute("labial_format") != kFormatName) {
    throw DataError(path, "/",
                    fmt::format("not a labial reference set (root attribute labial_format is not "
                                "'{}')",
                                kFormatName));
  }
  ReferenceSet set;
  ReferenceSetMetadata& m = set.metadata;
  m.format_version = static_cast<int>(file.ReadIntAttribute("format_version"));
  if (m.format_version < 1 || m.format_version > ReferenceSet::kFormatVersion) {
    throw DataError(path, "/",
                    fmt::format("reference set format_version {} is not supported (this labial "
                                "reads 1 to {})",
                                m.format_version, ReferenceSet::kFormatVersion));
  }
  m.speaker = file.ReadStringAttribute("speaker");
  m.language = file.ReadStringAttribute("language");
  m.tool_version = file.ReadStringAttribute("tool_version");
  m.manifest_sha256 = file.ReadStringAttribute("manifest_sha256");
  m.created_utc = file.ReadStringAttribute("created_utc");
  {
    hdf5::Group opts = file.OpenGroup("training_options");
    for (const std::string& name : opts.AttributeNames()) {
      m.training_options[name] = opts.ReadStringAttribute(name);
    }
  }
  {
    hdf5::Group ranges = file.OpenGroup("ranges");
    for (LabialParam p : kAllLabialParams) {
      hdf5::Group g = ranges.OpenGroup(LabialParamName(p));
      ParamRange& r = set.ranges[static_cast<int>(p)];
      r.available = g.ReadIntAttribute("available") != 0;
      r.min_mm = g.ReadDoubleAttribute("min_mm");
      r.max_mm = g.ReadDoubleAttribute("max_mm");
    }
  }
  if (m.format_version >= 7) ReadLags(file, path, &set);
  ReadSigmoids(file, &set);
  ReadPhonemeStats(file, &set);
  ReadVowels(file, &set);
  ReadConstraints(file, &set);
  if (m.format_version >= 2 && file.HasGroup("synthesis")) {
    set.synthesis = ReadSynthesisSettings(file.OpenGroup("synthesis"), path, m.format_version);
  }
  if (m.format_version >= 3) ReadModels(file, m.format_version, &set);
  std::sort(set.phoneme_stats.begin(), set.phoneme_stats.end(),
            [](const PhonemeStats& a, const PhonemeStats& b) {
              if (a.param != b.param) return static_cast<int>(a.param) < static_cast<int>(b.param);
              return a.phoneme < b.phoneme;
            });
  return set;
}

double ContactTiming::Lookup(const std::map<std::string, Median>& table, const std::string& symbol,
                             const std::string& class_key) {
  for (const std::string* key : {&symbol, &class_key}) {
    const auto it = table.find(*key);
    if (it != table.end()) return it->second.s;
  }
  const auto all = table.find("*");
  return all == table.end() ? 0.0 : all->second.s;
}

}  // namespace labial
