// labial synth --refset speaker.h5 (--in FILE | --text "..." [--lang fr]) --out traj.csv|traj.h5
//   [--rate 120] [--plot traj.png] [--provenance prov.csv]: lip and jaw trajectories of a timed
//   phoneme sequence from a speaker's reference set (synthesis/synthesizer.h); with
//   --format arkit|fap|rhubarb|gltf [--face-map M.yaml] [--manifest MANIFEST] the export for a
//   talking-head tool instead (faces/export.h).
// (labial evaluate is in evaluate_command.cc.)
#include <array>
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
#include "core/io/manifest.h"
#include "core/phonetics/inventory.h"
#include "core/phonetics/phonemize.h"
#include "core/phonetics/speech_audio.h"
#include "faces/export.h"
#include "pipeline/lip_animation.h"
#include "plot/plot.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "synthesis/trajectory_io.h"
#include "training/reference_set.h"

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

// ---- Face exports (faces/): --format arkit|fap|rhubarb|gltf, --face-map, --manifest ----------

struct FaceExportFlags {
  std::string format;    // empty: the trajectories themselves (.csv or .h5)
  std::string map;       // a user mapping merged on the built-in data/faces/<format>.yaml
  std::string manifest;  // the corpus manifest whose markers.template gives the FAP units
};

void AddFaceExportFlags(CLI::App* sub, FaceExportFlags* f) {
  sub->add_option("--format", f->format,
                  "Write --out for a talking-head tool instead of the trajectories: arkit (Live "
                  "Link Face CSV), fap (MPEG-4 FAP 2.1), rhubarb (.json or .tsv mouth cues), gltf "
                  "(.glb mesh with morph targets)")
      ->check(CLI::IsMember({"arkit", "fap", "rhubarb", "gltf"}));
  sub->add_option("--face-map", f->map,
                  "Mapping overriding entries of the format's data/faces/<format>.yaml")
      ->check(CLI::ExistingFile);
  sub->add_option("--manifest", f->manifest,
                  "Corpus manifest whose markers.template gives the speaker's FAP units (fap)")
      ->check(CLI::ExistingFile);
}

// Checks --out against --format before any work.
void CheckFaceExportFlags(const FaceExportFlags& f, const std::string& out) {
  if (f.format.empty()) {
    if (!f.map.empty() || !f.manifest.empty()) {
      throw UsageError("--face-map and --manifest go with --format");
    }
    return;
  }
  faces::FaceFormat format;
  faces::ParseFaceFormat(f.format, &format);
  faces::CheckFaceExportPath(out, format);
}

// Writes --out in --format when it is given (returns false otherwise: the caller writes the
// trajectories). `phones` are on the trajectories' clock; `sound_file` is the speech written with
// them (--audio; empty: none), which Rhubarb's JSON names in metadata.soundFile.
bool WriteFaceExportIfAsked(const FaceExportFlags& f, const std::string& out,
                            const ParamTracks& tracks, const PhoneSequence& phones,
                            const ReferenceSet& refset, const Inventory& inventory,
                            const std::string& name, const std::string& sound_file) {
  if (f.format.empty()) return false;
  faces::FaceExportOptions options;
  faces::ParseFaceFormat(f.format, &options.format);
  options.map_file = f.map;
  options.name = name;
  options.sound_file = sound_file;
  if (!f.manifest.empty()) {
    ManifestLoadOptions load;
    load.check_files = load.check_sha256 = load.check_annotations = false;
    const Manifest manifest = LoadManifest(f.manifest, load);
    options.template_markers = manifest.markers.template_markers;
    options.template_source = f.manifest;
    if (options.template_markers.empty()) {
      throw DataError(f.manifest, "markers", "no markers.template to take the FAP units from");
    }
  }
  const faces::FaceExportSummary summary =
      faces::WriteFaceExport(out, tracks, phones, refset, inventory, options);
  std::printf("%s\n", summary.BriefReport().c_str());
  return true;
}

// The phones on the output clock (speech rate applied from the first phone's start).
PhoneSequence OnOutputClock(PhoneSequence phones, double speech_rate) {
  if (phones.phones.empty()) return phones;
  const double origin = phones.phones.front().start_s;
  for (Phone& p : phones.phones) {
    p.start_s = origin + (p.start_s - origin) / speech_rate;
    p.end_s = origin + (p.end_s - origin) / speech_rate;
  }
  return phones;
}

// ---- end of face exports ---------------------------------------------------------------------

// Speech with the lips (--audio, --video): espeak-ng speaks the text, its own phoneme events time
// the phones, the WAV and the lip animation's sound track are that same audio.
struct SpeechFlags {
  std::string audio, video;
};

void AddSpeechFlags(CLI::App* sub, SpeechFlags* f) {
  sub->add_option("--audio", f->audio,
                  "With --text: write espeak-ng's speech of the text as WAV, in sync with the "
                  "trajectories (the phone times are espeak-ng's for this audio)")
      ->needs(sub->get_option("--text"));
  sub->add_option("--video", f->video,
                  "Write a lip animation of the trajectories (.webm or .mkv; with --text it "
                  "carries the speech)")
      ->check(
          [](const std::string& v) {
            const std::string ext = std::filesystem::path(v).extension().string();
            return ext == ".webm" || ext == ".mkv" ? std::string()
                                                   : "expected a .webm or .mkv file: " + v;
          },
          "FILE.webm|FILE.mkv");
}

// The phones of --text: espeak-ng's, with its audio in *audio when a sound is wanted.
PhoneSequence PhonesOfText(const std::string& text, const Inventory& inventory,
                           const std::string& lang, const SpeechFlags& f,
                           const SynthesisOptions& options, SpeechAudio* audio) {
  PhonemizeOptions po;
  po.language = lang;
  if (f.audio.empty() && f.video.empty()) return Phonemize(text, inventory, po);
  if (options.speech_rate != 1.0) {
    throw UsageError("--audio/--video with --text: espeak-ng sets the pace; drop --speech-rate");
  }
  SpokenText spoken = Speak(text, inventory, po);
  *audio = std::move(spoken.audio);
  return std::move(spoken.phones);
}

void WriteSpeechOutputs(const SpeechFlags& f, const PhoneSequence& phones,
                        const SynthesisResult& result, const SynthesisOptions& options,
                        const SpeechAudio& audio) {
  if (!f.audio.empty()) {
    WriteWav(f.audio, audio);
    std::printf("wrote %s (%.3f s at %d Hz)\n", f.audio.c_str(), audio.duration_s(),
                audio.sample_rate);
  }
  if (f.video.empty()) return;
  std::vector<pipeline::TimedLabel> labels;
  const double origin = phones.phones.front().start_s;
  for (const Phone& p : phones.phones) {
    labels.push_back({origin + (p.start_s - origin) / options.speech_rate,
                      origin + (p.end_s - origin) / options.speech_rate,
                      p.pause ? std::string() : p.symbol});
  }
  pipeline::WriteLipAnimation(f.video, {{"synthesised", result.tracks}}, labels, {},
                              audio.samples.empty() ? nullptr : &audio);
  std::printf("wrote %s%s\n", f.video.c_str(), audio.samples.empty() ? "" : " (with the speech)");
}
// --- --model (h15w): which of the reference set's models synthesises. -----------------------

struct ModelFlags {
  std::string model = "auto";
};

void AddModelFlags(CLI::App* sub, ModelFlags* f) {
  sub->add_option("--model", f->model,
                  "Synthesis model: paper (reference sigmoids, Robert et al. 2007), dominance "
                  "(Cohen & Massaro with resistance), window (sliding-window regression), or auto "
                  "(per parameter the weighted sum of the models whose weights gave the least "
                  "cross-validated error in training; the paper's for sets without that choice). "
                  "--hyper, --no-adaptation and --adaptation-method apply to the paper's model "
                  "only")
      ->check(CLI::IsMember({"paper", "dominance", "window", "auto"}))
      ->capture_default_str();
}

// --- end of --model ------------------------------------------------------------------------

struct SynthFlags {
  std::string refset, in, text, lang, tier, map, out, plot, provenance;
  SynthesisFlags synthesis;
  FaceExportFlags face_export;
  ModelFlags model;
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
  sub->add_option("--out", f->out,
                  "Trajectories to write: .csv (time_s,LA,PR,ST,JA) or .h5; with --format, the "
                  "export")
      ->required();
  sub->add_option("--plot", f->plot, "Also plot the trajectories with the phones (PNG)");
  sub->add_option(
      "--provenance", f->provenance,
      "Write each transition's source (recorded, completed, fallback) and each bilabial's lip "
      "contact to this CSV");
  AddSynthesisFlags(sub, &f->synthesis);
  AddFaceExportFlags(sub, &f->face_export);
  auto speech = std::make_shared<SpeechFlags>();
  AddSpeechFlags(sub, speech.get());
  AddModelFlags(sub, &f->model);
  AddLabUnitsOption(sub, &f->lab_units)->needs(in);
  DeferOn(sub, [f, speech] {
    if (f->in.empty() == f->text.empty()) throw UsageError("give one of --in FILE or --text TEXT");
    CheckFaceExportFlags(f->face_export, f->out);
    const SynthesisOptions options = ToOptions(f->synthesis);
    const ReferenceSet refset = ReadReferenceSet(f->refset);
    std::string lang = f->lang;
    if (lang.empty()) lang = refset.metadata.language.empty() ? "fr" : refset.metadata.language;
    const Inventory inventory = Inventory::Load(lang);
    PhoneSequence phones;
    SpeechAudio audio;  // espeak-ng's speech, with --text and --audio or --video
    if (!f->in.empty()) {
      phones =
          ReadPhonesFile(f->in, inventory, f->tier, f->map, ReadOptionsFromFlags(f->lab_units));
    } else {
      phones = PhonesOfText(f->text, inventory, lang, *speech, options, &audio);
    }
    const Synthesizer synthesizer(refset, inventory, options);
    SynthesisResult result = synthesizer.Synthesize(phones);
    std::string models;
    ModelRequest request = ModelRequest::kAuto;
    if (!ParseModelRequest(f->model.model, &request)) {
      throw UsageError("--model " + f->model.model + ": paper, dominance, window or auto");
    }
    const ModelPredictor predictor(refset, inventory, options);
    result.tracks = SynthesizeWithModel(predictor, request, options, phones, result, &models);
    const std::string name = f->in.empty() ? "text" : std::filesystem::path(f->in).stem().string();
    // Rhubarb writes the absolute path of the recording it analysed.
    const std::string sound_file =
        speech->audio.empty() ? std::string() : std::filesystem::absolute(speech->audio).string();
    if (!WriteFaceExportIfAsked(f->face_export, f->out, result.tracks,
                                OnOutputClock(phones, options.speech_rate), refset, inventory, name,
                                sound_file)) {
      WriteTrajectory(f->out, result.tracks, name);
    }
    if (!f->provenance.empty()) WriteFileAtomically(f->provenance, ProvenanceCsv(result));
    WriteSpeechOutputs(*speech, phones, result, options, audio);
    if (!f->plot.empty()) {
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
    }
    std::printf("%s\nmodels: %s\n", result.BriefReport().c_str(), models.c_str());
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
