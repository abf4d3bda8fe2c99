#include "synthesis/synthesizer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <sstream>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "core/numerics/simplex_least_squares.h"
#include "synthesis/lip_contact.h"
#include "synthesis/pchip.h"

namespace labial {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Finite(double x) { return std::isfinite(x); }

// Weighted mean of the numeric fields of several reference sigmoids (vowel and cluster
// completion: "linearly interpolated" sigmoid parameters, the paper's sum_k alpha_k f([..])).
ReferenceSigmoid Combine(const ReferenceKey& key, const std::vector<ReferenceSigmoid>& parts,
                         const std::vector<double>& weights) {
  ReferenceSigmoid out;
  out.key = key;
  double total = 0.0;
  for (double w : weights) total += w;
  out.vi = out.vf = out.c = 0.0;
  out.t0 = RelativeT0{0.0, 0.0, 0.0};
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const double w = weights[k] / total;
    const ReferenceSigmoid& r = parts[k];
    out.vi += w * r.vi;
    out.vf += w * r.vf;
    out.c += w * r.c;
    out.t0.t0_fraction += w * r.t0.t0_fraction;
    out.t0.t0_offset_s += w * r.t0.t0_offset_s;
    out.t0.gap_s += w * r.t0.gap_s;
    out.first_duration_s += w * r.first_duration_s;
    out.last_duration_s += w * r.last_duration_s;
    out.rms_mm += w * r.rms_mm;
    out.rms_percent += w * r.rms_percent;
    out.num_samples += r.num_samples;
    for (const std::string& s : r.source_items) out.source_items.push_back(s);
  }
  return out;
}

std::string JoinWeighted(const std::vector<std::string>& keys, const std::vector<double>& weights) {
  std::string text;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (!text.empty()) text += " + ";
    text += fmt::format("{:.2f} {}", weights[k], keys[k]);
  }
  return text;
}

}  // namespace

const char* SigmoidSourceName(SigmoidSource source) {
  switch (source) {
    case SigmoidSource::kRecorded:
      return "recorded";
    case SigmoidSource::kVowelCompletion:
      return "vowel_completion";
    case SigmoidSource::kClusterCompletion:
      return "cluster_completion";
    case SigmoidSource::kVowelToVowel:
      return "vowel_to_vowel";
    case SigmoidSource::kFallback:
      return "fallback";
  }
  return "unknown";
}

bool SynthesisOptions::Check() const {
  auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
  auto weights_ok = [](const PhonemeWeights& w) {
    return w.a1 >= 0.0 && w.a2 >= 0.0 && w.a3 >= 0.0 && std::isfinite(w.a1 + w.a2 + w.a3);
  };
  if (!positive(rate_hz) || !positive(speech_rate) || !positive(hyperarticulation)) return false;
  if (!positive(fallback_rate_per_s) || !positive(knot_spacing_s)) return false;
  if (!(junction_blend >= 0.0 && junction_blend <= 2.0)) return false;
  if (!(junction_incoming_weight >= 0.0 && junction_incoming_weight <= 1.0)) return false;
  if (!(junction_relevel >= 0.0 && junction_relevel <= 1.0)) return false;
  if (!(resistance_spread_percent >= 0.0) || !std::isfinite(resistance_spread_percent)) {
    return false;
  }
  if (!(phrase_pause_s >= 0.0)) return false;
  for (double r : rest_mm) {
    if (std::isinf(r)) return false;  // NaN: unknown
  }
  if (!adaptation.Check() || !weights_ok(vowel_weights) || !weights_ok(consonant_weights)) {
    return false;
  }
  for (const auto& [symbol, w] : phoneme_weights) {
    if (!weights_ok(w)) return false;
  }
  return true;
}

std::map<std::string, std::string> SynthesisOptions::ToMap() const {
  const auto d = [](double x) { return fmt::format("{}", x); };
  const auto b = [](bool x) { return std::string(x ? "true" : "false"); };
  const auto w = [&](const PhonemeWeights& p) { return d(p.a1) + "," + d(p.a2) + "," + d(p.a3); };
  std::map<std::string, std::string> out = {
      {"rate_hz", d(rate_hz)},
      {"speech_rate", d(speech_rate)},
      {"hyperarticulation", d(hyperarticulation)},
      {"amplitude_adaptation", b(amplitude_adaptation)},
      {"adaptation.algorithm", fmt::format("{}", static_cast<int>(adaptation.algorithm))},
      {"adaptation.max_shift_mm", d(adaptation.max_shift_mm)},
      {"adaptation.ridge", d(adaptation.ridge)},
      {"adaptation.smoothing_mm", d(adaptation.smoothing_mm)},
      {"adaptation.shift_tolerance_mm", d(adaptation.shift_tolerance_mm)},
      {"adaptation.max_evaluations", fmt::format("{}", adaptation.max_evaluations)},
      {"vowel_weights", w(vowel_weights)},
      {"consonant_weights", w(consonant_weights)},
      {"resistance_spread_percent", d(resistance_spread_percent)},
      {"vowel_targets_from_context", b(vowel_targets_from_context)},
      {"anchor_vowels", fmt::format("{}", fmt::join(anchor_vowels, " "))},
      {"use_reference_set_settings", b(use_reference_set_settings)},
      {"phrase_pause_s", d(phrase_pause_s)},
      {"fallback_rate_per_s", d(fallback_rate_per_s)},
      {"junction_blend", d(junction_blend)},
      {"junction_incoming_weight", d(junction_incoming_weight)},
      {"junction_relevel", d(junction_relevel)},
      {"knot_spacing_s", d(knot_spacing_s)},
      {"stop_at_lip_contact", b(stop_at_lip_contact)},
  };
  for (const LabialParam param : kAllLabialParams) {
    out[std::string("rest_mm.") + LabialParamName(param)] = d(rest_mm[static_cast<int>(param)]);
  }
  for (const auto& [symbol, weights] : phoneme_weights)
    out["phoneme_weights." + symbol] = w(weights);
  return out;
}

std::string SynthesisResult::BriefReport() const {
  std::string sources;
  for (const auto& [source, count] : source_counts) {
    if (!sources.empty()) sources += ", ";
    sources += fmt::format("{} {}", count, SigmoidSourceName(source));
  }
  return fmt::format(
      "{} frames at {} Hz, {} units, {} transitions ({}), Eq. 2 cost {:.3f} -> {:.3f}",
      tracks.num_frames(), tracks.rate_hz, units.size(), transitions.size(), sources,
      adaptation_initial_cost, adaptation_final_cost);
}

std::vector<double> BarycentricWeights(
    const std::array<double, kNumLabialParams>& vowel,
    const std::vector<std::array<double, kNumLabialParams>>& anchors,
    const std::array<double, kNumLabialParams>& scale) {
  const int k = static_cast<int>(anchors.size());
  if (k == 0) return {};
  std::vector<int> dims;
  for (int p = 0; p < kNumLabialParams; ++p) {
    bool ok = Finite(vowel[p]) && Finite(scale[p]) && scale[p] > 0.0;
    for (const auto& a : anchors) ok = ok && Finite(a[p]);
    if (ok) dims.push_back(p);
  }
  if (dims.empty()) return std::vector<double>(k, 1.0 / k);
  const int d = static_cast<int>(dims.size());
  Eigen::MatrixXd x(d, k);
  Eigen::VectorXd target(d);
  for (int r = 0; r < d; ++r) {
    target[r] = vowel[dims[r]] / scale[dims[r]];
    for (int c = 0; c < k; ++c) x(r, c) = anchors[c][dims[r]] / scale[dims[r]];
  }
  const Eigen::VectorXd w = SimplexLeastSquares(x.transpose() * x, x.transpose() * target);
  return std::vector<double>(w.data(), w.data() + k);
}

std::array<double, kNumLabialParams> MeasureRestPosture(const std::vector<TrainingItem>& items,
                                                        double min_pause_s) {
  std::array<std::vector<double>, kNumLabialParams> values;
  for (const TrainingItem& item : items) {
    const ParamTracks& tr = item.params;
    if (tr.num_frames() == 0 || tr.rate_hz <= 0.0) continue;
    for (const Phone& p : item.phones.phones) {
      if (!p.pause || p.duration_s() < min_pause_s) continue;
      const double mid = 0.5 * (p.start_s + p.end_s), half = 0.1 * p.duration_s();
      const long first =
          std::max(0L, std::lround(std::ceil((mid - half - tr.start_s) * tr.rate_hz)));
      const long last = std::min(static_cast<long>(tr.num_frames()) - 1,
                                 std::lround(std::floor((mid + half - tr.start_s) * tr.rate_hz)));
      for (int pi = 0; pi < kNumLabialParams; ++pi) {
        if (!tr.available[pi]) continue;
        double sum = 0.0;
        int n = 0;
        for (long f = first; f <= last; ++f) {
          const double v = tr.values(f, pi);
          if (Finite(v)) {
            sum += v;
            ++n;
          }
        }
        if (n > 0) values[pi].push_back(sum / n);
      }
    }
  }
  std::array<double, kNumLabialParams> rest;
  for (int pi = 0; pi < kNumLabialParams; ++pi) {
    std::vector<double>& v = values[pi];
    if (v.empty()) {
      rest[pi] = kNaN;
      continue;
    }
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    rest[pi] = v[v.size() / 2];
  }
  return rest;
}

Synthesizer::Synthesizer(const ReferenceSet& reference_set, const Inventory& inventory,
                         SynthesisOptions options)
    : refset_(reference_set), inventory_(inventory), options_(std::move(options)) {
  if (!options_.Check())
    throw UsageError("synthesis options are invalid (SynthesisOptions::Check)");
  for (const std::string& a : options_.anchor_vowels) {
    if (refset_.FindVowel(a) != nullptr) anchors_.push_back(a);
  }
  for (LabialParam p : kAllLabialParams) {
    const int pi = static_cast<int>(p);
    const ParamRange& range = refset_.ranges[pi];
    double sum = 0.0, count = 0.0;
    for (const PhonemeStats& s : refset_.phoneme_stats) {
      if (s.param != p || s.phoneme == kPauseSymbol || s.all.count == 0) continue;
      if (!Finite(s.all.centre_mean_mm)) continue;
      sum += s.all.centre_mean_mm * static_cast<double>(s.all.count);
      count += static_cast<double>(s.all.count);
    }
    neutral_[pi] =
        count > 0 ? sum / count : (range.available ? 0.5 * (range.min_mm + range.max_mm) : 0.0);
    const PhonemeStats* pause = refset_.FindStats(std::string(kPauseSymbol), p);
    rest_[pi] = (pause != nullptr && pause->all.count > 0 && Finite(pause->all.centre_mean_mm))
                    ? pause->all.centre_mean_mm
                : Finite(options_.rest_mm[pi]) ? options_.rest_mm[pi]
                                               : neutral_[pi];
  }
  // Fallback dynamics: per parameter and kind of transition (FallbackBuckets: the number of
  // neutral phonemes inside, and what the ends are), the medians of the recorded references' rate
  // and t0 (its fraction over those with a gap between the constraining phonemes, its offset over
  // the adjacent ones, and the recorded gap, which places a t0 beyond it); the options' rate and a
  // centred t0 where the set has none.
  for (int pi = 0; pi < kNumLabialParams; ++pi) {
    std::array<std::vector<double>, kFallbackBuckets> rates, fractions, offsets, gaps;
    for (const auto& [key, ref] : refset_.sigmoids) {
      if (static_cast<int>(key.param) != pi || !Finite(ref.c)) continue;
      for (const int b : FallbackBuckets(key)) {
        rates[b].push_back(ref.c);
        if (ref.t0.gap_s > 1e-9 && Finite(ref.t0.t0_fraction)) {
          fractions[b].push_back(ref.t0.t0_fraction);
          gaps[b].push_back(ref.t0.gap_s);
        } else if (Finite(ref.t0.t0_offset_s)) {
          offsets[b].push_back(ref.t0.t0_offset_s);
        }
      }
    }
    auto median = [](std::vector<double>& v, double otherwise) {
      if (v.empty()) return otherwise;
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    for (int b = 0; b < kFallbackBuckets; ++b) {
      FallbackShape& f = fallback_[pi][b];
      f.c_per_s = median(rates[b], options_.fallback_rate_per_s);
      f.t0 = RelativeT0{median(fractions[b], 0.5), median(offsets[b], 0.0), median(gaps[b], 1.0)};
      f.count = rates[b].size();
      f.timed = !fractions[b].empty();
    }
  }
  pause_reach_s_ = TrainingOptions().pause_reach_s;
  const std::optional<double> reach = refset_.metadata.NumericTrainingOption("pause_reach_s");
  if (reach && *reach >= 0.0) pause_reach_s_ = *reach;
  auto contact = refset_.metadata.training_options.find("lip_contact");
  virtual_closures_ = contact != refset_.metadata.training_options.end() &&
                      contact->second == "true" && Finite(refset_.closure.la_mm);
  std::array<double, kNumLabialParams> scale{};
  for (int p = 0; p < kNumLabialParams; ++p) {
    const double span = refset_.ranges[p].span_mm();
    scale[p] = refset_.ranges[p].available && span > 0.0 ? span : 1.0;
  }
  std::vector<std::array<double, kNumLabialParams>> anchor_values;
  for (const std::string& a : anchors_) anchor_values.push_back(refset_.FindVowel(a)->mean_mm);
  for (const auto& [symbol, vowel] : refset_.vowels) {
    if (std::find(anchors_.begin(), anchors_.end(), symbol) != anchors_.end()) continue;
    if (anchors_.empty()) continue;
    anchor_weights_[symbol] = BarycentricWeights(vowel.mean_mm, anchor_values, scale);
  }
}

std::array<int, 2> Synthesizer::FallbackBuckets(const ReferenceKey& key) const {
  const std::string& front = key.phonemes.front();
  const std::string& back = key.phonemes.back();
  const int inner = static_cast<int>(
      std::min<std::size_t>(key.phonemes.size() >= 2 ? key.phonemes.size() - 2 : 0, 2));
  const int pause = front == kPauseSymbol ? 3 : back == kPauseSymbol ? 6 : 0;
  // 0 a vowel, 1 a consonant, 2 a pause.
  const auto end = [&](const std::string& s) { return s == kPauseSymbol ? 2 : IsVowel(s) ? 0 : 1; };
  return {pause + inner, 9 + 9 * end(front) + 3 * end(back) + inner};
}

const Synthesizer::FallbackShape& Synthesizer::Typical(const ReferenceKey& key) const {
  const std::array<int, 2> kinds = FallbackBuckets(key);
  const auto& shapes = fallback_[static_cast<int>(key.param)];
  return shapes[kinds[1]].count >= kMinKindReferences ? shapes[kinds[1]] : shapes[kinds[0]];
}

bool Synthesizer::IsVowel(const std::string& symbol) const {
  const Phoneme* p = inventory_.Find(symbol);
  return p != nullptr && p->is_vowel();
}

bool Synthesizer::Constrains(const Phone& phone, LabialParam param) const {
  if (phone.pause) return phone.duration_s() >= options_.phrase_pause_s;
  if (refset_.constraints.Find(phone.symbol, param) != nullptr) {
    return refset_.constraints.Constrains(phone.symbol, param);
  }
  const Phoneme* p = inventory_.Find(phone.symbol);
  return p != nullptr && p->Constrains(param);
}

const std::vector<double>* Synthesizer::AnchorWeights(const std::string& vowel) const {
  auto it = anchor_weights_.find(vowel);
  return it == anchor_weights_.end() ? nullptr : &it->second;
}

double Synthesizer::NeutralValue(LabialParam param) const {
  return neutral_[static_cast<int>(param)];
}

double Synthesizer::RestValue(LabialParam param) const { return rest_[static_cast<int>(param)]; }

double Synthesizer::PhonemeValue(const std::string& symbol, LabialParam param) const {
  if (symbol == kPauseSymbol) return RestValue(param);
  const PhonemeStats* s = refset_.FindStats(symbol, param);
  if (s != nullptr && s->all.count > 0 && Finite(s->all.centre_mean_mm)) {
    return s->all.centre_mean_mm;
  }
  const VowelReference* v = refset_.FindVowel(symbol);
  if (v != nullptr && Finite(v->mean_mm[static_cast<int>(param)])) {
    return v->mean_mm[static_cast<int>(param)];
  }
  return NeutralValue(param);
}

bool Synthesizer::Lookup(const ReferenceKey& key, ReferenceSigmoid* out) const {
  const ReferenceSigmoid* r = refset_.Find(key);
  if (r == nullptr) return false;
  *out = *r;
  return true;
}

// Missing vowels at either end: the barycentric combination of the anchor vowels' units; both ends
// missing: first each anchor + C..C + V2 (itself completed on V2), then V1 from those.
bool Synthesizer::ResolveVowels(const ReferenceKey& key, ReferenceSigmoid* out,
                                std::string* detail) const {
  if (Lookup(key, out)) {
    *detail = key.ToString();
    return true;
  }
  for (int end = 0; end < 2; ++end) {
    const std::string& vowel = end == 0 ? key.phonemes.front() : key.phonemes.back();
    const std::vector<double>* weights = AnchorWeights(vowel);
    if (weights == nullptr) continue;
    std::vector<ReferenceSigmoid> parts;
    std::vector<double> used;
    std::vector<std::string> names;
    std::vector<std::string> anchor_of_part;
    double covered = 0.0;
    for (std::size_t k = 0; k < anchors_.size(); ++k) {
      if ((*weights)[k] <= 1e-9) continue;
      ReferenceKey sub = key;
      (end == 0 ? sub.phonemes.front() : sub.phonemes.back()) = anchors_[k];
      ReferenceSigmoid r;
      std::string sub_detail;
      bool found = false;
      if (end == 0) {
        // Step 1 of the two-step completion: the other end may be missing too.
        found = ResolveVowels(sub, &r, &sub_detail);
      } else {
        found = Lookup(sub, &r);
        sub_detail = sub.ToString();
      }
      if (!found) continue;
      parts.push_back(r);
      used.push_back((*weights)[k]);
      anchor_of_part.push_back(anchors_[k]);
      names.push_back(sub_detail == sub.ToString() ? sub_detail : "(" + sub_detail + ")");
      covered += (*weights)[k];
    }
    // At least half of the barycentric mass must be recorded for the interpolation to stand.
    if (parts.empty() || covered < 0.5) continue;
    double total = 0.0;
    for (double w : used) total += w;
    for (double& w : used) w /= total;
    *out = Combine(key, parts, used);
    // The interpolation is exact on the isolated vowels themselves: the completed end gets the
    // residual between the vowel's isolated value and the same combination of the anchors'
    // isolated values (the barycentric fit is approximate when the vowel lies outside the
    // anchors' simplex, e.g. a front rounded or nasal vowel among /a i u y/).
    const int pi = static_cast<int>(key.param);
    const VowelReference* target = refset_.FindVowel(vowel);
    if (target != nullptr && Finite(target->mean_mm[pi])) {
      double interpolated = 0.0;
      bool ok = true;
      for (std::size_t k = 0; k < parts.size(); ++k) {
        const VowelReference* a = refset_.FindVowel(anchor_of_part[k]);
        ok = ok && a != nullptr && Finite(a->mean_mm[pi]);
        if (ok) interpolated += used[k] * a->mean_mm[pi];
      }
      if (ok) (end == 0 ? out->vi : out->vf) += target->mean_mm[pi] - interpolated;
    }
    *detail = JoinWeighted(names, used);
    return true;
  }
  return false;
}

ResolvedSigmoid Synthesizer::Resolve(const ReferenceKey& key) const {
  ResolvedSigmoid result;
  result.reference.key = key;
  const bool pause_end =
      key.phonemes.front() == kPauseSymbol || key.phonemes.back() == kPauseSymbol;
  // Transitions out of and back to rest are learnt as any other (training's pause transitions),
  // and completed the same way on their phoneme end (a pause end is never completed: it has no
  // isolated-vowel coordinates).
  {
    if (Lookup(key, &result.reference)) {
      result.source = SigmoidSource::kRecorded;
      result.detail = key.ToString();
      return result;
    }
    std::string detail;
    if (ResolveVowels(key, &result.reference, &detail)) {
      result.source = SigmoidSource::kVowelCompletion;
      result.detail = detail;
      return result;
    }
    const std::size_t inner = key.phonemes.size() - 2;
    if (inner >= 2) {
      // Ohman: the V1-V2 gesture with each consonant's gesture on top; overlap the V1 Ck V2.
      std::vector<ReferenceSigmoid> parts;
      std::vector<std::string> names;
      for (std::size_t k = 1; k + 1 < key.phonemes.size(); ++k) {
        ReferenceKey sub{key.param, {key.phonemes.front(), key.phonemes[k], key.phonemes.back()}};
        ReferenceSigmoid r;
        std::string sub_detail;
        if (ResolveVowels(sub, &r, &sub_detail)) {
          parts.push_back(r);
          names.push_back(sub_detail == sub.ToString() ? sub_detail : "(" + sub_detail + ")");
        }
      }
      if (!parts.empty()) {
        const std::vector<double> weights(parts.size(), 1.0 / static_cast<double>(parts.size()));
        result.reference = Combine(key, parts, weights);
        result.source = SigmoidSource::kClusterCompletion;
        result.detail = JoinWeighted(names, weights);
        return result;
      }
    }
    if (inner >= 1) {
      ReferenceKey sub{key.param, {key.phonemes.front(), key.phonemes.back()}};
      if (ResolveVowels(sub, &result.reference, &detail)) {
        result.reference.key = key;
        // V1 V2 was recorded without the gap this key has: its movement is placed where the
        // speaker's recorded transitions of this kind place theirs (FallbackShape's t0).
        const FallbackShape& typical = Typical(key);
        if (typical.timed) result.reference.t0 = typical.t0;
        result.source = SigmoidSource::kVowelToVowel;
        result.detail = detail;
        return result;
      }
    }
  }
  // Fallback: from the statistics of the two constraining phonemes.
  ReferenceSigmoid& r = result.reference;
  r = ReferenceSigmoid{};
  r.key = key;
  r.vi = PhonemeValue(key.phonemes.front(), key.param);
  r.vf = PhonemeValue(key.phonemes.back(), key.param);
  // The dynamics: the speaker's typical ones for this kind of transition (FallbackShape).
  const FallbackShape& shape = Typical(key);
  r.c = shape.c_per_s;
  r.t0 = shape.t0;
  result.source = SigmoidSource::kFallback;
  result.detail = pause_end
                      ? "phrase boundary: no reference to complete " + key.ToString() +
                            " from; rest value at the pause"
                      : "no reference to complete " + key.ToString() + " from; statistics of " +
                            key.phonemes.front() + " and " + key.phonemes.back();
  return result;
}

std::vector<SynthesisUnit> Synthesizer::Segment(const PhoneSequence& phones) const {
  std::vector<SynthesisUnit> units;
  const std::vector<Phone>& ph = phones.phones;
  std::size_t k = 0;
  while (k < ph.size()) {
    // One phrase: up to the next phrase-boundary pause.
    std::vector<std::size_t> idx;
    while (k < ph.size()) {
      const Phone& p = ph[k];
      if (p.pause && p.duration_s() >= options_.phrase_pause_s) {
        ++k;
        break;
      }
      if (!p.pause) idx.push_back(k);
      ++k;
    }
    if (idx.empty()) continue;
    std::vector<std::size_t> vowels;
    for (std::size_t j = 0; j < idx.size(); ++j) {
      if (IsVowel(ph[idx[j]].symbol)) vowels.push_back(j);
    }
    auto add = [&](std::size_t from, std::size_t to) {
      SynthesisUnit u;
      u.first_phone = idx[from];
      u.last_phone = idx[to];
      for (std::size_t j = from; j <= to; ++j) {
        if (!u.phonemes.empty()) u.phonemes += ' ';
        u.phonemes += ph[idx[j]].symbol;
        u.kind += IsVowel(ph[idx[j]].symbol) ? 'V' : 'C';
      }
      units.push_back(std::move(u));
    };
    if (vowels.empty()) {
      add(0, idx.size() - 1);
      continue;
    }
    if (vowels.front() > 0) add(0, vowels.front());
    for (std::size_t v = 0; v + 1 < vowels.size(); ++v) add(vowels[v], vowels[v + 1]);
    if (vowels.back() + 1 < idx.size()) add(vowels.back(), idx.size() - 1);
    if (vowels.size() == 1 && vowels.front() == 0 && idx.size() == 1) add(0, 0);
  }
  return units;
}

SynthesisResult Synthesizer::Synthesize(const PhoneSequence& phones) const {
  if (phones.phones.empty()) throw DataError("synthesis: the phone sequence is empty");
  const double start = phones.phones.front().start_s;
  const double duration = (phones.phones.back().end_s - start) / options_.speech_rate;
  const std::size_t frames =
      static_cast<std::size_t>(std::floor(std::max(0.0, duration) * options_.rate_hz + 1e-9)) + 1;
  return SynthesizeOnGrid(phones, start, frames);
}

// The input phones checked: finite, sorted, non-overlapping intervals of inventory symbols, at
// least one phoneme.
void Synthesizer::CheckPhones(const std::vector<Phone>& raw) const {
  if (raw.empty()) throw DataError("synthesis: the phone sequence is empty");
  bool any_phoneme = false;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const Phone& p = raw[k];
    const std::string place = fmt::format("phone {}", k);
    if (!Finite(p.start_s) || !Finite(p.end_s) || p.end_s < p.start_s - 1e-9) {
      throw DataError("", place,
                      fmt::format("times {} .. {} are not an interval", p.start_s, p.end_s));
    }
    if (k > 0 && p.start_s < raw[k - 1].end_s - 1e-6) {
      throw DataError("", place, "starts before the previous phone ends");
    }
    if (!p.pause) {
      if (inventory_.Find(p.symbol) == nullptr) {
        throw DataError(
            "", place,
            fmt::format("symbol '{}' is not in the {} inventory", p.symbol, inventory_.language()));
      }
      any_phoneme = true;
    }
  }
  if (!any_phoneme) throw DataError("synthesis: the phone sequence holds only pauses");
}

// The phones on the output clock: times scaled by the speech rate about the first phone's start,
// and grid time outside the phones as silence (merged with a pause at either end).
Synthesizer::Timeline Synthesizer::MakeTimeline(const PhoneSequence& input, double grid_start_s,
                                                double grid_end_s) const {
  const std::vector<Phone>& raw = input.phones;
  const double origin = raw.front().start_s;
  const double rate = options_.speech_rate;
  auto silence = [](double from, double to) {
    Phone p;
    p.pause = true;
    p.symbol = std::string(kPauseSymbol);
    p.start_s = from;
    p.end_s = to;
    return p;
  };
  Timeline timeline;
  std::vector<Phone>& ph = timeline.phones;
  ph.reserve(raw.size() + 2);
  for (const Phone& r : raw) {
    Phone p = r;
    p.start_s = origin + (p.start_s - origin) / rate;
    p.end_s = origin + (p.end_s - origin) / rate;
    ph.push_back(p);
  }
  if (grid_start_s < ph.front().start_s - 1e-9) {
    if (ph.front().pause) {
      ph.front().start_s = grid_start_s;
    } else {
      ph.insert(ph.begin(), silence(grid_start_s, ph.front().start_s));
      timeline.lead = 1;
    }
  }
  if (grid_end_s > ph.back().end_s + 1e-9) {
    if (ph.back().pause) {
      ph.back().end_s = grid_end_s;
    } else {
      ph.push_back(silence(ph.back().end_s, grid_end_s));
    }
  }
  timeline.num_input = raw.size();
  return timeline;
}

std::size_t Synthesizer::Timeline::InputIndex(std::size_t k) const {
  return std::min(num_input - 1, k >= lead ? k - lead : 0);
}

double Synthesizer::Hyper(LabialParam param, double v) const {
  const double factor = options_.hyperarticulation;
  if (factor == 1.0) return v;
  const ParamRange& range = refset_.ranges[static_cast<int>(param)];
  const double neutral = NeutralValue(param);
  const double w = neutral + factor * (v - neutral);
  return std::clamp(w, std::min(range.min_mm, v), std::max(range.max_mm, v));
}

std::vector<std::size_t> Synthesizer::TransitionNodes(const std::vector<Phone>& ph,
                                                      LabialParam param) const {
  std::vector<std::size_t> nodes;
  for (std::size_t k = 0; k < ph.size(); ++k) {
    if (Constrains(ph[k], param)) nodes.push_back(k);
  }
  std::size_t num_phoneme_nodes = 0;
  for (std::size_t k : nodes) num_phoneme_nodes += ph[k].pause ? 0 : 1;
  if (num_phoneme_nodes == 0) {
    // Nothing constrains the parameter here: every phoneme from its statistics.
    nodes.clear();
    for (std::size_t k = 0; k < ph.size(); ++k) {
      if (!ph[k].pause || ph[k].duration_s() >= options_.phrase_pause_s) nodes.push_back(k);
    }
  }
  return nodes;
}

// Eq. 2's node of one phone: its weights (a1 junction, a2 start, a3 end) and reference value. A
// phrase-boundary pause decouples the phrases (a1 = 0) and pulls to the rest posture; a vowel's
// target is its isolated-vowel mean (or its mean in context), a consonant's its trained mean, and
// on LA, for a set trained with lip contact, a closure's the speaker's closure as a limit.
AmplitudeNode Synthesizer::MakeAmplitudeNode(const Phone& p, LabialParam param, double paradigmatic,
                                             bool context_targets) const {
  AmplitudeNode node;
  const int pi = static_cast<int>(param);
  if (p.pause) {
    node.a1 = 0.0;
    node.a2 = node.a3 = options_.consonant_weights.a3;
    node.target = RestValue(param);
    node.has_target = true;
  } else {
    const bool vowel = IsVowel(p.symbol);
    PhonemeWeights w = vowel ? options_.vowel_weights : options_.consonant_weights;
    auto it = options_.phoneme_weights.find(p.symbol);
    if (it != options_.phoneme_weights.end()) w = it->second;
    node.a1 = w.a1;
    node.a2 = w.a2;
    node.a3 = w.a3;
    if (options_.resistance_spread_percent > 0.0) {
      const PhonemeStats* st = refset_.FindStats(p.symbol, param);
      const double scale = 0.01 * options_.resistance_spread_percent * refset_.ranges[pi].span_mm();
      if (st != nullptr && st->all.count >= 2 && Finite(st->all.centre_sd_mm) && scale > 0.0) {
        const double z = st->all.centre_sd_mm / scale;
        const double resistance = 1.0 / (1.0 + z * z);
        node.a2 *= resistance;
        node.a3 *= resistance;
      }
    }
    const VowelReference* v = vowel ? refset_.FindVowel(p.symbol) : nullptr;
    const PhonemeStats* in_context =
        vowel && context_targets ? refset_.FindStats(p.symbol, param) : nullptr;
    if (in_context != nullptr && in_context->all.count > 0 &&
        Finite(in_context->all.centre_mean_mm)) {
      node.target = Hyper(param, in_context->all.centre_mean_mm);
      node.has_target = true;
    } else if (v != nullptr && Finite(v->mean_mm[pi])) {
      node.target = Hyper(param, v->mean_mm[pi]);
      node.has_target = true;
    } else {
      const PhonemeStats* s = refset_.FindStats(p.symbol, param);
      if (s != nullptr && s->all.count > 0 && Finite(s->all.centre_mean_mm)) {
        node.target = Hyper(param, s->all.centre_mean_mm);
        node.has_target = true;
      }
    }
    // A closure's target is lip contact, which the virtual movement into and out of it passes
    // (whether the output is then stopped at contact or not: the same virtual trajectory).
    const Phoneme* phoneme = inventory_.Find(p.symbol);
    if (param == LabialParam::kLA && virtual_closures_ && phoneme != nullptr &&
        phoneme->Target(LabialParam::kLA) == TargetHint::kClosed) {
      node.target = refset_.closure.la_mm;
      node.has_target = true;
      node.target_is_limit = true;
    }
  }
  node.a2 *= paradigmatic;
  node.a3 *= paradigmatic;
  return node;
}

// The transition from node a to node b: its key, its resolved sigmoid placed in the sentence
// (temporal adaptation, hyperarticulation) over the window from a's centre to b's, Eq. 2's view of
// it, and its provenance.
Synthesizer::Piece Synthesizer::MakePiece(const Timeline& timeline, std::size_t a, std::size_t b,
                                          LabialParam param, SynthesisResult* result) const {
  const std::vector<Phone>& ph = timeline.phones;
  // A node's time: a phoneme's centre; a phrase-boundary pause's anchor (training's rule, so that
  // the learnt windows match).
  auto centre = [&](std::size_t k) {
    return ph[k].pause ? PauseAnchor(ph, k, pause_reach_s_) : 0.5 * (ph[k].start_s + ph[k].end_s);
  };
  ReferenceKey key;
  key.param = param;
  key.phonemes.push_back(ph[a].pause ? std::string(kPauseSymbol) : ph[a].symbol);
  for (std::size_t k = a + 1; k < b; ++k) {
    if (!ph[k].pause) key.phonemes.push_back(ph[k].symbol);
  }
  key.phonemes.push_back(ph[b].pause ? std::string(kPauseSymbol) : ph[b].symbol);
  ResolvedSigmoid resolved = Resolve(key);
  ReferenceSigmoid& ref = resolved.reference;
  ref.vi = Hyper(param, ref.vi);
  ref.vf = Hyper(param, ref.vf);
  Piece piece;
  // A pause's length says nothing of where a movement sits in it: unscaled there.
  const double kNone = std::numeric_limits<double>::quiet_NaN();
  piece.sig =
      ref.ToSigmoid(ph[a].end_s, ph[b].start_s, ph[a].pause ? kNone : ph[a].end_s - ph[a].start_s,
                    ph[b].pause ? kNone : ph[b].end_s - ph[b].start_s);
  piece.t_min = centre(a);
  piece.t_max = centre(b);
  piece.progress_from = ph[a].pause ? ph[a].end_s : piece.t_min;
  piece.progress_to = ph[b].pause ? ph[b].start_s : piece.t_max;
  piece.logistic_from = piece.sig.Logistic(piece.progress_from);
  piece.logistic_to = piece.sig.Logistic(piece.progress_to);
  // Eq. 2's initial and final values: at the window's ends; at a pause, the sigmoid's own start or
  // end value (the rest it moves from or to), which does not depend on how long the pause is or
  // on what follows it (incremental synthesis).
  piece.start_value = ph[a].pause ? piece.sig.vi : piece.sig.Eval(piece.t_min);
  piece.end_value = ph[b].pause ? piece.sig.vf : piece.sig.Eval(piece.t_max);

  TransitionProvenance prov;
  prov.param = param;
  prov.first_phone = timeline.InputIndex(a);
  prov.last_phone = timeline.InputIndex(b);
  prov.key = key.ToString();
  prov.source = resolved.source;
  prov.detail = resolved.detail;
  prov.t_min_s = piece.t_min;
  prov.t_max_s = piece.t_max;
  prov.sigmoid = piece.sig;
  result->source_counts[resolved.source] += 1;
  if (resolved.source == SigmoidSource::kFallback && !ph[a].pause && !ph[b].pause) {
    result->fallbacks.push_back(fmt::format(
        "{} phones {}-{} ({:.3f}-{:.3f} s): {}", LabialParamName(param), prov.first_phone,
        prov.last_phone, ph[a].start_s, ph[b].end_s, resolved.detail));
  }
  result->transitions.push_back(std::move(prov));
  return piece;
}

namespace {

// The concatenated curve of one parameter: piece i rules [t_min, t_max) of its window; before
// the first and after the last the value is held. Around a phoneme node where one sigmoid hands
// over to the next, the two are cross-faded (smoothstep) over 2 blend[i], so that what the
// amplitude adaptation leaves of a jump becomes a movement within the phoneme instead of a step.
// The cross-fade gives the node the weight `incoming` on the incoming sigmoid: centred on the
// node for 0.5, moved later into the outgoing window for more (from node - (1 - skew) blend to
// node + (1 + skew) blend, skew in [-1, 1]). levels[i] re-levels piece i: its start moved by
// levels[i][0] and its end by levels[i][1], the move spread by the piece's progress
// (JunctionLevels).
template <typename PieceT>
class ConcatenatedCurve {
 public:
  ConcatenatedCurve(const std::vector<PieceT>& pieces, std::vector<double> blend, double incoming,
                    std::vector<std::array<double, 2>> levels, double single)
      : pieces_(pieces),
        blend_(std::move(blend)),
        skew_(Skew(incoming)),
        levels_(std::move(levels)),
        single_(single) {}

  double operator()(double t) const {
    if (pieces_.empty()) return single_;
    if (t <= pieces_.front().t_min) return Value(0, pieces_.front().t_min);
    if (t >= pieces_.back().t_max) return Value(pieces_.size() - 1, pieces_.back().t_max);
    // The piece whose window [t_min, t_max) holds t.
    auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t,
                               [](double x, const PieceT& p) { return x < p.t_min; });
    const std::size_t k = static_cast<std::size_t>(it - pieces_.begin()) - 1;
    if (k >= 1 && blend_[k] > 0.0 && t < pieces_[k].t_min + (1.0 + skew_) * blend_[k]) {
      return Junction(k, t);
    }
    if (k + 1 < pieces_.size() && blend_[k + 1] > 0.0 &&
        t >= pieces_[k].t_max - (1.0 - skew_) * blend_[k + 1]) {
      return Junction(k + 1, t);
    }
    return Value(k, t);
  }

 private:
  // The skew whose smoothstep gives the outgoing sigmoid 1 - incoming at the node: the inverse
  // of 3x^2 - 2x^3 at y = 1 - incoming is x = 1/2 - sin(asin(1 - 2y) / 3), and skew = 1 - 2x.
  static double Skew(double incoming) {
    const double y = 1.0 - std::clamp(incoming, 0.0, 1.0);
    return 2.0 * std::sin(std::asin(1.0 - 2.0 * y) / 3.0);
  }
  double Value(std::size_t i, double t) const {
    const PieceT& piece = pieces_[i];
    const double v = piece.sig.Eval(t) + piece.shift;
    const auto [at_start, at_end] = levels_[i];
    if (at_start == 0.0 && at_end == 0.0) return v;
    const double p = Progress(piece, t);
    return v + (1.0 - p) * at_start + p * at_end;
  }
  // How far piece's sigmoid has come from the window's start to t, in [0, 1]: its logistic
  // progress over the window (PieceT::progress_from to ::progress_to), or the time's where the
  // window holds next to none of it.
  static double Progress(const PieceT& piece, double t) {
    const double from = piece.progress_from, to = piece.progress_to;
    const double lo = piece.logistic_from, hi = piece.logistic_to;
    const double p = hi - lo > 1e-3 ? (piece.sig.Logistic(t) - lo) / (hi - lo)
                     : to > from    ? (t - from) / (to - from)
                                    : 1.0;
    return std::clamp(p, 0.0, 1.0);
  }
  // Between pieces i - 1 and i.
  double Junction(std::size_t i, double t) const {
    const double from = pieces_[i].t_min - (1.0 - skew_) * blend_[i];
    const double x = std::clamp((t - from) / (2.0 * blend_[i]), 0.0, 1.0);
    const double w = x * x * (3.0 - 2.0 * x);
    return (1.0 - w) * Value(i - 1, t) + w * Value(i, t);
  }

  const std::vector<PieceT>& pieces_;
  std::vector<double> blend_;
  double skew_;
  std::vector<std::array<double, 2>> levels_;
  double single_;
};

// The re-levelling of each piece (ConcatenatedCurve's levels) under `shape`: at each junction
// node but a pause's, the incoming piece's end E and the outgoing one's start B (as adapted) move
// shape.relevel of the way to the node value incoming_weight E + (1 - incoming_weight) B.
template <typename PieceT>
std::vector<std::array<double, 2>> JunctionLevels(const std::vector<PieceT>& pieces,
                                                  const std::vector<Phone>& ph,
                                                  const std::vector<std::size_t>& nodes,
                                                  const JunctionShape& shape) {
  std::vector<std::array<double, 2>> levels(pieces.size(), {0.0, 0.0});
  if (shape.relevel <= 0.0) return levels;
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    if (ph[nodes[i]].pause) continue;
    const double incoming_end = pieces[i - 1].end_value + pieces[i - 1].shift;
    const double outgoing_start = pieces[i].start_value + pieces[i].shift;
    const double node =
        shape.incoming_weight * incoming_end + (1.0 - shape.incoming_weight) * outgoing_start;
    levels[i - 1][1] = shape.relevel * (node - incoming_end);
    levels[i][0] = shape.relevel * (node - outgoing_start);
  }
  return levels;
}

}  // namespace

// The cross-fade half-widths at the junctions: `junction_blend` x half the phoneme's duration, at
// most half of either window; never at a pause (the phrases stay independent). A window that
// ends or starts at a pause counts to the pause's edge, not to its anchor: the anchor of a pause
// that ends the phones known moves when the next phone arrives (PauseAnchor), and the cross-fade
// before it must not (the live stream's frames are final before the next phrase is known).
std::vector<double> Synthesizer::JunctionBlends(const std::vector<Piece>& pieces,
                                                const std::vector<Phone>& ph,
                                                const std::vector<std::size_t>& nodes,
                                                double junction_blend) const {
  // Piece k's window, from nodes[k] to nodes[k + 1].
  const auto span = [&](std::size_t k) {
    const Phone& a = ph[nodes[k]];
    const Phone& b = ph[nodes[k + 1]];
    return (b.pause ? b.start_s : pieces[k].t_max) - (a.pause ? a.end_s : pieces[k].t_min);
  };
  std::vector<double> blend(pieces.size(), 0.0);  // blend[i]: half-width at piece i's start
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    const Phone& node = ph[nodes[i]];
    if (node.pause || junction_blend <= 0.0) continue;
    blend[i] =
        std::min({junction_blend * 0.5 * node.duration_s(), 0.5 * span(i - 1), 0.5 * span(i)});
    blend[i] = std::max(0.0, blend[i]);
  }
  return blend;
}

// One parameter: its transitions (steps 2-4), the amplitude adaptation (step 5), the concatenated
// curve sampled at the knots and interpolated on the grid (step 6).
void Synthesizer::SynthesizeParam(LabialParam param, const Timeline& timeline,
                                  const ContactBounds& contacts, double grid_start_s,
                                  std::size_t first_frame, std::size_t num_frames,
                                  SynthesisResult* result, Variants* variants) const {
  const int pi = static_cast<int>(param);
  // The parameter's lag behind the phones (ReferenceSet::lag_s, what its references were learnt
  // on): every phone later by it but the first's start, which stays at the grid's.
  const double lag = refset_.lag_s[pi];
  Timeline lagged;
  if (lag > 0.0) {
    lagged = timeline;
    for (Phone& p : lagged.phones) p.start_s += lag, p.end_s += lag;
    lagged.phones.front().start_s = timeline.phones.front().start_s;
  }
  const Timeline& clock = lag > 0.0 ? lagged : timeline;
  const std::vector<Phone>& ph = clock.phones;
  const std::vector<std::size_t> nodes = TransitionNodes(ph, param);

  const SynthesisSettings& chosen = refset_.synthesis;
  const bool settings = options_.use_reference_set_settings;
  const double paradigmatic = settings ? chosen.paradigmatic_scale[pi] : 1.0;
  AmplitudeAdaptationOptions adaptation = options_.adaptation;
  if (settings && !std::isnan(chosen.stiffness[pi])) adaptation.ridge = chosen.stiffness[pi];
  const bool context_targets = settings && chosen.context_vowel_targets[pi] >= 0
                                   ? chosen.context_vowel_targets[pi] == 1
                                   : options_.vowel_targets_from_context;
  AmplitudeProblem problem;
  for (std::size_t k : nodes) {
    problem.nodes.push_back(MakeAmplitudeNode(ph[k], param, paradigmatic, context_targets));
  }
  std::vector<Piece> pieces;
  for (std::size_t n = 0; n + 1 < nodes.size(); ++n) {
    pieces.push_back(MakePiece(clock, nodes[n], nodes[n + 1], param, result));
    problem.sigmoids.push_back({pieces.back().start_value, pieces.back().end_value,
                                static_cast<int>(n), static_cast<int>(n + 1)});
  }

  const std::size_t first_transition = result->transitions.size() - pieces.size();
  if (options_.amplitude_adaptation && !pieces.empty()) {
    const AmplitudeAdaptationSummary s = AdaptAmplitudes(problem, adaptation);
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      pieces[i].shift = s.shifts[i];
      result->transitions[first_transition + i].shift_mm = s.shifts[i];
    }
    result->adaptation_initial_cost += s.initial_cost;
    result->adaptation_final_cost += s.final_cost;
  } else if (!pieces.empty()) {
    const double cost =
        AmplitudeCost(problem, std::vector<double>(pieces.size(), 0.0), adaptation.ridge);
    result->adaptation_initial_cost += cost;
    result->adaptation_final_cost += cost;
  }

  const double single =
      Hyper(param, nodes.empty() ? NeutralValue(param) : PhonemeValue(ph[nodes[0]].symbol, param));
  JunctionShape junction{options_.junction_incoming_weight, options_.junction_blend};
  if (settings && !std::isnan(chosen.junction_incoming_weight[pi])) {
    junction.incoming_weight = chosen.junction_incoming_weight[pi];
  }
  if (settings && !std::isnan(chosen.junction_blend[pi])) {
    junction.blend = chosen.junction_blend[pi];
  }
  junction.relevel = settings && !std::isnan(chosen.junction_relevel[pi])
                         ? chosen.junction_relevel[pi]
                         : options_.junction_relevel;
  // Knots on absolute multiples of h, two beyond each end of the grid (PCHIP's support); of the
  // frames from first_frame on only (SynthesizeGridFrames), from four knots before the first.
  const double h = options_.knot_spacing_s;
  const std::size_t grid_frames = first_frame + num_frames;
  const double grid_end = grid_start_s + static_cast<double>(grid_frames - 1) / options_.rate_hz;
  const long first_knot = static_cast<long>(std::floor(grid_start_s / h)) - 2;
  const long last_knot = static_cast<long>(std::ceil(grid_end / h)) + 2;
  const double from = grid_start_s + static_cast<double>(first_frame) / options_.rate_hz;
  const long window_knot = std::max(first_knot, static_cast<long>(std::floor(from / h)) - 4);
  // Lip contact is a physical limit: LA never below the speaker's closure (measured in training),
  // and at it while the lips are in contact around a bilabial. Sigmoids into a closure may carry
  // asymptotes beyond contact (a virtual target), and the amplitude adaptation may shift them
  // further: the lips stop where they meet, frame by frame (ApplyLipContact's rule, so that every
  // model and auto's blends meet alike).
  const double contact =
      param == LabialParam::kLA && options_.stop_at_lip_contact ? refset_.closure.la_mm : kNaN;
  // The concatenated curve under one junction shape, sampled at the knots, interpolated on the
  // grid into `tracks`.
  const auto sample = [&](const JunctionShape& shape, ParamTracks* tracks) {
    const ConcatenatedCurve<Piece> curve(pieces, JunctionBlends(pieces, ph, nodes, shape.blend),
                                         shape.incoming_weight,
                                         JunctionLevels(pieces, ph, nodes, shape), single);
    std::vector<double> knot_values;
    knot_values.reserve(static_cast<std::size_t>(last_knot - window_knot + 1));
    for (long m = window_knot; m <= last_knot; ++m) knot_values.push_back(curve(m * h));
    const UniformPchip spline(static_cast<double>(first_knot) * h, h,
                              static_cast<std::size_t>(window_knot - first_knot),
                              std::move(knot_values));
    for (std::size_t f = first_frame; f < grid_frames; ++f) {
      const double t = grid_start_s + static_cast<double>(f) / options_.rate_hz;
      double v = spline.Evaluate(t);
      if (Finite(contact)) v = ContactValue(v, contact, contacts.Opening(t));
      tracks->values(static_cast<Eigen::Index>(f - first_frame), pi) = v;
    }
  };
  // With variants, only theirs are wanted (SynthesizeJunctionVariants returns them alone).
  if (variants == nullptr) {
    sample(junction, &result->tracks);
  } else {
    for (std::size_t k = 0; k < variants->junctions.size(); ++k) {
      sample(variants->junctions[k], &variants->tracks[k]);
    }
  }
}

SynthesisResult Synthesizer::SynthesizeOnGrid(const PhoneSequence& input, double grid_start_s,
                                              std::size_t num_frames) const {
  return SynthesizeGridFrames(input, grid_start_s, 0, num_frames);
}

SynthesisResult Synthesizer::SynthesizeGridFrames(const PhoneSequence& input, double grid_start_s,
                                                  std::size_t first_frame,
                                                  std::size_t num_frames) const {
  return SynthesizeFrames(input, grid_start_s, first_frame, num_frames, nullptr);
}

std::vector<ParamTracks> Synthesizer::SynthesizeJunctionVariants(
    const PhoneSequence& input, double grid_start_s, std::size_t num_frames,
    const std::vector<JunctionShape>& junctions) const {
  std::vector<ParamTracks> tracks(junctions.size());
  Variants variants{junctions, tracks};
  const SynthesisResult result = SynthesizeFrames(input, grid_start_s, 0, num_frames, &variants);
  for (ParamTracks& t : tracks) {
    t.rate_hz = result.tracks.rate_hz;
    t.start_s = result.tracks.start_s;
    std::copy(std::begin(result.tracks.available), std::end(result.tracks.available), t.available);
  }
  return tracks;
}

SynthesisResult Synthesizer::SynthesizeFrames(const PhoneSequence& input, double grid_start_s,
                                              std::size_t first_frame, std::size_t num_frames,
                                              Variants* variants) const {
  CheckPhones(input.phones);
  const double grid_end_s =
      grid_start_s + static_cast<double>(first_frame + num_frames - 1) / options_.rate_hz;
  const Timeline timeline = MakeTimeline(input, grid_start_s, grid_end_s);
  // The lips' contact around the bilabials, on the output clock as ScalePhones puts the phones
  // (so that auto's blends and the live stream place it alike).
  const std::vector<ContactHold> holds =
      options_.stop_at_lip_contact
          ? ContactHolds(refset_.closure, ScalePhones(input, options_.speech_rate), inventory_)
          : std::vector<ContactHold>();
  const ContactBounds contacts(holds);

  SynthesisResult result;
  result.units = Segment(PhoneSequence{input.language, timeline.phones});
  for (SynthesisUnit& u : result.units) {
    u.first_phone = timeline.InputIndex(u.first_phone);
    u.last_phone = timeline.InputIndex(u.last_phone);
  }
  ParamTracks& tracks = result.tracks;
  tracks.rate_hz = options_.rate_hz;
  tracks.start_s = first_frame == 0
                       ? grid_start_s
                       : grid_start_s + static_cast<double>(first_frame) / options_.rate_hz;
  tracks.values =
      Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(num_frames), kNumLabialParams, kNaN);
  if (variants != nullptr) {
    for (ParamTracks& t : variants->tracks) t.values = tracks.values;
  }
  for (LabialParam param : kAllLabialParams) {
    if (!refset_.ranges[static_cast<int>(param)].available) {
      tracks.available[static_cast<int>(param)] = false;
      continue;
    }
    SynthesizeParam(param, timeline, contacts, grid_start_s, first_frame, num_frames, &result,
                    variants);
  }
  if (refset_.ranges[static_cast<int>(LabialParam::kLA)].available) {
    result.contacts = holds;
    result.closure_mm = refset_.closure.la_mm;
  }
  return result;
}

PhoneSequence ScalePhones(const PhoneSequence& phones, double speech_rate) {
  PhoneSequence out = phones;
  if (phones.phones.empty() || speech_rate == 1.0) return out;
  const double origin = phones.phones.front().start_s;
  for (Phone& p : out.phones) {
    p.start_s = origin + (p.start_s - origin) / speech_rate;
    p.end_s = origin + (p.end_s - origin) / speech_rate;
  }
  return out;
}

}  // namespace labial
