// labial synth --refset speaker.h5 (--in FILE | --text "..." [--lang fr]) --out traj.csv|traj.h5
//   [--rate 120] [--plot traj.png] [--provenance prov.csv]: lip and jaw trajectories of a timed
//   phoneme sequence from a speaker's reference set (synthesis/synthesizer.h).
// (labial evaluate is in evaluate_command.cc.)
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/command.h"
#include "cli/lab_units_option.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/phonetics/inventory.h"
#include "core/phonetics/phonemize.h"
#include "synthesis/synthesizer.h"
#include "synthesis/trajectory_io.h"
#include "training/reference_set.h"
#ifdef LABIAL_HAVE_PLOT
#include "plot/plot.h"
#endif

namespace labial::cli {
namespace {

struct SynthesisFlags {
  double rate_hz = SynthesisOptions().rate_hz;
  double speech_rate = 1.0;
  double hyperarticulation = 1.0;
  bool no_adaptation = false;
  std::string method = "exact";
};

void AddSynthesisFlags(CLI::App* sub, SynthesisFlags* f) {
  sub->add_option("--rate", f->rate_hz, "Output sampling rate, Hz")->capture_default_str();
  sub->add_option("--speech-rate", f->speech_rate,
                  "Speech rate factor (2: twice as fast, every duration halved)")
      ->capture_default_str();
  sub->add_option("--hyper", f->hyperarticulation,
                  "Hyperarticulation factor: excursions from the neutral scaled (1: as trained)")
      ->capture_default_str();
  sub->add_flag("--no-adaptation", f->no_adaptation, "Skip the amplitude adaptation (Eq. 2)");
  sub->add_option("--adaptation-method", f->method,
                  "Eq. 2 minimiser: exact (chain DP), bobyqa, newuoa, praxis (NLopt Powell-type)")
      ->check(CLI::IsMember({"exact", "bobyqa", "newuoa", "praxis"}))
      ->capture_default_str();
}

SynthesisOptions ToOptions(const SynthesisFlags& f) {
  SynthesisOptions options;
  options.rate_hz = f.rate_hz;
  options.speech_rate = f.speech_rate;
  options.hyperarticulation = f.hyperarticulation;
  options.amplitude_adaptation = !f.no_adaptation;
  if (f.method == "bobyqa") options.adaptation.algorithm = AmplitudeAlgorithm::kBobyqa;
  if (f.method == "newuoa") options.adaptation.algorithm = AmplitudeAlgorithm::kNewuoa;
  if (f.method == "praxis") options.adaptation.algorithm = AmplitudeAlgorithm::kPraxis;
  if (!options.Check()) {
    throw UsageError("synthesis options out of range (--rate, --speech-rate, --hyper must be > 0)");
  }
  return options;
}

struct SynthFlags {
  std::string refset, in, text, lang, tier, map, out, plot, provenance;
  SynthesisFlags synthesis;
  std::string lab_units = "auto";  // --lab-units, for --in FILE.lab
};

void SetupSynth(CLI::App& app) {
  auto f = std::make_shared<SynthFlags>();
  CLI::App* sub = app.add_subcommand(
      "synth", "Synthesise lip and jaw trajectories (LA, PR, ST, JA) of a timed phoneme sequence");
  sub->add_option("--refset", f->refset, "The speaker's reference set (HDF5, `labial train`)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* in =
      sub->add_option("--in", f->in, "Timed phonemes: an annotation (.TextGrid, .lab, .pho, .json)")
          ->check(CLI::ExistingFile);
  auto* text = sub->add_option("--text", f->text, "Text to phonemize (espeak-ng)");
  in->excludes(text);
  sub->add_option("--lang", f->lang, "Language of the phonemes (default: the reference set's)");
  sub->add_option("--tier", f->tier, "Annotation tier (default: the first interval tier)");
  sub->add_option("--map", f->map, "User symbol map overriding the built-in ones")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", f->out, "Trajectories to write: .csv (time_s,LA,PR,ST,JA) or .h5")
      ->required();
  sub->add_option("--plot", f->plot, "Also plot the trajectories with the phones (PNG)");
  sub->add_option("--provenance", f->provenance,
                  "Write each transition's source (recorded, completed, fallback) to this CSV");
  AddSynthesisFlags(sub, &f->synthesis);
  AddLabUnitsOption(sub, &f->lab_units)->needs(in);
  DeferOn(sub, [f] {
    if (f->in.empty() == f->text.empty()) throw UsageError("give one of --in FILE or --text TEXT");
    const SynthesisOptions options = ToOptions(f->synthesis);
    const ReferenceSet refset = ReadReferenceSet(f->refset);
    std::string lang = f->lang;
    if (lang.empty()) lang = refset.metadata.language.empty() ? "fr" : refset.metadata.language;
    const Inventory inventory = Inventory::Load(lang);
    PhoneSequence phones;
    if (!f->in.empty()) {
      phones =
          ReadPhonesFile(f->in, inventory, f->tier, f->map, ReadOptionsFromFlags(f->lab_units));
    } else {
      PhonemizeOptions po;
      po.language = lang;
      phones = Phonemize(f->text, inventory, po);
    }
    const Synthesizer synthesizer(refset, inventory, options);
    const SynthesisResult result = synthesizer.Synthesize(phones);
    WriteTrajectory(f->out, result.tracks,
                    f->in.empty() ? "text" : std::filesystem::path(f->in).stem().string());
    if (!f->provenance.empty()) WriteFileAtomically(f->provenance, ProvenanceCsv(result));
    if (!f->plot.empty()) {
#ifdef LABIAL_HAVE_PLOT
      std::vector<plot::PhoneMark> marks;
      const double origin = phones.phones.front().start_s;
      for (const Phone& p : phones.phones) {
        marks.push_back({origin + (p.start_s - origin) / options.speech_rate,
                         origin + (p.end_s - origin) / options.speech_rate,
                         p.pause ? std::string() : p.symbol});
      }
      plot::NamedTrack track{"synthesised", result.tracks.rate_hz, result.tracks.start_s,
                             result.tracks.values, false};
      plot::WritePng(f->plot, plot::ParamFigure(f->out, {track}, marks), 1400, 1000);
#else
      throw UsageError("--plot: this build of labial has no plotting library");
#endif
    }
    std::printf("%s\n", result.BriefReport().c_str());
    std::printf("wrote %s (%zu phones, %.3f s)\n", f->out.c_str(), phones.phones.size(),
                result.tracks.duration_s());
    if (!result.fallbacks.empty()) {
      std::printf("%zu transitions from phoneme statistics (no reference to complete from):\n",
                  result.fallbacks.size());
      for (const std::string& line : result.fallbacks) std::printf("  %s\n", line.c_str());
    }
  });
}

}  // namespace

LABIAL_REGISTER_COMMAND(80, SetupSynth);

}  // namespace labial::cli
