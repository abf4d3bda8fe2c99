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

PhoneSequence Phonemize(std::string_view text, const Inventory& inventory,
                        const PhonemizeOptions& options, const PronunciationLexicon* lexicon,
                        PhonemizeSummary* summary) {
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
  const SymbolMap espeak_map = SymbolMap::Builtin("espeak", options.language);
  const std::string utf8 = DecodeTextToUtf8(text, "text");
  const std::string voice = options.voice.empty() ? options.language : options.voice;

  Collected collected;
  std::vector<std::int16_t> audio;
  if (options.keep_audio) collected.audio = &audio;
  int sample_rate = 0;
  {
    std::lock_guard lock(EspeakMutex());
    sample_rate = EspeakSampleRate();
    if (espeak_SetVoiceByName(voice.c_str()) != EE_OK) {
      throw DataError(fmt::format("espeak-ng has no voice '{}' (see espeak-ng --voices)", voice));
    }
    espeak_SetParameter(espeakRATE, options.rate_wpm, 0);
    const espeak_ERROR error = espeak_Synth(utf8.c_str(), utf8.size() + 1, 0, POS_CHARACTER, 0,
                                            espeakCHARS_UTF8, nullptr, &collected);
    espeak_Synchronize();
    if (error != EE_OK) {
      throw DataError(fmt::format("espeak-ng failed to synthesise the text (error {})",
                                  static_cast<int>(error)));
    }
  }

  // Phones with their espeak word groups. A group is the whitespace-delimited token where a word
  // event starts; word events inside the same token ("l'" + "orée") share one group.
  const auto offsets = CodePointOffsets(utf8);
  std::vector<TimedPhone> phones;
  std::vector<std::string_view> group_tokens;
  std::size_t last_token_start = std::string::npos;
  std::vector<std::string> mnemonics;
  for (const RawEvent& e : collected.events) {
    if (e.kind == RawEvent::kWord) {
      const std::size_t cp =
          e.text_position > 0 ? static_cast<std::size_t>(e.text_position - 1) : 0;
      const std::size_t byte = offsets[std::min(cp, offsets.size() - 1)];
      const auto [token_start, token] = TokenAt(utf8, byte);
      if (token_start != last_token_start) {
        group_tokens.push_back(token);
        last_token_start = token_start;
      }
      continue;
    }
    // "(en)" and "(fr)" mark a switch of espeak-ng's language for a foreign word, not a phoneme.
    if (e.mnemonic.empty() || e.mnemonic.front() == '(') continue;
    mnemonics.push_back(e.mnemonic);
    // espeak-ng's pauses all start with '_' ("_", "_:", "_!", "_|"); the map names the rest.
    static const SymbolTarget kPause{{std::string(kPauseSymbol)}};
    const SymbolTarget* target = e.mnemonic.front() == '_' ? &kPause : espeak_map.Find(e.mnemonic);
    if (target == nullptr) {
      throw DataError(DataDir() / "phonetics" / "maps" / ("espeak_" + options.language + ".tsv"),
                      "",
                      fmt::format("espeak-ng phoneme '{}' is not in the espeak map: expected "
                                  "an entry for it",
                                  e.mnemonic));
    }
    for (std::size_t k = 0; k < target->symbols.size(); ++k) {
      TimedPhone phone;
      phone.symbol = target->symbols[k];
      phone.label = e.mnemonic;
      phone.start = e.sample;
      phone.group = group_tokens.empty() ? 0 : group_tokens.size() - 1;
      phones.push_back(std::move(phone));
    }
    if (target->symbols.size() > 1) {
      // Several phonemes for one event: mark the split with a sentinel on the start of the next
      // ones; resolved below once the event's end is known.
      for (std::size_t k = phones.size() - target->symbols.size() + 1; k < phones.size(); ++k) {
        phones[k].start = -1;
      }
    }
  }
  // Ends: the next event's start; the last ends with the synthesis.
  const long total = std::max(collected.total_samples, phones.empty() ? 0L : phones.back().start);
  for (std::size_t i = 0; i < phones.size();) {
    std::size_t j = i + 1;
    while (j < phones.size() && phones[j].start == -1) ++j;  // parts of one event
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

  // Lexicon: replace the non-pause phones of each listed word.
  std::size_t lexicon_words = 0;
  if (lexicon != nullptr && lexicon->size() > 0) {
    std::vector<TimedPhone> replaced;
    std::size_t i = 0;
    while (i < phones.size()) {
      const std::size_t group = phones[i].group;
      std::size_t j = i;
      while (j < phones.size() && phones[j].group == group) ++j;
      const std::vector<std::string>* entry =
          group < group_tokens.size() ? lexicon->Find(group_tokens[group]) : nullptr;
      std::size_t first = i;
      while (first < j && phones[first].symbol == kPauseSymbol) ++first;
      std::size_t last = j;
      while (last > first && phones[last - 1].symbol == kPauseSymbol) --last;
      if (entry == nullptr || first == last || entry->empty()) {
        replaced.insert(replaced.end(), phones.begin() + static_cast<long>(i),
                        phones.begin() + static_cast<long>(j));
        i = j;
        continue;
      }
      ++lexicon_words;
      replaced.insert(replaced.end(), phones.begin() + static_cast<long>(i),
                      phones.begin() + static_cast<long>(first));
      const long span_start = phones[first].start;
      const long span_end = phones[last - 1].end;
      double weight_total = 0.0;
      std::vector<double> weights;
      for (const auto& symbol : *entry) {
        const Phoneme* p = inventory.Find(symbol);
        const double w = p != nullptr && p->typical_duration_s > 0 ? p->typical_duration_s : 0.07;
        weights.push_back(w);
        weight_total += w;
      }
      double cumulative = 0.0;
      for (std::size_t k = 0; k < entry->size(); ++k) {
        TimedPhone phone;
        phone.symbol = (*entry)[k];
        phone.label = "lexicon";
        phone.group = group;
        phone.start = span_start + static_cast<long>(static_cast<double>(span_end - span_start) *
                                                     cumulative / weight_total);
        cumulative += weights[k];
        phone.end =
            k + 1 == entry->size()
                ? span_end
                : span_start + static_cast<long>(static_cast<double>(span_end - span_start) *
                                                 cumulative / weight_total);
        replaced.push_back(std::move(phone));
      }
      replaced.insert(replaced.end(), phones.begin() + static_cast<long>(last),
                      phones.begin() + static_cast<long>(j));
      i = j;
    }
    phones = std::move(replaced);
  }

  // To seconds; a leading pause for the silence before the first phoneme; merge and filter pauses.
  PhoneSequence sequence;
  sequence.language = inventory.language();
  const double rate = static_cast<double>(sample_rate);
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
    push(std::string(kPauseSymbol), "", 0.0, static_cast<double>(phones.front().start) / rate);
  }
  for (const TimedPhone& phone : phones) {
    push(phone.symbol, phone.label, static_cast<double>(phone.start) / rate,
         static_cast<double>(phone.end) / rate);
  }
  if (summary != nullptr) {
    summary->num_words = group_tokens.size();
    summary->num_phonemes = sequence.num_phonemes();
    summary->num_lexicon_words = lexicon_words;
    summary->espeak_mnemonics = std::move(mnemonics);
    summary->duration_s = static_cast<double>(total) / rate;
    summary->audio = std::move(audio);
    summary->sample_rate = sample_rate;
  }
  Log().debug("phonemize: {} words, {} phonemes, {} from the lexicon", group_tokens.size(),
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
