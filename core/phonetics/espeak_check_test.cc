// Phonemize on ordinary text in French, English and German, checked sentence by sentence against
// the espeak-ng program's own output for the same voice (core/phonetics/testdata/sentences_*.txt,
// 100+ sentences each, with punctuation, numbers, abbreviations, apostrophes, hyphens, questions):
//   - `espeak-ng -q -x --sep=+`: the phoneme mnemonics, which must be those of Phonemize's events;
//   - `espeak-ng -q --ipa --sep=+`: the IPA, which through the language's IPA map
//     (data/phonetics/maps/ipa_<lang>.tsv) must give Phonemize's phones.
// Skipped when the espeak-ng program is absent.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/annotation/internal.h"
#include "core/atomic_file.h"
#include "core/phonetics/phonemize.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

bool HaveEspeakProgram() { return std::system("command -v espeak-ng > /dev/null 2>&1") == 0; }

std::vector<std::string> ReadSentences(const std::string& language) {
  const auto path = labial::testing::SourceDir() / "core/phonetics/testdata" /
                    fmt::format("sentences_{}.txt", language);
  const std::string text = ReadFile(path);
  std::vector<std::string> sentences;
  for (const auto line : internal::SplitLines(text)) {
    if (!line.empty() && line.front() != '%') sentences.emplace_back(line);
  }
  return sentences;
}

// The output of `espeak-ng -q MODE --sep=+ -v VOICE SENTENCE` for every sentence, from one shell
// loop (one espeak-ng process per sentence, so that each output is the sentence's alone).
std::vector<std::string> EspeakOutputs(const std::vector<std::string>& sentences,
                                       const std::string& voice, const std::string& mode,
                                       const labial::testing::TempDir& dir) {
  const auto file = dir / "sentences.txt";
  {
    std::ofstream out(file);
    for (const auto& s : sentences) out << s << '\n';
  }
  constexpr std::string_view kEnd = "@@end@@\n";
  std::string output;
  const int status = labial::testing::RunCommand(
      fmt::format("while IFS= read -r s; do espeak-ng -q {} --sep=+ -v {} \"$s\"; echo '{}'; "
                  "done < '{}'",
                  mode, voice, kEnd.substr(0, kEnd.size() - 1), file.string()),
      &output);
  EXPECT_EQ(status, 0) << output;
  std::vector<std::string> outputs;
  std::size_t from = 0;
  for (std::size_t at; (at = output.find(kEnd, from)) != std::string::npos; from = at + kEnd.size())
    outputs.push_back(output.substr(from, at - from));
  return outputs;
}

void EraseAll(std::string& s, std::string_view what) {
  for (std::size_t at; (at = s.find(what)) != std::string::npos;) s.erase(at, what.size());
}

// The tokens of a --sep=+ output: split at '+' and white space, espeak-ng's "(en)" switches of
// phoneme table and its pauses ("_:", "_!") removed, and the stress marks in `stress_marks`.
std::vector<std::string> SepTokens(std::string text, const std::vector<std::string>& stress_marks) {
  text = std::regex_replace(text, std::regex(R"(\([a-z-]+\))"), " ");
  for (const auto& mark : stress_marks) EraseAll(text, mark);
  std::vector<std::string> tokens;
  std::string token;
  const auto flush = [&] {
    // A pause may be written glued to the next phoneme ("_!n").
    if (!token.empty() && token.front() == '_') {
      token.erase(0, std::min(token.size(), token.find_first_not_of("_:!|;^")));
    }
    if (!token.empty()) tokens.push_back(token);
    token.clear();
  };
  for (const char c : text) {
    if (c == '+' || c == ' ' || c == '\n' || c == '\t') {
      flush();
    } else {
      token += c;
    }
  }
  flush();
  return tokens;
}

// Byte length of the UTF-8 code point starting at s[i].
std::size_t CodePointLength(std::string_view s, std::size_t i) {
  std::size_t n = 1;
  while (i + n < s.size() && (static_cast<unsigned char>(s[i + n]) & 0xC0) == 0x80) ++n;
  return n;
}

// One IPA token of espeak-ng (one of its phonemes) onto inventory symbols through the IPA map:
// the whole token, else its longest mapped prefixes in turn (en-us writes A@ as one token ɑːɹ).
// espeak-ng writes "??" for a phoneme without IPA (German UR): "*" here, any phones.
std::vector<std::string> IpaTokenSymbols(std::string token, const SymbolMap& ipa) {
  EraseAll(token, "-");  // the '-' of espeak-ng's reduced-vowel names (e-, @-) left in its IPA
  if (token == "??") return {"*"};
  std::vector<std::string> symbols;
  std::size_t i = 0;
  while (i < token.size()) {
    std::size_t best = 0;
    const SymbolTarget* best_target = nullptr;
    bool dropped = false;
    for (std::size_t len = CodePointLength(token, i); i + len <= token.size();
         len += CodePointLength(token, i + len)) {
      const std::string part = token.substr(i, len);
      if (const SymbolTarget* t = ipa.Find(part); t != nullptr) {
        best = len;
        best_target = t;
        dropped = false;
      } else if (ipa.Drops(part)) {
        best = len;
        dropped = true;
      }
      if (i + len == token.size()) break;
    }
    if (best == 0) {
      ADD_FAILURE() << "espeak-ng's IPA '" << token.substr(i) << "' (of the token '" << token
                    << "') is not in the IPA map";
      return symbols;
    }
    if (!dropped && !best_target->is_pause()) {
      symbols.insert(symbols.end(), best_target->symbols.begin(), best_target->symbols.end());
    }
    i += best;
  }
  return symbols;
}

struct Voice {
  const char* language;
  const char* voice;
};

class EspeakSentences : public ::testing::TestWithParam<Voice> {};

TEST_P(EspeakSentences, PhonemizeGivesEspeakNgsPhonemesAndIpa) {
  if (!HaveEspeakProgram()) GTEST_SKIP() << "espeak-ng program not installed";
  const std::string language = GetParam().language;
  const std::string voice = GetParam().voice;
  const std::vector<std::string> sentences = ReadSentences(language);
  ASSERT_GE(sentences.size(), 100u);
  const labial::testing::TempDir dir;
  const auto mnemonics_out = EspeakOutputs(sentences, voice, "-x", dir);
  const auto ipa_out = EspeakOutputs(sentences, voice, "--ipa", dir);
  ASSERT_EQ(mnemonics_out.size(), sentences.size());
  ASSERT_EQ(ipa_out.size(), sentences.size());

  const Inventory inventory = Inventory::Load(language);
  const SymbolMap ipa = SymbolMap::Builtin("ipa", language);
  PhonemizeOptions options;
  options.language = language;
  options.voice = voice;
  std::size_t same_mnemonics = 0;
  std::size_t same_ipa = 0;
  for (std::size_t n = 0; n < sentences.size(); ++n) {
    SCOPED_TRACE(sentences[n]);
    PhonemizeSummary summary;
    PhoneSequence sequence;
    ASSERT_NO_THROW(sequence = Phonemize(sentences[n], inventory, options, nullptr, &summary));

    // The mnemonics of the events are those of espeak-ng's translation.
    std::vector<std::string> events;
    for (const auto& m : summary.espeak_mnemonics) {
      if (m.front() != '_') events.push_back(m);
    }
    auto translated = SepTokens(mnemonics_out[n], {"'", ",", "%", "="});
    // -x writes espeak-ng's lengthening of a phoneme as ':' after it ("t+'o:" in "tôt"); the event
    // names the phoneme alone, whose duration carries the lengthening.
    for (std::size_t k = 0; k < translated.size() && k < events.size(); ++k) {
      if (translated[k] == events[k] + ":") translated[k] = events[k];
    }
    EXPECT_EQ(events, translated) << mnemonics_out[n];
    same_mnemonics += events == translated;

    // The phones are espeak-ng's IPA through the IPA map.
    std::vector<std::string> from_ipa;
    for (const auto& token : SepTokens(ipa_out[n], {"ˈ", "ˌ"})) {
      for (auto& s : IpaTokenSymbols(token, ipa)) {
        // espeak-ng writes the one German /r/ (mnemonic r) as [ɾ] or [r] by context.
        if (language == "de" && s == "r") s = "R";
        // en-us's rhotic vowels: espeak-ng's IPA writes their ɹ and the next r's ("dˈʊɹɹɪŋ"),
        // Phonemize gives the one r (a phoneme ending with the phone the next starts with).
        if (voice == "en-us" && s == "R" && !from_ipa.empty() && from_ipa.back() == "R") continue;
        from_ipa.push_back(std::move(s));
      }
    }
    // Every phone lasts (a zero-length one is an error in every annotation format).
    for (const Phone& phone : sequence.phones) {
      EXPECT_GT(phone.end_s, phone.start_s) << phone.symbol << " at " << phone.start_s << " s";
    }
    std::string phones;
    for (const Phone& phone : sequence.phones) {
      if (!phone.pause) phones += (phones.empty() ? "" : " ") + phone.symbol;
    }
    std::string pattern;
    for (const auto& s : from_ipa) {
      if (!pattern.empty()) pattern += ' ';
      pattern += s == "*" ? R"(\S+( \S+)*?)"
                          : std::regex_replace(s, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)");
    }
    const bool ok = std::regex_match(phones, std::regex(pattern));
    EXPECT_TRUE(ok) << "phones:   " << phones << "\nfrom IPA: " << pattern
                    << "\nespeak-ng: " << ipa_out[n];
    same_ipa += ok;
  }
  std::printf("%s (voice %s): %zu sentences, %zu with espeak-ng's mnemonics, %zu with its IPA\n",
              language.c_str(), voice.c_str(), sentences.size(), same_mnemonics, same_ipa);
}

INSTANTIATE_TEST_SUITE_P(Voices, EspeakSentences,
                         ::testing::Values(Voice{"fr", "fr"}, Voice{"en", "en"},
                                           Voice{"en", "en-us"}, Voice{"de", "de"}),
                         [](const auto& info) {
                           std::string name = info.param.voice;
                           std::erase(name, '-');
                           return name;
                         });

// The sentences of issue 16 that stopped on espeak-ng's linking glide ';', and a French sentence
// with an English word (espeak-ng switches to its English table for "week-end").
TEST(Phonemize, LinkingGlideAndForeignWords) {
  const Inventory fr = Inventory::Load("fr");
  for (const char* text : {"Bonjour, je m'appelle Marie et j'habite à Paris.",
                           "Il y a des années que je ne l'ai pas vu."}) {
    PhonemizeSummary summary;
    const PhoneSequence seq = Phonemize(text, fr, PhonemizeOptions(), nullptr, &summary);
    EXPECT_NE(std::find(summary.espeak_mnemonics.begin(), summary.espeak_mnemonics.end(), ";"),
              summary.espeak_mnemonics.end())
        << text;
    EXPECT_EQ(seq.SymbolString().find(';'), std::string::npos);
  }
  EXPECT_EQ(IpaString(Phonemize("Bonjour, je m'appelle Marie et j'habite à Paris.", fr,
                                PhonemizeOptions()),
                      fr),
            "bɔ̃ʒuʁʒəmapɛlmaʁieʒabitapaʁi");
  PhonemizeSummary summary;
  const PhoneSequence weekend =
      Phonemize("Le week-end, on fait du vélo.", fr, PhonemizeOptions(), nullptr, &summary);
  EXPECT_EQ(IpaString(weekend, fr), "ləwikɛndɔ̃fɛdyvelo");
}

TEST(Phonemize, EnglishAndGermanText) {
  const Inventory en = Inventory::Load("en");
  PhonemizeOptions options;
  options.language = "en";
  EXPECT_EQ(Phonemize("Hello, I'm John; isn't it?", en, options).SymbolString(),
            "_ HH AH L OW _ AY M JH AA N _ IH Z AH N T IH T _");
  const Inventory de = Inventory::Load("de");
  options.language = "de";
  EXPECT_EQ(Phonemize("Guten Tag, ich heiße Jürgen.", de, options).SymbolString(),
            "_ g u: t @ n t a: k _ I C h aI s @ j y: R g @ n _");
}

}  // namespace
}  // namespace labial
