#include "core/phonetics/phonemize.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <mutex>
#include <utility>

#include <espeak-ng/speak_lib.h>
#include <fmt/format.h>

#include "core/annotation/internal.h"
#include "core/atomic_file.h"
#include "core/data_dir.h"
#include "core/error.h"
#include "core/log.h"

namespace labial {
namespace {

struct RawEvent {
  enum Kind { kWord, kPhoneme } kind = kPhoneme;
  std::string mnemonic;
  int text_position = 0;  // 1-based code point
  long sample = 0;
};

struct Collected {
  std::vector<RawEvent> events;
  long total_samples = 0;
  std::vector<std::int16_t>* audio = nullptr;  // the samples too, when asked
};

int SynthCallback(short* wav, int num_samples, espeak_EVENT* events) {
  if (events == nullptr) return 0;
  auto* collected = static_cast<Collected*>(events->user_data);
  if (collected == nullptr) return 0;
  if (num_samples > 0) collected->total_samples += num_samples;
  if (num_samples > 0 && wav != nullptr && collected->audio != nullptr) {
    collected->audio->insert(collected->audio->end(), wav, wav + num_samples);
  }
  for (espeak_EVENT* e = events; e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    if (e->type == espeakEVENT_WORD) {
      RawEvent raw;
      raw.kind = RawEvent::kWord;
      raw.text_position = e->text_position;
      raw.sample = e->sample;
      collected->events.push_back(std::move(raw));
    } else if (e->type == espeakEVENT_PHONEME) {
      RawEvent raw;
      raw.kind = RawEvent::kPhoneme;
      raw.mnemonic = std::string(e->id.string, strnlen(e->id.string, sizeof(e->id.string)));
      raw.text_position = e->text_position;
      raw.sample = e->sample;
      collected->events.push_back(std::move(raw));
    }
  }
  return 0;
}

std::mutex& EspeakMutex() {
  static std::mutex mutex;
  return mutex;
}

// Initialises libespeak-ng once; returns its sample rate.
int EspeakSampleRate() {
  static const int sample_rate = [] {
    const int rate =
        espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                          espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
    if (rate > 0) espeak_SetSynthCallback(SynthCallback);
    return rate;
  }();
  if (sample_rate <= 0) {
    throw DataError("libespeak-ng could not be initialised (is espeak-ng-data installed?)");
  }
  return sample_rate;
}

// Byte offsets of every code point of a UTF-8 text, plus one past the end.
std::vector<std::size_t> CodePointOffsets(std::string_view text) {
  std::vector<std::size_t> offsets;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) offsets.push_back(i);
  }
  offsets.push_back(text.size());
  return offsets;
}

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// The whitespace-delimited token at byte `start` (moving back to the token's first byte).
std::pair<std::size_t, std::string_view> TokenAt(std::string_view text, std::size_t start) {
  start = std::min(start, text.size());
  while (start > 0 && !IsSpace(text[start - 1])) --start;
  std::size_t end = start;
  while (end < text.size() && !IsSpace(text[end])) ++end;
  return {start, text.substr(start, end - start)};
}

struct TimedPhone {
  std::string symbol;  // canonical or kPauseSymbol
  std::string label;   // espeak mnemonic or "lexicon"
  long start = 0;
  long end = 0;
  std::size_t group = 0;  // word group
};

}  // namespace

std::string PronunciationLexicon::NormalizeWord(std::string_view word) {
  static const std::string_view kPunctuation[] = {"«", "»", "“", "”", "„", "…", "‘", "’", "—", "–"};
  auto strip = [&](bool front) {
    bool changed = true;
    while (changed && !word.empty()) {
      changed = false;
      const char c = front ? word.front() : word.back();
      if (static_cast<unsigned char>(c) < 0x80 && std::ispunct(static_cast<unsigned char>(c)) &&
          c != '\'' && c != '-') {
        front ? word.remove_prefix(1) : word.remove_suffix(1);
        changed = true;
        continue;
      }
      for (const auto p : kPunctuation) {
        if (front ? word.substr(0, p.size()) == p
                  : (word.size() >= p.size() && word.substr(word.size() - p.size()) == p)) {
          front ? word.remove_prefix(p.size()) : word.remove_suffix(p.size());
          changed = true;
          break;
        }
      }
    }
  };
  strip(true);
  strip(false);
  std::string out(word);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto c = static_cast<unsigned char>(out[i]);
    if (c >= 'A' && c <= 'Z') {
      out[i] = static_cast<char>(c + 32);
    } else if (c == 0xC3 && i + 1 < out.size()) {
      const auto d = static_cast<unsigned char>(out[i + 1]);
      if (d >= 0x80 && d <= 0x9E && d != 0x97) out[i + 1] = static_cast<char>(d + 0x20);
      ++i;
    } else if (c == 0xC5 && i + 1 < out.size() && static_cast<unsigned char>(out[i + 1]) == 0x92) {
      out[i + 1] = static_cast<char>(0x93);  // Œ -> œ
      ++i;
    } else if (c == 0xE2 && i + 2 < out.size() && static_cast<unsigned char>(out[i + 1]) == 0x80 &&
               static_cast<unsigned char>(out[i + 2]) == 0x99) {
      out.replace(i, 3, "'");  // typographic apostrophe
    }
  }
  return out;
}

PronunciationLexicon PronunciationLexicon::LoadFile(const std::filesystem::path& path,
                                                    const Inventory& inventory,
                                                    const SymbolMap& map) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path, "", "no such lexicon file");
  return Parse(ReadFile(path), path, inventory, map);
}

PronunciationLexicon PronunciationLexicon::Parse(std::string_view bytes,
                                                 const std::filesystem::path& file,
                                                 const Inventory& inventory, const SymbolMap& map) {
  const std::string text = DecodeTextToUtf8(bytes, file);
  PronunciationLexicon lexicon;
  const auto lines = internal::SplitLines(text);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const auto fields = internal::SplitFields(lines[n]);
    if (fields.empty() || fields[0].front() == '%') continue;
    if (fields.size() < 2) {
      throw DataError(file, LinePlace(n + 1),
                      fmt::format("'{}': expected 'WORD PHONEME...'", lines[n]));
    }
    std::vector<std::string> phonemes;
    for (std::size_t k = 1; k < fields.size(); ++k) {
      const std::string token(fields[k]);
      if (inventory.Find(token) != nullptr) {
        phonemes.push_back(token);
        continue;
      }
      const SymbolTarget* target = map.Find(token);
      bool ok = target != nullptr && !target->is_pause();
      if (ok) {
        for (const auto& s : target->symbols) ok = ok && inventory.Find(s) != nullptr;
      }
      if (!ok) {
        throw DataError(file, LinePlace(n + 1),
                        fmt::format("unknown phoneme '{}' for the word '{}': expected a phoneme "
                                    "of the '{}' inventory (or SAMPA/IPA for it)",
                                    token, fields[0], inventory.language()));
      }
      phonemes.insert(phonemes.end(), target->symbols.begin(), target->symbols.end());
    }
    lexicon.Add(fields[0], std::move(phonemes));
  }
  return lexicon;
}

void PronunciationLexicon::Add(std::string_view word, std::vector<std::string> phonemes) {
  entries_[NormalizeWord(word)] = std::move(phonemes);
}

const std::vector<std::string>* PronunciationLexicon::Find(std::string_view word) const {
  const auto it = entries_.find(NormalizeWord(word));
  return it == entries_.end() ? nullptr : &it->second;
}

bool PhonemizeOptions::Check() const {
  return !language.empty() && rate_wpm >= 80 && rate_wpm <= 450 && min_pause_s >= 0.0 &&
         min_pause_s < 1.0;
}

namespace {

void CheckPhonemizeOptions(const Inventory& inventory, const PhonemizeOptions& options) {
  if (!options.Check()) {
    throw UsageError(
        fmt::format("phonemize options: expected a language, a rate of 80..450 words "
                    "per minute and min_pause_s in [0, 1) (got '{}', {}, {})",
                    options.language, options.rate_wpm, options.min_pause_s));
  }
  if (inventory.language() != options.language) {
    throw UsageError(fmt::format("phonemize: the inventory is '{}' but the language is '{}'",
                                 inventory.language(), options.language));
  }
}

// espeak-ng's events for `utf8`, synthesised with `voice`; returns the sample rate.
int RunEspeak(const std::string& utf8, const std::string& voice, int rate_wpm,
              Collected* collected) {
  std::lock_guard lock(EspeakMutex());
  const int sample_rate = EspeakSampleRate();
  if (espeak_SetVoiceByName(voice.c_str()) != EE_OK) {
    throw DataError(fmt::format("espeak-ng has no voice '{}' (see espeak-ng --voices)", voice));
  }
  espeak_SetParameter(espeakRATE, rate_wpm, 0);
  const espeak_ERROR error = espeak_Synth(utf8.c_str(), utf8.size() + 1, 0, POS_CHARACTER, 0,
                                          espeakCHARS_UTF8, nullptr, collected);
  espeak_Synchronize();
  if (error != EE_OK) {
    throw DataError(
        fmt::format("espeak-ng failed to synthesise the text (error {})", static_cast<int>(error)));
  }
  return sample_rate;
}

// espeak-ng phoneme mnemonics onto the inventory through the espeak map, following espeak-ng's
// switches of phoneme table ("(en)" before an English word in French text, "(fr)" after it).
class EspeakMnemonics {
 public:
  EspeakMnemonics(const PhonemizeOptions& options, std::string voice)
      : map_(SymbolMap::Builtin("espeak", options.language)),
        language_(options.language),
        voice_(std::move(voice)) {}

  // A "(TABLE)" event: espeak-ng switches to its phoneme table TABLE.
  void SwitchTable(std::string_view event) {
    const std::string table(event.substr(1, event.size() >= 2 ? event.size() - 2 : 0));
    table_ = table == language_ || table == voice_ ? std::string() : table;
  }

  // Whether the mnemonic is no phone (@drop): its time goes to the phone before it.
  bool Drops(std::string_view mnemonic) const {
    if (!table_.empty()) return map_.Drops(table_ + ":" + std::string(mnemonic));
    return (voice_ != language_ && map_.Drops(voice_ + ":" + std::string(mnemonic))) ||
           map_.Drops(mnemonic);
  }

  // The target of a phoneme event; throws DataError naming an unmapped mnemonic.
  const SymbolTarget& Target(const std::string& mnemonic) const {
    // espeak-ng's pauses all start with '_' ("_", "_:", "_!", "_|"); the map names the rest.
    static const SymbolTarget kPause{{std::string(kPauseSymbol)}};
    if (mnemonic.front() == '_') return kPause;
    const SymbolTarget* target = nullptr;
    if (!table_.empty()) {
      target = map_.Find(table_ + ":" + mnemonic);
    } else {
      if (voice_ != language_) target = map_.Find(voice_ + ":" + mnemonic);
      if (target == nullptr) target = map_.Find(mnemonic);
    }
    if (target != nullptr) return *target;
    const auto file = DataDir() / "phonetics" / "maps" / ("espeak_" + language_ + ".tsv");
    if (!table_.empty()) {
      throw DataError(
          file, "",
          fmt::format("espeak-ng phoneme '{}' of its '{}' table (a word espeak-ng reads "
                      "as '{}') is not in the espeak map: expected an entry '{}:{}'",
                      mnemonic, table_, table_, table_, mnemonic));
    }
    throw DataError(file, "",
                    fmt::format("espeak-ng phoneme '{}' (voice '{}') is not in the espeak map: "
                                "expected an entry for it",
                                mnemonic, voice_));
  }

 private:
  SymbolMap map_;
  std::string language_;
  std::string voice_;
  std::string table_;  // empty: the voice's own table
};

struct MappedEvents {
  std::vector<TimedPhone> phones;  // starts set; parts of one event after the first start at -1
  std::vector<std::string_view> group_tokens;
  std::vector<std::string> mnemonics;
};

// Phones with their espeak word groups. A group is the whitespace-delimited token where a word
// event starts; word events inside the same token ("l'" + "orée") share one group.
MappedEvents MapEvents(const Collected& collected, std::string_view utf8, EspeakMnemonics& espeak) {
  MappedEvents out;
  const auto offsets = CodePointOffsets(utf8);
  std::size_t last_token_start = std::string::npos;
  for (const RawEvent& e : collected.events) {
    if (e.kind == RawEvent::kWord) {
      const std::size_t cp =
          e.text_position > 0 ? static_cast<std::size_t>(e.text_position - 1) : 0;
      const std::size_t byte = offsets[std::min(cp, offsets.size() - 1)];
      const auto [token_start, token] = TokenAt(utf8, byte);
      if (token_start != last_token_start) {
        out.group_tokens.push_back(token);
        last_token_start = token_start;
      }
      continue;
    }
    if (e.mnemonic.empty()) continue;
    // "(en)", "(fr)": espeak-ng switches its phoneme table for a foreign word; not a phoneme.
    if (e.mnemonic.front() == '(') {
      espeak.SwitchTable(e.mnemonic);
      continue;
    }
    out.mnemonics.push_back(e.mnemonic);
    if (espeak.Drops(e.mnemonic)) continue;
    const SymbolTarget& target = espeak.Target(e.mnemonic);
    auto& phones = out.phones;
    // A phoneme whose entry ends with the phone that the next one starts with (en-us's rhotic
    // vowels "o@" -> OW R before the linking "r" -> R) gives that phone once.
    if (!phones.empty() && phones.back().start == -1 &&
        phones.back().symbol == target.symbols.front()) {
      phones.pop_back();
    }
    for (std::size_t k = 0; k < target.symbols.size(); ++k) {
      TimedPhone phone;
      phone.symbol = target.symbols[k];
      phone.label = e.mnemonic;
      // Several phonemes for one event: the later parts start at -1 until the event's end is
      // known (ResolveEnds).
      phone.start = k == 0 ? e.sample : -1;
      phone.group = out.group_tokens.empty() ? 0 : out.group_tokens.size() - 1;
      phones.push_back(std::move(phone));
    }
  }
  return out;
}

// Ends: the next event's start; the last ends with the synthesis at `total` samples. The parts of
// one event share its span equally, and so do phonemes whose events come at the same sample
// (espeak-ng reports French [w] of "trois" at the sample of the vowel after it), so that no
// phoneme has zero length. (Pauses keep their own span, zero-length ones being dropped later.)
void ResolveEnds(std::vector<TimedPhone>& phones, long total) {
  const auto is_pause = [&](std::size_t k) { return phones[k].symbol == kPauseSymbol; };
  for (std::size_t i = 0; i < phones.size();) {
    std::size_t j = i + 1;
    while (j < phones.size() &&
           (phones[j].start == -1 ||  // parts of one event
            (phones[j].start == phones[i].start && !is_pause(i) && !is_pause(j)))) {
      ++j;
    }
    const long end = j < phones.size() ? phones[j].start : total;
    const long start = phones[i].start;
    const std::size_t parts = j - i;
    for (std::size_t k = 0; k < parts; ++k) {
      phones[i + k].start = start + (end - start) * static_cast<long>(k) / static_cast<long>(parts);
      phones[i + k].end =
          start + (end - start) * static_cast<long>(k + 1) / static_cast<long>(parts);
    }
    i = j;
  }
}

// A phoneme that espeak-ng still reports at the sample of the pause after it ("mill." : its l)
// shares the span of the phoneme before it (or, first after a pause, half the pause after it).
void GiveZeroLengthPhonemesTime(std::vector<TimedPhone>& phones) {
  const auto is_pause = [&](std::size_t k) { return phones[k].symbol == kPauseSymbol; };
  for (std::size_t i = 0; i < phones.size(); ++i) {
    if (is_pause(i) || phones[i].end > phones[i].start) continue;
    if (i > 0 && !is_pause(i - 1)) {
      const long mid = (phones[i - 1].start + phones[i].end) / 2;
      phones[i - 1].end = phones[i].start = mid;
    } else if (i + 1 < phones.size()) {
      const long mid = (phones[i].start + phones[i + 1].end) / 2;
      phones[i].end = phones[i + 1].start = mid;
    }
  }
}

// The lexicon's phonemes of one word, sharing the span [span_start, span_end) in proportion to
// their typical durations.
void AppendLexiconWord(const std::vector<std::string>& entry, std::size_t group, long span_start,
                       long span_end, const Inventory& inventory, std::vector<TimedPhone>& out) {
  double weight_total = 0.0;
  std::vector<double> weights;
  for (const auto& symbol : entry) {
    const Phoneme* p = inventory.Find(symbol);
    const double w = p != nullptr && p->typical_duration_s > 0 ? p->typical_duration_s : 0.07;
    weights.push_back(w);
    weight_total += w;
  }
  const auto at = [&](double fraction) {
    return span_start + static_cast<long>(static_cast<double>(span_end - span_start) * fraction);
  };
  double cumulative = 0.0;
  for (std::size_t k = 0; k < entry.size(); ++k) {
    TimedPhone phone;
    phone.symbol = entry[k];
    phone.label = "lexicon";
    phone.group = group;
    phone.start = at(cumulative / weight_total);
    cumulative += weights[k];
    phone.end = k + 1 == entry.size() ? span_end : at(cumulative / weight_total);
    out.push_back(std::move(phone));
  }
}

// Replaces the non-pause phones of each word that the lexicon lists; returns how many words.
std::size_t ApplyLexicon(std::vector<TimedPhone>& phones,
                         const std::vector<std::string_view>& group_tokens,
                         const PronunciationLexicon& lexicon, const Inventory& inventory) {
  std::size_t lexicon_words = 0;
  std::vector<TimedPhone> replaced;
  const auto copy = [&](std::size_t from, std::size_t to) {
    replaced.insert(replaced.end(), phones.begin() + static_cast<long>(from),
                    phones.begin() + static_cast<long>(to));
  };
  std::size_t i = 0;
  while (i < phones.size()) {
    const std::size_t group = phones[i].group;
    std::size_t j = i;
    while (j < phones.size() && phones[j].group == group) ++j;
    const std::vector<std::string>* entry =
        group < group_tokens.size() ? lexicon.Find(group_tokens[group]) : nullptr;
    std::size_t first = i;
    while (first < j && phones[first].symbol == kPauseSymbol) ++first;
    std::size_t last = j;
    while (last > first && phones[last - 1].symbol == kPauseSymbol) --last;
    if (entry == nullptr || first == last || entry->empty()) {
      copy(i, j);
    } else {
      ++lexicon_words;
      copy(i, first);
      AppendLexiconWord(*entry, group, phones[first].start, phones[last - 1].end, inventory,
                        replaced);
      copy(last, j);
    }
    i = j;
  }
  phones = std::move(replaced);
  return lexicon_words;
}

// To seconds; a leading pause for the silence before the first phoneme; adjacent pauses merged,
// short ones (and all with keep_pauses off) dropped.
PhoneSequence ToSequence(const std::vector<TimedPhone>& phones, double sample_rate,
                         const Inventory& inventory, const PhonemizeOptions& options) {
  PhoneSequence sequence;
  sequence.language = inventory.language();
  auto push = [&](std::string symbol, std::string label, double start, double end) {
    const bool pause = symbol == kPauseSymbol;
    if (pause) {
      if (!options.keep_pauses || end - start < options.min_pause_s) return;
      if (!sequence.phones.empty() && sequence.phones.back().pause) {
        sequence.phones.back().end_s = end;
        return;
      }
    }
    Phone phone;
    phone.start_s = start;
    phone.end_s = end;
    phone.symbol = std::move(symbol);
    phone.pause = pause;
    phone.label = std::move(label);
    sequence.phones.push_back(std::move(phone));
  };
  if (!phones.empty() && phones.front().start > 0) {
    push(std::string(kPauseSymbol), "", 0.0,
         static_cast<double>(phones.front().start) / sample_rate);
  }
  for (const TimedPhone& phone : phones) {
    push(phone.symbol, phone.label, static_cast<double>(phone.start) / sample_rate,
         static_cast<double>(phone.end) / sample_rate);
  }
  return sequence;
}

}  // namespace

PhoneSequence Phonemize(std::string_view text, const Inventory& inventory,
                        const PhonemizeOptions& options, const PronunciationLexicon* lexicon,
                        PhonemizeSummary* summary) {
  CheckPhonemizeOptions(inventory, options);
  const std::string voice = options.voice.empty() ? options.language : options.voice;
  EspeakMnemonics espeak(options, voice);
  const std::string utf8 = DecodeTextToUtf8(text, "text");
  Collected collected;
  std::vector<std::int16_t> audio;
  if (options.keep_audio) collected.audio = &audio;
  const int sample_rate = RunEspeak(utf8, voice, options.rate_wpm, &collected);

  MappedEvents events = MapEvents(collected, utf8, espeak);
  std::vector<TimedPhone>& phones = events.phones;
  // (At least one sample for a last phoneme that espeak-ng reports at the end of its audio.)
  long total = collected.total_samples;
  for (const TimedPhone& phone : phones) {
    total = std::max(total, phone.start + (phone.symbol == kPauseSymbol ? 0 : 1));
  }
  ResolveEnds(phones, total);
  GiveZeroLengthPhonemesTime(phones);
  const std::size_t lexicon_words =
      lexicon != nullptr && lexicon->size() > 0
          ? ApplyLexicon(phones, events.group_tokens, *lexicon, inventory)
          : 0;
  PhoneSequence sequence = ToSequence(phones, static_cast<double>(sample_rate), inventory, options);

  if (summary != nullptr) {
    summary->num_words = events.group_tokens.size();
    summary->num_phonemes = sequence.num_phonemes();
    summary->num_lexicon_words = lexicon_words;
    summary->espeak_mnemonics = std::move(events.mnemonics);
    summary->duration_s = static_cast<double>(total) / static_cast<double>(sample_rate);
    summary->audio = std::move(audio);
    summary->sample_rate = sample_rate;
  }
  Log().debug("phonemize: {} words, {} phonemes, {} from the lexicon", events.group_tokens.size(),
              sequence.num_phonemes(), lexicon_words);
  return sequence;
}

std::string IpaString(const PhoneSequence& sequence, const Inventory& inventory) {
  std::string out;
  for (const Phone& phone : sequence.phones) {
    if (phone.pause) continue;
    const Phoneme* p = inventory.Find(phone.symbol);
    out += p != nullptr ? p->ipa : phone.symbol;
  }
  return out;
}

}  // namespace labial
