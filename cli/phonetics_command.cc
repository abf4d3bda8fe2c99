// labial phonemize, labial annotation check, labial annotation convert.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli/command.h"
#include "cli/lab_units_option.h"
#include "core/annotation/annotation.h"
#include "core/error.h"
#include "core/phonetics/inventory.h"
#include "core/phonetics/phonemize.h"
#include "core/phonetics/symbol_map.h"

namespace labial::cli {
namespace {

struct PhonemizeFlags {
  std::string language = "fr";
  std::string text;
  std::string lexicon;
  std::string out;
  std::string voice;
  int rate_wpm = PhonemizeOptions().rate_wpm;
  bool no_pauses = false;
};

struct CheckFlags {
  std::string file;
  std::string language = "fr";
  std::string tier;
  std::string map;
  std::string lab_units = "auto";
};

struct ConvertFlags {
  std::string in;
  std::string out;
  std::string tier;
  bool utf16 = false;
  std::string lab_units = "auto";
};

// The language's built-in maps, with a user map over them.
SymbolMap MapsFor(const Inventory& inventory, const std::string& user_map) {
  SymbolMap map = SymbolMap::AllBuiltin(inventory.language());
  if (!user_map.empty()) {
    const SymbolMap user = SymbolMap::LoadFile(user_map);
    inventory.CheckMap(user, user_map);
    map.MergeOverriding(user);
  }
  return map;
}

void RunPhonemize(const PhonemizeFlags& flags) {
  PhonemizeOptions options;
  options.language = flags.language;
  options.voice = flags.voice;
  options.rate_wpm = flags.rate_wpm;
  options.keep_pauses = !flags.no_pauses;
  if (!options.Check()) throw UsageError("--rate must be 80..450 words per minute");
  const Inventory inventory = Inventory::Load(options.language);
  std::unique_ptr<PronunciationLexicon> lexicon;
  if (!flags.lexicon.empty()) {
    lexicon = std::make_unique<PronunciationLexicon>(PronunciationLexicon::LoadFile(
        flags.lexicon, inventory, SymbolMap::AllBuiltin(inventory.language())));
  }
  PhonemizeSummary summary;
  const PhoneSequence sequence = Phonemize(flags.text, inventory, options, lexicon.get(), &summary);
  if (flags.out.empty()) {
    for (const Phone& phone : sequence.phones) {
      std::printf("%.6f\t%.6f\t%s\n", phone.start_s, phone.end_s, phone.symbol.c_str());
    }
    return;
  }
  Annotation annotation;
  annotation.xmin = 0.0;
  annotation.xmax = sequence.phones.empty() ? 0.0 : sequence.phones.back().end_s;
  annotation.tiers.push_back(sequence.ToTier("phones"));
  WriteAnnotation(annotation, flags.out);
  std::printf("%s: %zu phonemes, %zu words (%zu from the lexicon), %.3f s\n", flags.out.c_str(),
              summary.num_phonemes, summary.num_words, summary.num_lexicon_words,
              summary.duration_s);
}

void RunCheck(const CheckFlags& flags) {
  const Inventory inventory = Inventory::Load(flags.language);
  const SymbolMap map = MapsFor(inventory, flags.map);
  const Tier tier = ReadPhoneTier(flags.file, flags.tier, ReadOptionsFromFlags(flags.lab_units));
  MapReport report;
  MapTier(tier, inventory, map, &report);
  std::printf("%s: tier \"%s\": %zu intervals, %zu phonemes, %zu pauses, %zu unmapped symbols\n",
              flags.file.c_str(), tier.name.c_str(), report.num_intervals, report.num_phonemes,
              report.num_pauses, report.unmapped.size());
  if (report.ok()) return;
  std::string first_symbol;
  std::size_t first_line = 0;
  for (const auto& [symbol, count] : report.unmapped) {
    const std::size_t line = report.unmapped_first_line.at(symbol);
    std::printf("unmapped\t%s\t%zu\t(first on line %zu)\n", symbol.c_str(), count, line);
    if (first_symbol.empty() || (line > 0 && line < first_line)) {
      first_symbol = symbol;
      first_line = line;
    }
  }
  std::fflush(stdout);
  const std::size_t others = report.unmapped.size() - 1;
  throw DataError(flags.file, first_line > 0 ? LinePlace(first_line) : "",
                  fmt::format("unknown symbol '{}' in tier \"{}\": expected a phoneme of the '{}' "
                              "inventory or a label of its symbol maps (map it with --map FILE){}",
                              first_symbol, tier.name, inventory.language(),
                              others > 0 ? fmt::format("; {} more unmapped symbols", others) : ""));
}

void RunConvert(const ConvertFlags& flags) {
  const AnnotationReadOptions read = ReadOptionsFromFlags(flags.lab_units);
  Annotation annotation = ReadAnnotation(flags.in, read);
  if (!flags.tier.empty()) {
    const Tier tier = ReadPhoneTier(flags.in, flags.tier, read);
    annotation.tiers = {tier};
  }
  FormatFromPath(flags.out);  // reject an unknown output extension before any work
  WriteAnnotation(annotation, flags.out,
                  flags.utf16 ? TextEncoding::kUtf16BigEndian : TextEncoding::kUtf8);
  std::size_t intervals = 0;
  for (const Tier& tier : annotation.tiers) intervals += tier.intervals.size();
  std::printf("%s -> %s: %zu tiers, %zu intervals\n", flags.in.c_str(), flags.out.c_str(),
              annotation.tiers.size(), intervals);
}

void SetupPhonetics(CLI::App& app) {
  {
    auto flags = std::make_shared<PhonemizeFlags>();
    CLI::App* sub = app.add_subcommand(
        "phonemize", "Text to timed phonemes through espeak-ng (+ a pronunciation lexicon)");
    sub->add_option("--lang", flags->language, "Language of the text and inventory (fr, en, de)")
        ->capture_default_str();
    sub->add_option("--text", flags->text, "The text (UTF-8)")->required();
    sub->add_option("--lexicon", flags->lexicon,
                    "Pronunciation lexicon overriding espeak-ng: 'WORD PHONEME...' per line")
        ->check(CLI::ExistingFile);
    sub->add_option("--out", flags->out,
                    "Output annotation (.TextGrid, .lab, .pho, .json); stdout when absent");
    sub->add_option("--voice", flags->voice, "espeak-ng voice (default: the language)");
    sub->add_option("--rate", flags->rate_wpm, "Speaking rate, words per minute (80..450)")
        ->capture_default_str();
    sub->add_flag("--no-pauses", flags->no_pauses, "Drop pauses from the output");
    DeferOn(sub, [flags] { RunPhonemize(*flags); });
  }
  CLI::App* annotation = app.add_subcommand("annotation", "Check and convert phone annotations");
  annotation->require_subcommand(1);
  {
    auto flags = std::make_shared<CheckFlags>();
    CLI::App* sub = annotation->add_subcommand(
        "check", "Validate an annotation and map its phone tier onto the inventory");
    sub->add_option("FILE", flags->file, "Annotation (.TextGrid, .lab, .pho, .json)")->required();
    sub->add_option("--lang", flags->language, "Inventory language (fr, en, de)")
        ->capture_default_str();
    sub->add_option("--tier", flags->tier, "Tier name (default: the first interval tier)");
    sub->add_option("--map", flags->map,
                    "User symbol map (LABEL TARGET per line) over the built-in maps")
        ->check(CLI::ExistingFile);
    AddLabUnitsOption(sub, &flags->lab_units);
    DeferOn(sub, [flags] { RunCheck(*flags); });
  }
  {
    auto flags = std::make_shared<ConvertFlags>();
    CLI::App* sub = annotation->add_subcommand(
        "convert", "Convert between .TextGrid, .lab, .pho and .json (by extension)");
    sub->add_option("IN", flags->in, "Input annotation")->required();
    sub->add_option("--out", flags->out, "Annotation to write (format by extension)")->required();
    sub->add_option("--tier", flags->tier, "Keep only this tier");
    sub->add_flag("--utf16", flags->utf16, "Write TextGrids as UTF-16 BE with a BOM (else UTF-8)");
    AddLabUnitsOption(sub, &flags->lab_units);
    DeferOn(sub, [flags] { RunConvert(*flags); });
  }
}

}  // namespace

LABIAL_REGISTER_COMMAND(10, SetupPhonetics);

}  // namespace labial::cli
