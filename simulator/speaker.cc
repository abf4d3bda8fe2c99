#include "simulator/speaker.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::sim {
namespace {

constexpr int kLA = static_cast<int>(LabialParam::kLA);
constexpr int kPR = static_cast<int>(LabialParam::kPR);
constexpr int kST = static_cast<int>(LabialParam::kST);
constexpr int kJA = static_cast<int>(LabialParam::kJA);

ParamTarget Constrain(double value, double stiffness) { return {true, value, stiffness}; }

class Reader {
 public:
  Reader(const YAML::Node& root, std::string file) : root_(root), file_(std::move(file)) {}

  // Reads root[a][b] (b empty: root[a]) into *value when present.
  void Get(const std::string& a, const std::string& b, double* value) const {
    const YAML::Node node = Find(a, b);
    if (!node) return;
    try {
      *value = node.as<double>();
    } catch (const YAML::Exception&) {
      throw DataError(file_, Place(a, b, node), "expected a number");
    }
  }
  template <std::size_t N>
  void Get(const std::string& a, const std::string& b, std::array<double, N>* values) const {
    const YAML::Node node = Find(a, b);
    if (!node) return;
    if (!node.IsSequence() || node.size() != N) {
      throw DataError(file_, Place(a, b, node), fmt::format("expected a list of {} numbers", N));
    }
    for (std::size_t i = 0; i < N; ++i) {
      try {
        (*values)[i] = node[i].as<double>();
      } catch (const YAML::Exception&) {
        throw DataError(file_, Place(a, b, node), "expected a list of numbers");
      }
    }
  }
  // A map {LA: .., PR: .., ST: .., JA: ..}.
  void GetParams(const std::string& a, const std::string& b,
                 std::array<double, kNumLabialParams>* values) const {
    const YAML::Node node = Find(a, b);
    if (!node) return;
    if (!node.IsMap())
      throw DataError(file_, Place(a, b, node), "expected {LA: .., PR: .., ST: .., JA: ..}");
    for (auto it = node.begin(); it != node.end(); ++it) {
      LabialParam param;
      const std::string key = it->first.as<std::string>();
      if (!ParseLabialParam(key, &param)) {
        throw DataError(file_, Place(a, b, it->first),
                        "unknown parameter '" + key + "' (LA, PR, ST, JA)");
      }
      try {
        (*values)[static_cast<int>(param)] = it->second.as<double>();
      } catch (const YAML::Exception&) {
        throw DataError(file_, Place(a, b, it->second), "expected a number for " + key);
      }
    }
  }
  void GetString(const std::string& a, const std::string& b, std::string* value) const {
    const YAML::Node node = Find(a, b);
    if (!node) return;
    try {
      *value = node.as<std::string>();
    } catch (const YAML::Exception&) {
      throw DataError(file_, Place(a, b, node), "expected a string");
    }
  }

  std::string Place(const std::string& a, const std::string& b, const YAML::Node& node) const {
    const std::string key = b.empty() ? a : a + "." + b;
    const YAML::Mark mark = node.Mark();
    if (mark.line >= 0)
      return LinePlace(static_cast<std::size_t>(mark.line) + 1) + " (" + key + ")";
    return key;
  }

 private:
  YAML::Node Find(const std::string& a, const std::string& b) const {
    YAML::Node node = root_[a];
    if (!node || b.empty()) return node;
    if (!node.IsMap()) throw DataError(file_, Place(a, "", node), "expected a map");
    return node[b];
  }
  YAML::Node root_;
  std::string file_;
};

// The model-specific sections, `ohman:` and `gestural:` (times in ms in the file).
void ReadModelSections(const Reader& r, Speaker* s) {
  auto ms = [&](const std::string& a, const std::string& b, double* seconds) {
    double v = *seconds * 1000;
    r.Get(a, b, &v);
    *seconds = v / 1000;
  };
  OhmanParams& o = s->ohman;
  r.GetParams("ohman", "coarticulation", &o.coarticulation);
  ms("ohman", "consonant_rise_ms", &o.consonant_rise_s);
  ms("ohman", "consonant_fall_ms", &o.consonant_fall_s);
  r.GetParams("ohman", "damping_per_s", &o.damping_per_s);
  GesturalParams& g = s->gestural;
  r.Get("gestural", "vowel_strength", &g.vowel_strength);
  r.Get("gestural", "consonant_strength", &g.consonant_strength);
  ms("gestural", "activation_ramp_ms", &g.activation_ramp_s);
  ms("gestural", "release_ms", &g.release_s);
  ms("gestural", "consonant_lead_ms", &g.consonant_lead_s);
  r.Get("gestural", "neutral_stiffness_per_s", &g.neutral_stiffness_per_s);
  r.Get("gestural", "jaw_lip_ratio", &g.jaw_lip_ratio);
  r.Get("gestural", "jaw_weight", &g.jaw_weight);
  r.Get("gestural", "contact_stiffness_per_s", &g.contact_stiffness_per_s);
}

}  // namespace

PhoneClass PhoneClass::FromPhoneme(const Phoneme& ph) {
  PhoneClass c;
  c.kind = ph.is_vowel() ? Kind::kVowel : Kind::kConsonant;
  c.semivowel = ph.is_semivowel();
  switch (ph.height) {
    case labial::Height::kClose:
      c.height = Height::kClose;
      break;
    case labial::Height::kNearClose:
      c.height = Height::kNearClose;
      break;
    case labial::Height::kCloseMid:
      c.height = Height::kCloseMid;
      break;
    case labial::Height::kNone:
    case labial::Height::kMid:
      c.height = Height::kMid;
      break;
    case labial::Height::kOpenMid:
      c.height = Height::kOpenMid;
      break;
    case labial::Height::kNearOpen:
      c.height = Height::kNearOpen;
      break;
    case labial::Height::kOpen:
      c.height = Height::kOpen;
      break;
  }
  switch (ph.backness) {
    case labial::Backness::kFront:
      c.backness = Backness::kFront;
      break;
    case labial::Backness::kNone:
    case labial::Backness::kCentral:
      c.backness = Backness::kCentral;
      break;
    case labial::Backness::kBack:
      c.backness = Backness::kBack;
      break;
  }
  c.rounded = ph.rounding == Rounding::kRounded;
  c.nasal = ph.nasal;
  switch (ph.place) {
    case labial::Place::kBilabial:
      c.place = Place::kBilabial;
      break;
    case labial::Place::kLabiodental:
      c.place = Place::kLabiodental;
      break;
    case labial::Place::kDental:
      c.place = Place::kDental;
      break;
    case labial::Place::kNone:
    case labial::Place::kAlveolar:
    case labial::Place::kRetroflex:
      c.place = Place::kAlveolar;
      break;
    case labial::Place::kPostalveolar:
      c.place = Place::kPostalveolar;
      break;
    case labial::Place::kPalatal:
      c.place = Place::kPalatal;
      break;
    case labial::Place::kLabiopalatal:
      c.place = Place::kLabialPalatal;
      break;
    case labial::Place::kLabiovelar:
      c.place = Place::kLabialVelar;
      break;
    case labial::Place::kVelar:
      c.place = Place::kVelar;
      break;
    case labial::Place::kUvular:
      c.place = Place::kUvular;
      break;
    case labial::Place::kGlottal:
      c.place = Place::kGlottal;
      break;
  }
  c.fricative = ph.manner == Manner::kFricative || ph.manner == Manner::kAffricate;
  c.approximant = ph.manner == Manner::kApproximant || ph.manner == Manner::kLateral ||
                  ph.manner == Manner::kTrill || ph.manner == Manner::kTap;
  return c;
}

const char* StrategyName(Strategy strategy) {
  switch (strategy) {
    case Strategy::kTimeLocked:
      return "time_locked";
    case Strategy::kLookAhead:
      return "look_ahead";
    case Strategy::kExpansionist:
      return "expansionist";
  }
  return "?";
}

bool ParseStrategy(const std::string& name, Strategy* strategy) {
  for (Strategy s : {Strategy::kTimeLocked, Strategy::kLookAhead, Strategy::kExpansionist}) {
    if (name == StrategyName(s)) {
      *strategy = s;
      return true;
    }
  }
  return false;
}

const char* SpeakerModelName(SpeakerModel model) {
  switch (model) {
    case SpeakerModel::kTargetApproximation:
      return "ta";
    case SpeakerModel::kOhman:
      return "ohman";
    case SpeakerModel::kGestural:
      return "gestural";
  }
  return "?";
}

bool ParseSpeakerModel(const std::string& name, SpeakerModel* model) {
  for (SpeakerModel m :
       {SpeakerModel::kTargetApproximation, SpeakerModel::kOhman, SpeakerModel::kGestural}) {
    if (name == SpeakerModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

void Speaker::SetMarkerDistanceAtClosure(double distance_mm) {
  const double shift = distance_mm - closure_mm;
  closure_mm = distance_mm;
  rest_mm[kLA] += shift;
  for (double& la : vowel_la_mm) la += shift;
  labiodental_la_mm += shift;
}

PhoneTargets Speaker::Targets(const PhoneClass& phone) const {
  PhoneTargets t;
  switch (phone.kind) {
    case PhoneClass::Kind::kSilence:
      for (int p = 0; p < kNumLabialParams; ++p)
        t[p] = Constrain(rest_mm[p], silence_stiffness_per_s);
      break;
    case PhoneClass::Kind::kVowel: {
      const int h = static_cast<int>(phone.height);
      double la = vowel_la_mm[h];
      if (phone.rounded) la = closure_mm + (la - closure_mm) * rounded_la_scale;
      if (phone.nasal) la = closure_mm + (la - closure_mm) * nasal_la_scale;
      t[kLA] = Constrain(la, stiffness_per_s[kLA]);
      t[kJA] = Constrain(vowel_ja_mm[h], stiffness_per_s[kJA]);
      if (phone.rounded) {
        t[kPR] = Constrain(rounded_pr_mm[h], stiffness_per_s[kPR]);
        t[kST] = Constrain(rounded_st_mm, stiffness_per_s[kST]);
      } else {
        t[kPR] = Constrain(unrounded_pr_mm, stiffness_per_s[kPR]);
        t[kST] = Constrain(
            phone.backness == PhoneClass::Backness::kFront ? spread_st_mm[h] : back_unrounded_st_mm,
            stiffness_per_s[kST]);
      }
      break;
    }
    case PhoneClass::Kind::kConsonant: {
      using Place = PhoneClass::Place;
      switch (phone.place) {
        case Place::kBilabial:
          t[kLA] = Constrain(closure_mm - bilabial_overshoot_mm, bilabial_stiffness_per_s);
          t[kJA] = Constrain(consonant_ja_mm, consonant_stiffness_per_s);
          break;
        case Place::kLabiodental:
          t[kLA] = Constrain(labiodental_la_mm, labiodental_stiffness_per_s);
          t[kJA] = Constrain(consonant_ja_mm, consonant_stiffness_per_s);
          break;
        case Place::kLabialVelar:
        case Place::kLabialPalatal: {
          // Rounded approximants take the lips of the close rounded vowels.
          const double la = closure_mm + (vowel_la_mm[0] - closure_mm) * rounded_la_scale;
          t[kLA] = Constrain(la, consonant_stiffness_per_s);
          t[kPR] = Constrain(rounded_pr_mm[0], consonant_stiffness_per_s);
          t[kST] = Constrain(rounded_st_mm, consonant_stiffness_per_s);
          break;
        }
        case Place::kPostalveolar:
          t[kJA] = Constrain(consonant_ja_mm, consonant_stiffness_per_s);
          break;
        case Place::kDental:
        case Place::kAlveolar:
          // Coronal obstruents raise the jaw; coronal approximants (/l/) leave it free.
          if (!phone.approximant) t[kJA] = Constrain(consonant_ja_mm, consonant_stiffness_per_s);
          break;
        case Place::kPalatal:
        case Place::kVelar:
        case Place::kUvular:
        case Place::kGlottal:
          break;  // neutral for every labial parameter: coarticulation decides
      }
      const bool labial_approximant =
          phone.place == Place::kLabialVelar || phone.place == Place::kLabialPalatal;
      // Consonants that carry lip rounding (French /S Z/) protrude.
      if (phone.rounded && !labial_approximant) {
        t[kPR] = Constrain(postalveolar_pr_mm, consonant_stiffness_per_s);
      }
      // An unrounded palatal semivowel (/j/) spreads the lips as /i/ does.
      if (phone.semivowel && !phone.rounded && phone.place == Place::kPalatal) {
        t[kST] = Constrain(spread_st_mm[0], consonant_stiffness_per_s);
      }
      break;
    }
  }
  return t;
}

void Speaker::Validate(const std::string& file) const {
  auto fail = [&](const std::string& what) { throw DataError(file, "speaker " + id, what); };
  if (lead_s < 0 || lead_s > 0.5) fail("anticipation.lead_ms must be in [0, 500]");
  if (expansion < 0 || expansion > 1.5) fail("anticipation.expansion must be in [0, 1.5]");
  if (look_ahead_s < 0 || look_ahead_s > 0.2)
    fail("anticipation.look_ahead_ms must be in [0, 200]");
  if (reach_fraction <= 0 || reach_fraction > 1)
    fail("anticipation.reach_fraction must be in (0, 1]");
  if (min_stiffness_per_s <= 0) fail("dynamics.min_stiffness_per_s must be positive");
  if (closure_mm < 0) fail("closure_mm must be >= 0");
  for (double s : stiffness_per_s) {
    if (s < min_stiffness_per_s) fail("dynamics.vowel stiffness must be >= min_stiffness_per_s");
  }
  for (double s : {bilabial_stiffness_per_s, labiodental_stiffness_per_s, consonant_stiffness_per_s,
                   silence_stiffness_per_s}) {
    if (s <= 0) fail("dynamics: every stiffness must be positive");
  }
  for (double v : vowel_la_mm) {
    if (v <= closure_mm) fail("vowels.LA must exceed closure_mm");
  }
  if (bilabial_overshoot_mm <= 0) fail("consonants.bilabial_overshoot_mm must be positive");
  for (double sd : target_sd_mm) {
    if (sd < 0) fail("variability.target_sd_mm must be >= 0");
  }
  if (onset_sd_s < 0 || stiffness_sd < 0 || stiffness_sd > 0.5) fail("variability out of range");
  if (rate_min <= 0 || rate_max < rate_min) fail("rate: need 0 < min <= max");
  if (duration_jitter < 0 || duration_jitter > 0.5) fail("duration_jitter must be in [0, 0.5]");
  if (mouth_width_mm < 20 || mouth_width_mm > 90) fail("face.mouth_width_mm must be in [20, 90]");
  if (face_scale < 0.5 || face_scale > 2) fail("face.scale must be in [0.5, 2]");
  if (head_rotation_deg < 0 || head_translation_mm < 0) fail("head motion must be >= 0");
  if (rest_mm[kLA] < closure_mm) fail("rest.LA must be >= closure_mm");
  for (double w : ohman.coarticulation) {
    if (w < 0 || w > 1) fail("ohman.coarticulation: every w_c must be in [0, 1]");
  }
  if (ohman.consonant_rise_s <= 0 || ohman.consonant_rise_s > 0.3 || ohman.consonant_fall_s <= 0 ||
      ohman.consonant_fall_s > 0.3) {
    fail("ohman.consonant_rise_ms and consonant_fall_ms must be in (0, 300]");
  }
  for (double w : ohman.damping_per_s) {
    if (w < 5 || w > 500) fail("ohman.damping_per_s must be in [5, 500]");
  }
  const GesturalParams& g = gestural;
  if (g.vowel_strength <= 0 || g.consonant_strength <= 0)
    fail("gestural: blending strengths must be positive");
  if (g.activation_ramp_s <= 0 || g.activation_ramp_s > 0.2)
    fail("gestural.activation_ramp_ms must be in (0, 200]");
  if (g.release_s < 0 || g.release_s > 0.2) fail("gestural.release_ms must be in [0, 200]");
  if (g.consonant_lead_s < 0 || g.consonant_lead_s > 0.3)
    fail("gestural.consonant_lead_ms must be in [0, 300]");
  if (g.neutral_stiffness_per_s <= 0) fail("gestural.neutral_stiffness_per_s must be positive");
  if (g.jaw_lip_ratio < 0 || g.jaw_lip_ratio > 1.5)
    fail("gestural.jaw_lip_ratio must be in [0, 1.5]");
  if (g.jaw_weight <= 0) fail("gestural.jaw_weight must be positive");
  if (g.contact_stiffness_per_s < 100 || g.contact_stiffness_per_s > 2000)
    fail("gestural.contact_stiffness_per_s must be in [100, 2000]");
}

Speaker ParseSpeaker(const std::string& yaml_text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw DataError(file, LinePlace(static_cast<std::size_t>(e.mark.line) + 1), e.msg);
  }
  if (!root.IsMap()) throw DataError(file, "", "expected a YAML map (a speaker file)");
  Speaker s;
  s.source = yaml_text;
  const Reader r(root, file);
  r.GetString("speaker", "id", &s.id);
  r.GetString("speaker", "language", &s.language);
  std::string model = SpeakerModelName(s.model);
  r.GetString("model", "", &model);
  if (!ParseSpeakerModel(model, &s.model)) {
    throw DataError(file, r.Place("model", "", root["model"]),
                    "unknown model '" + model + "' (ta, ohman, gestural)");
  }
  std::string strategy = StrategyName(s.strategy);
  r.GetString("strategy", "", &strategy);
  if (!ParseStrategy(strategy, &s.strategy)) {
    throw DataError(file, r.Place("strategy", "", root["strategy"]),
                    "unknown strategy '" + strategy + "' (time_locked, look_ahead, expansionist)");
  }
  double ms = s.lead_s * 1000;
  r.Get("anticipation", "lead_ms", &ms);
  s.lead_s = ms / 1000;
  ms = s.look_ahead_s * 1000;
  r.Get("anticipation", "look_ahead_ms", &ms);
  s.look_ahead_s = ms / 1000;
  r.Get("anticipation", "expansion", &s.expansion);
  r.Get("anticipation", "reach_fraction", &s.reach_fraction);

  r.Get("closure_mm", "", &s.closure_mm);
  r.GetParams("rest", "", &s.rest_mm);
  r.Get("vowels", "LA", &s.vowel_la_mm);
  r.Get("vowels", "JA", &s.vowel_ja_mm);
  r.Get("vowels", "PR_rounded", &s.rounded_pr_mm);
  r.Get("vowels", "ST_spread", &s.spread_st_mm);
  r.Get("vowels", "PR_unrounded", &s.unrounded_pr_mm);
  r.Get("vowels", "ST_rounded", &s.rounded_st_mm);
  r.Get("vowels", "ST_back_unrounded", &s.back_unrounded_st_mm);
  r.Get("vowels", "rounded_LA_scale", &s.rounded_la_scale);
  r.Get("vowels", "nasal_LA_scale", &s.nasal_la_scale);
  r.Get("consonants", "bilabial_overshoot_mm", &s.bilabial_overshoot_mm);
  r.Get("consonants", "labiodental_LA", &s.labiodental_la_mm);
  r.Get("consonants", "obstruent_JA", &s.consonant_ja_mm);
  r.Get("consonants", "postalveolar_PR", &s.postalveolar_pr_mm);
  r.GetParams("dynamics", "vowel_stiffness_per_s", &s.stiffness_per_s);
  r.Get("dynamics", "bilabial_stiffness_per_s", &s.bilabial_stiffness_per_s);
  r.Get("dynamics", "labiodental_stiffness_per_s", &s.labiodental_stiffness_per_s);
  r.Get("dynamics", "consonant_stiffness_per_s", &s.consonant_stiffness_per_s);
  r.Get("dynamics", "silence_stiffness_per_s", &s.silence_stiffness_per_s);
  r.Get("dynamics", "min_stiffness_per_s", &s.min_stiffness_per_s);
  r.Get("coupling", "ST_per_PR", &s.st_per_pr);
  r.GetParams("variability", "target_sd_mm", &s.target_sd_mm);
  ms = s.onset_sd_s * 1000;
  r.Get("variability", "onset_sd_ms", &ms);
  s.onset_sd_s = ms / 1000;
  r.Get("variability", "stiffness_sd", &s.stiffness_sd);
  r.Get("variability", "duration_jitter", &s.duration_jitter);
  r.Get("rate", "min", &s.rate_min);
  r.Get("rate", "max", &s.rate_max);
  r.Get("face", "mouth_width_mm", &s.mouth_width_mm);
  r.Get("face", "scale", &s.face_scale);
  r.Get("face", "head_rotation_deg", &s.head_rotation_deg);
  r.Get("face", "head_translation_mm", &s.head_translation_mm);
  ReadModelSections(r, &s);
  double marker_distance = -1.0;
  r.Get("lip_markers", "distance_at_closure_mm", &marker_distance);
  if (root["lip_markers"] && root["lip_markers"]["distance_at_closure_mm"]) {
    if (marker_distance < 0) {
      throw DataError(file, r.Place("lip_markers", "distance_at_closure_mm", root["lip_markers"]),
                      "expected a distance >= 0 mm");
    }
    s.SetMarkerDistanceAtClosure(marker_distance);
  }
  s.Validate(file);
  return s;
}

Speaker LoadSpeaker(const std::filesystem::path& path) {
  return ParseSpeaker(ReadFile(path), path.string());
}

}  // namespace labial::sim
