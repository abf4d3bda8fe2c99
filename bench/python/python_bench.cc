// A Python loop synthesising 1,000 sentences through the `labial` module (synthesis_loop.py)
// against the same loop in C++ (this program with --loop): the same reference set and sentences
// read from the same files, each loop in a fresh process of its own and timed in CPU seconds, the
// two alternating for several rounds (the machine is shared: medians). Each side runs the loop
// twice: the second pass is the goal's figure; the first ("cold") includes what a fresh process
// pays once. Prints both, their ratio and the goal: Python at most 1.2x C++.
//
//   python_bench [--sentences N] [--rounds R]
//   python_bench --loop REFSET SENTENCES      (the C++ side alone, as the Python script)
//
// The speaker is the synthetic one of the synthesis tests (synthesis/testing), trained on 40
// sentences; the sentences are seeded random CV syllable strings between pauses, 0.5 to 3 s.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bench/bench_clock.h"
#include "core/atomic_file.h"
#include "core/phonetics/inventory.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "training/reference_set.h"

namespace {

using namespace labial;

std::vector<PhoneSequence> MakeSentences(const testing::SyntheticSpeaker& speaker,
                                         const Inventory& inventory, int count) {
  std::vector<std::string> vowels, consonants;
  for (const Phoneme& p : inventory.phonemes()) {
    (p.is_vowel() ? vowels : consonants).push_back(p.symbol);
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> v(0, vowels.size() - 1), c(0, consonants.size() - 1);
  std::uniform_int_distribution<int> syllables(3, 14);
  std::vector<PhoneSequence> out;
  for (int i = 0; i < count; ++i) {
    std::vector<std::string> symbols = {"_"};
    for (int s = syllables(rng); s > 0; --s) {
      symbols.push_back(consonants[c(rng)]);
      symbols.push_back(vowels[v(rng)]);
    }
    symbols.push_back("_");
    out.push_back(speaker.Phones(symbols));
  }
  return out;
}

std::string SentencesText(const std::vector<PhoneSequence>& sentences) {
  std::string out;
  for (const PhoneSequence& s : sentences) {
    for (const Phone& p : s.phones)
      out += fmt::format("{:.17g} {:.17g} {}\n", p.start_s, p.end_s, p.symbol);
    out += "\n";
  }
  return out;
}

struct LoopResult {
  double cpu_s = 0.0;
  double cold_cpu_s = 0.0;  // the first pass
  std::size_t frames = 0;
  double checksum = 0.0;
};

// The C++ loop: what a C++ caller holding the sentences does.
LoopResult OnePass(const Synthesizer& synthesizer, const std::vector<PhoneSequence>& sentences) {
  LoopResult r;
  const double cpu0 = bench::CpuSeconds();
  for (const PhoneSequence& phones : sentences) {
    const SynthesisResult result = synthesizer.Synthesize(phones);
    r.frames += result.tracks.num_frames();
    r.checksum += result.tracks.values.col(0).sum();
  }
  r.cpu_s = bench::CpuSeconds() - cpu0;
  return r;
}

LoopResult CppLoop(const Synthesizer& synthesizer, const std::vector<PhoneSequence>& sentences) {
  const double cold = OnePass(synthesizer, sentences).cpu_s;
  LoopResult r = OnePass(synthesizer, sentences);
  r.cold_cpu_s = cold;
  return r;
}

// The sentences file back (SentencesText's format).
std::vector<PhoneSequence> ReadSentences(const std::filesystem::path& path) {
  std::vector<PhoneSequence> out(1);
  FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) throw std::runtime_error("cannot read " + path.string());
  char line[256];
  while (std::fgets(line, sizeof line, f) != nullptr) {
    Phone p;
    char symbol[64];
    if (std::sscanf(line, "%lf %lf %63s", &p.start_s, &p.end_s, symbol) != 3) {
      if (!out.back().phones.empty()) out.emplace_back();
      continue;
    }
    p.symbol = symbol;
    p.pause = p.symbol == "_";
    out.back().language = "fr";
    out.back().phones.push_back(p);
  }
  std::fclose(f);
  if (out.back().phones.empty()) out.pop_back();
  return out;
}

// The C++ side in a process of its own, as the Python side: the files read, two passes.
int RunCppLoop(const std::filesystem::path& refset_path, const std::filesystem::path& sentences) {
  const ReferenceSet refset = ReadReferenceSet(refset_path);
  const Inventory inventory = Inventory::Load("fr");
  const Synthesizer synthesizer(refset, inventory);
  const LoopResult r = CppLoop(synthesizer, ReadSentences(sentences));
  std::printf("cpu_s %.6f frames %zu checksum %.17g cold_cpu_s %.6f\n", r.cpu_s, r.frames,
              r.checksum, r.cold_cpu_s);
  return 0;
}

LoopResult ChildLoop(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot run " + command);
  char line[512] = {};
  LoopResult r;
  bool parsed = false;
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    parsed |= std::sscanf(line, "cpu_s %lf frames %zu checksum %lf cold_cpu_s %lf", &r.cpu_s,
                          &r.frames, &r.checksum, &r.cold_cpu_s) == 4;
  }
  if (pclose(pipe) != 0 || !parsed) throw std::runtime_error("the loop failed: " + command);
  return r;
}

LoopResult PythonLoop(const std::filesystem::path& refset, const std::filesystem::path& sentences) {
  return ChildLoop(fmt::format("PYTHONPATH='{}' '{}' '{}' '{}' '{}'", LABIAL_PYTHON_MODULE_DIR,
                               LABIAL_PYTHON_EXECUTABLE, LABIAL_PYTHON_LOOP, refset.string(),
                               sentences.string()));
}

LoopResult CppChildLoop(const char* self, const std::filesystem::path& refset,
                        const std::filesystem::path& sentences) {
  return ChildLoop(fmt::format("'{}' --loop '{}' '{}'", self, refset.string(), sentences.string()));
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--loop") == 0) {
    try {
      return RunCppLoop(argv[2], argv[3]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "python_bench --loop: %s\n", e.what());
      return 1;
    }
  }
  int count = 1000, rounds = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--sentences") == 0) count = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--rounds") == 0) rounds = std::atoi(argv[i + 1]);
  }
  try {
    const Inventory inventory = Inventory::Load("fr");
    const testing::SyntheticSpeaker speaker(inventory);
    std::mt19937 rng(7);
    const ReferenceSet refset = speaker.Train(speaker.Corpus(40, 0, &rng));
    const std::vector<PhoneSequence> sentences = MakeSentences(speaker, inventory, count);
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / fmt::format("labial_python_bench_{}", getpid());
    std::filesystem::create_directories(dir);
    WriteReferenceSet(dir / "speaker.h5", refset);
    WriteFileAtomically(dir / "sentences.txt", SentencesText(sentences));

    double speech_s = 0.0;
    for (const PhoneSequence& s : sentences) speech_s += s.phones.back().end_s;
    std::printf("python_bench: %d sentences (%.1f s of speech), synthetic speaker, %d rounds\n",
                count, speech_s, rounds);
    std::printf("%-6s %12s %12s %8s   %s\n", "round", "C++ CPU s", "Python CPU s", "ratio",
                "first passes: C++, Python");
    std::vector<double> cpp, py, cpp_cold, py_cold;
    for (int round = 0; round < rounds; ++round) {
      // Alternate which side goes first.
      LoopResult a, b;
      if (round % 2 == 0) {
        a = CppChildLoop(argv[0], dir / "speaker.h5", dir / "sentences.txt");
        b = PythonLoop(dir / "speaker.h5", dir / "sentences.txt");
      } else {
        b = PythonLoop(dir / "speaker.h5", dir / "sentences.txt");
        a = CppChildLoop(argv[0], dir / "speaker.h5", dir / "sentences.txt");
      }
      if (a.frames != b.frames || std::abs(a.checksum - b.checksum) > 1e-9 * std::abs(a.checksum)) {
        std::fprintf(stderr,
                     "python_bench: the loops disagree (%zu/%zu frames, checksum %.17g/%.17g)\n",
                     a.frames, b.frames, a.checksum, b.checksum);
        return 1;
      }
      cpp.push_back(a.cpu_s);
      py.push_back(b.cpu_s);
      cpp_cold.push_back(a.cold_cpu_s);
      py_cold.push_back(b.cold_cpu_s);
      std::printf("%-6d %12.4f %12.4f %8.3f   %.4f, %.4f\n", round + 1, a.cpu_s, b.cpu_s,
                  b.cpu_s / a.cpu_s, a.cold_cpu_s, b.cold_cpu_s);
    }
    std::filesystem::remove_all(dir);
    const double c = Median(cpp), p = Median(py), ratio = p / c;
    const bool met = ratio <= 1.2;
    std::printf("first passes (median): C++ %.4f s, Python %.4f s, ratio %.3f\n", Median(cpp_cold),
                Median(py_cold), Median(py_cold) / Median(cpp_cold));
    std::printf(
        "median: C++ %.4f s, Python %.4f s (%.1f us per sentence against %.1f), ratio %.3f: goal "
        "<= 1.2 %s\n",
        c, p, 1e6 * p / count, 1e6 * c / count, ratio, met ? "met" : "MISSED");
    std::printf(
        "RESULT|Python loop synthesising %d sentences, against C++ (CPU)|%.3f s|C++ %.3f "
        "s|%.3fx|<= 1.2x|%s\n",
        count, p, c, ratio, met ? "met" : "MISSED");
    return met ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "python_bench: %s\n", e.what());
    return 1;
  }
}
