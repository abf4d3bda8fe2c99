// bench/live: the latency and the CPU of `labial live`.
//
// A French paragraph phonemized by espeak-ng (about 25 s of speech) is streamed as JSON lines:
//   1. in process, through LiveStream (what `labial live` runs, --model as its), one line at a
//      time, each followed by WriteDue: the CPU per frame of the whole stream, against the offline
//      synthesis of the same phones (labial synth --model), and in the stream's first and last
//      quarters (the cost must not grow with the stream); and which line makes each frame due and
//      final;
//   2. to the real `labial live` program through pipes, each phone sent when it ends (the
//      stream's clock sped up --speedup times): the wall time from sending the line that a frame
//      needs last to reading the frame on the program's stdout.
// Goals (issue 17): a frame is written within 10 ms of the arrival of the last phone it needs;
// under 0.1 ms of CPU per frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench/bench_clock.h"
#include "core/phonetics/inventory.h"
#include "core/phonetics/phonemize.h"
#include "synthesis/live_stream.h"
#include "synthesis/model_choice.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "training/reference_set.h"

extern char** environ;

namespace labial {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kText =
    "Le petit prince habitait une planète à peine plus grande que lui. Chaque matin, il "
    "balayait les volcans, puis il arrachait les pousses de baobabs. Un jour, une rose parut, "
    "belle et fière, et le prince apprit à la connaître. Mais la rose mentait parfois, et le "
    "prince, malheureux, prépara son départ. Il partit visiter les planètes voisines, où "
    "vivaient un roi, un vaniteux, un buveur, un businessman et un allumeur de réverbères.";

struct Args {
  std::string refset;
  std::string labial = LABIAL_PROGRAM_PATH;
  double speedup = 4.0;
  int repeat = 5;
  int paragraphs = 1;  // the paragraph this many times over: how the costs grow with the stream
  std::string model = "auto";  // labial live --model
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", s.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (s == "--refset") {
      a.refset = value();
    } else if (s == "--labial") {
      a.labial = value();
    } else if (s == "--speedup") {
      a.speedup = std::stod(value());
    } else if (s == "--repeat") {
      a.repeat = std::stoi(value());
    } else if (s == "--paragraphs") {
      a.paragraphs = std::stoi(value());
    } else if (s == "--model") {
      a.model = value();
    } else {
      std::fprintf(stderr,
                   "usage: live_bench [--refset speaker.h5] [--labial PATH] [--speedup 4] "
                   "[--repeat 5] [--paragraphs 1] [--model paper|dominance|window|auto]\n");
      std::exit(2);
    }
  }
  return a;
}

std::vector<std::string> Lines(const PhoneSequence& phones) {
  std::vector<std::string> lines;
  for (const Phone& p : phones.phones) {
    lines.push_back(fmt::format("{{\"phone\": \"{}\", \"start\": {}, \"end\": {}}}",
                                p.pause ? std::string(kPauseSymbol) : p.symbol, p.start_s,
                                p.end_s));
  }
  lines.push_back("{\"end_of_input\": true}");
  return lines;
}

// Key of an output frame: grid index and final flag.
using FrameKey = std::pair<long, bool>;

FrameKey KeyOf(const nlohmann::json& j, double origin, double rate_hz) {
  return {std::lround((j["time_s"].get<double>() - origin) * rate_hz), j["final"].get<bool>()};
}

struct InProcess {
  double cpu_s = 0.0;              // best of the repeats
  double worst_line_ms = 0;        // CPU of the costliest line (read, synthesis, frames written)
  std::vector<double> line_cpu_s;  // per line, of the best repeat
  std::size_t final_frames = 0, provisional_frames = 0;
  std::map<FrameKey, std::size_t> trigger;  // frame -> the input line after which it was written
};

InProcess RunInProcess(const Synthesizer& synth, const Inventory& inventory, ModelRequest model,
                       const std::vector<std::string>& lines, double origin, int repeat) {
  InProcess r;
  r.cpu_s = 1e300;
  for (int rep = 0; rep < repeat; ++rep) {
    std::vector<std::string> outs(lines.size());
    LiveStream live(synth, inventory, model);
    const bench::Timer timer;
    double worst = 0.0;
    std::vector<double> line_cpu(lines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const double before = bench::CpuSeconds();
      live.ReadLine(lines[i], i + 1);
      live.WriteDue(&outs[i]);
      line_cpu[i] = bench::CpuSeconds() - before;
      worst = std::max(worst, line_cpu[i]);
    }
    const double cpu = timer.Cpu();
    if (cpu < r.cpu_s) {
      r.cpu_s = cpu;
      r.worst_line_ms = 1e3 * worst;
      r.line_cpu_s = line_cpu;
    }
    r.final_frames = live.final_frames();
    r.provisional_frames = live.provisional_frames();
    if (rep > 0) continue;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::size_t begin = 0;
      for (std::size_t nl; (nl = outs[i].find('\n', begin)) != std::string::npos; begin = nl + 1) {
        const auto j = nlohmann::json::parse(outs[i].substr(begin, nl - begin));
        r.trigger[KeyOf(j, origin, synth.options().rate_hz)] = i;
      }
    }
  }
  return r;
}

struct Received {
  Clock::time_point at;
  std::string line;
};

struct Subprocess {
  std::vector<Clock::time_point> sent;  // per input line
  std::vector<Received> received;
  int status = -1;
};

// Runs `labial live`, sending line i at start + arrival[i], reading its stdout as it comes.
Subprocess RunProgram(const Args& args, const std::string& refset,
                      const std::vector<std::string>& lines, const std::vector<double>& arrival) {
  int to_child[2], from_child[2];
  if (pipe(to_child) != 0 || pipe(from_child) != 0) {
    std::perror("pipe");
    std::exit(1);
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, to_child[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, from_child[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, to_child[1]);
  posix_spawn_file_actions_addclose(&actions, from_child[0]);
  std::vector<std::string> argv_s = {args.labial, "--log-level", "warn",    "live",
                                     "--refset",  refset,        "--model", args.model};
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, args.labial.c_str(), &actions, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "cannot run %s\n", args.labial.c_str());
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&actions);
  close(to_child[0]);
  close(from_child[1]);

  Subprocess r;
  r.sent.resize(lines.size());
  // The program loads the reference set before it reads: start the stream's clock after it.
  const Clock::time_point start = Clock::now() + std::chrono::milliseconds(1500);
  std::thread writer([&] {
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(arrival[i])));
      const std::string text = lines[i] + "\n";
      if (write(to_child[1], text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
        std::perror("write");
        std::exit(1);
      }
      r.sent[i] = Clock::now();
    }
    close(to_child[1]);
  });
  std::string pending;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = read(from_child[0], buffer, sizeof(buffer));
    if (got <= 0) break;
    const Clock::time_point at = Clock::now();
    pending.append(buffer, static_cast<std::size_t>(got));
    std::size_t begin = 0;
    for (std::size_t nl; (nl = pending.find('\n', begin)) != std::string::npos; begin = nl + 1) {
      r.received.push_back({at, pending.substr(begin, nl - begin)});
    }
    pending.erase(0, begin);
  }
  writer.join();
  close(from_child[0]);
  waitpid(pid, &r.status, 0);
  return r;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(k, v.size() - 1)];
}

// The CPU of the phone lines [from, to) over the frames of the speech they span, ms.
double LinesCpuPerFrameMs(const InProcess& in, const PhoneSequence& phones, double rate_hz,
                          std::size_t from, std::size_t to) {
  double cpu = 0.0;
  for (std::size_t i = from; i < to; ++i) cpu += in.line_cpu_s[i];
  const double span = phones.phones[to - 1].end_s - phones.phones[from].start_s;
  return 1e3 * cpu / std::max(1.0, span * rate_hz);
}

int Main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  const Inventory inventory = Inventory::Load("fr");
  ReferenceSet refset;
  std::filesystem::path refset_path = args.refset;
  const std::filesystem::path temp =
      std::filesystem::temp_directory_path() / fmt::format("live_bench_{}.h5", getpid());
  if (args.refset.empty()) {
    testing::SyntheticSpeaker speaker(inventory);
    std::mt19937 rng(3);
    refset = speaker.Train(speaker.Corpus(8, 0, &rng));
    WriteReferenceSet(temp, refset);
    refset_path = temp;
  } else {
    refset = ReadReferenceSet(args.refset);
  }
  PhonemizeOptions po;
  po.language = "fr";
  std::string text = kText;
  for (int k = 1; k < args.paragraphs; ++k) text += std::string(" ") + kText;
  const PhoneSequence phones = Phonemize(text, inventory, po);
  const std::vector<std::string> lines = Lines(phones);
  const Synthesizer synth(refset, inventory);
  const double origin = phones.phones.front().start_s;
  const double rate = synth.options().rate_hz;
  ModelRequest model = ModelRequest::kAuto;
  if (!ParseModelRequest(args.model, &model)) {
    std::fprintf(stderr, "--model %s: paper, dominance, window or auto\n", args.model.c_str());
    return 2;
  }
  const ModelPredictor predictor(refset, inventory, synth.options());
  std::printf("models: %s\n", predictor.Resolve(model).Describe().c_str());

  // 1. CPU in process, against the offline synthesis of the same phones (labial synth --model).
  double offline_cpu = 1e300;
  std::size_t frames = 0;
  for (int rep = 0; rep < args.repeat; ++rep) {
    const bench::Timer timer;
    const SynthesisResult paper = synth.Synthesize(phones);
    frames =
        SynthesizeWithModel(predictor, model, synth.options(), phones, paper, nullptr).num_frames();
    offline_cpu = std::min(offline_cpu, timer.Cpu());
  }
  const InProcess in = RunInProcess(synth, inventory, model, lines, origin, args.repeat);
  const double cpu_per_frame_ms = 1e3 * in.cpu_s / static_cast<double>(frames);
  const double offline_per_frame_ms = 1e3 * offline_cpu / static_cast<double>(frames);
  std::printf("stream: %zu phones, %.2f s of speech, %zu frames at %.0f Hz\n", phones.phones.size(),
              phones.phones.back().end_s - origin, frames, rate);
  std::printf("in process (best of %d): %.3f s CPU for %zu final + %zu provisional frames\n",
              args.repeat, in.cpu_s, in.final_frames, in.provisional_frames);
  std::printf("  costliest input line: %.3f ms CPU\n", in.worst_line_ms);
  std::printf("  CPU per frame %.4f ms (per line written %.4f ms); offline synthesis %.4f ms\n",
              cpu_per_frame_ms,
              1e3 * in.cpu_s / static_cast<double>(in.final_frames + in.provisional_frames),
              offline_per_frame_ms);
  // Growth with the stream: the CPU per frame of the stream's first and last quarters.
  const std::size_t q = phones.phones.size() / 4;
  const double first_q = LinesCpuPerFrameMs(in, phones, rate, 0, q);
  const double last_q =
      LinesCpuPerFrameMs(in, phones, rate, phones.phones.size() - q, phones.phones.size());
  std::printf("  CPU per frame, first quarter of the stream %.4f ms, last quarter %.4f ms\n",
              first_q, last_q);

  // 2. Wall latency through the real program.
  std::vector<double> arrival;
  for (const Phone& p : phones.phones) arrival.push_back((p.end_s - origin) / args.speedup);
  arrival.push_back(arrival.back());
  const Subprocess sub = RunProgram(args, refset_path.string(), lines, arrival);
  if (args.refset.empty()) std::filesystem::remove(temp);
  std::vector<double> final_ms, provisional_ms;
  std::size_t unmatched = 0;
  for (const Received& r : sub.received) {
    const auto j = nlohmann::json::parse(r.line);
    const FrameKey key = KeyOf(j, origin, rate);
    const auto it = in.trigger.find(key);
    if (it == in.trigger.end()) {
      ++unmatched;
      continue;
    }
    const double ms =
        std::chrono::duration<double, std::milli>(r.at - sub.sent[it->second]).count();
    (key.second ? final_ms : provisional_ms).push_back(ms);
  }
  std::vector<double> all = final_ms;
  all.insert(all.end(), provisional_ms.begin(), provisional_ms.end());
  std::printf("labial live (%s), phones sent as they end, clock x%.1f: exit status %d\n",
              args.labial.c_str(), args.speedup, sub.status);
  std::printf("  %zu final frames: latency median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              final_ms.size(), Percentile(final_ms, 0.5), Percentile(final_ms, 0.99),
              Percentile(final_ms, 1.0));
  std::printf("  %zu provisional frames: latency median %.3f ms, p99 %.3f ms, max %.3f ms\n",
              provisional_ms.size(), Percentile(provisional_ms, 0.5),
              Percentile(provisional_ms, 0.99), Percentile(provisional_ms, 1.0));
  const bool complete = sub.status == 0 && unmatched == 0 && final_ms.size() == frames;
  if (!complete) {
    std::printf("  INCOMPLETE: %zu frames not expected, %zu final of %zu\n", unmatched,
                final_ms.size(), frames);
  }
  const double worst = Percentile(all, 1.0);
  const auto late = std::count_if(all.begin(), all.end(), [](double ms) { return ms > 10.0; });
  std::printf("  %ld of %zu frames later than 10 ms\n", static_cast<long>(late), all.size());
  std::printf(
      "RESULT|live: wall from a phone's arrival to its frames, max (ms)|%.3f|median %.3f|"
      "-|<= 10 ms|%s\n",
      worst, Percentile(all, 0.5), complete && worst <= 10.0 ? "met" : "MISSED");
  // The wall latency's load-independent part: the CPU of the costliest line, from its reading to
  // its frames formatted (what a line costs when the program has a core to itself).
  std::printf(
      "RESULT|live: CPU of the costliest phone line, read to frames (ms)|%.3f|-|-|<= 10 "
      "ms|%s\n",
      in.worst_line_ms, in.worst_line_ms <= 10.0 ? "met" : "MISSED");
  std::printf("RESULT|live: CPU per frame (ms)|%.4f|offline synth %.4f|%.2f|< 0.1 ms|%s\n",
              cpu_per_frame_ms, offline_per_frame_ms, cpu_per_frame_ms / offline_per_frame_ms,
              cpu_per_frame_ms < 0.1 ? "met" : "MISSED");
  std::printf(
      "RESULT|live: CPU per frame, last quarter / first quarter|%.2f|%.4f / %.4f ms|-|"
      "bounded|-\n",
      last_q / first_q, last_q, first_q);
  return complete ? 0 : 1;
}

}  // namespace
}  // namespace labial

int main(int argc, char** argv) { return labial::Main(argc, argv); }
