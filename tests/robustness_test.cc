// Robustness of the main job (`labial run`) on a corpus recorded as tracks (the simulator's tiny
// preset without images), broken on purpose: each test shows a clear error naming the file and
// the problem, a non-zero exit where the job cannot go on, and nothing lost.
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <regex>
#include <thread>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/io/track_file.h"
#include "core/testing/testing.h"
#include "tests/end_to_end.h"
#include "training/reference_set.h"

namespace labial::e2e {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Every stamp of a run folder names outputs that exist, and every item file reads.
void ExpectConsistent(const fs::path& run) {
  EXPECT_THAT(Temporaries(run), ::testing::IsEmpty());
  for (const auto& entry : fs::directory_iterator(run / "items")) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".h5") {
      const std::string id = entry.path().stem().string();
      EXPECT_NO_THROW(TrackFileReader(entry.path()).ReadParams(id)) << entry.path();
    }
  }
}

// Multiplies every time of a TextGrid by `factor`.
void ScaleTextGrid(const fs::path& file, double factor) {
  const std::string text = ReadFile(file);
  static const std::regex time(R"((x(?:min|max) = )([0-9.eE+-]+))");
  std::string out;
  auto last = text.cbegin();
  for (std::sregex_iterator it(text.begin(), text.end(), time), end; it != end; ++it) {
    out.append(last, (*it)[0].first);
    out += (*it)[1].str() + std::to_string(std::stod((*it)[2].str()) * factor);
    last = (*it)[0].second;
  }
  out.append(last, text.cend());
  WriteFileAtomically(file, out);
}

class RunRobustness : public ::testing::Test {
 protected:
  void SetUp() override {
    LABIAL_REQUIRE_PROGRAM();
    SimulateTracksCorpus(corpus());
  }
  fs::path corpus() const { return dir_ / "corpus"; }
  fs::path manifest() const { return corpus() / "manifest.yaml"; }
  fs::path run() const { return dir_ / "run"; }
  Result RunJob(const std::string& flags = "--no-report") const {
    return Labial("run " + Quote(manifest()) + " --out " + Quote(run()) + " --threads 2 " + flags);
  }

  testing::TempDir dir_;
};

TEST_F(RunRobustness, UnknownSymbolFailsItsItemOnlyAndAFixResumes) {
  EditCorpusFile(corpus(), "ann/vcv_apa.TextGrid", [](const fs::path& file) {
    ReplaceInFile(file, "text = \"p\"", "text = \"QQ\"");
  });
  const Result broken = RunJob();
  EXPECT_EQ(broken.code, 1) << broken.output;
  // The file, the line, the symbol and what was expected.
  EXPECT_THAT(broken.output, HasSubstr((corpus() / "ann/vcv_apa.TextGrid").string() +
                                       ": line 26: unknown symbol 'QQ'"));
  EXPECT_THAT(broken.output, HasSubstr("failed vcv_apa"));
  EXPECT_THAT(broken.output, HasSubstr("items: 7 ingested, 0 reused, 1 failed"));
  // The others went on to a reference set; the broken item left no result.
  EXPECT_TRUE(fs::exists(run() / "speaker.h5"));
  EXPECT_FALSE(fs::exists(run() / "items/vcv_apa.h5"));
  EXPECT_FALSE(fs::exists(run() / "items/vcv_apa.stamp.json"));
  ExpectConsistent(run());

  EditCorpusFile(corpus(), "ann/vcv_apa.TextGrid", [](const fs::path& file) {
    ReplaceInFile(file, "text = \"QQ\"", "text = \"p\"");
  });
  const Result fixed = RunJob();
  EXPECT_EQ(fixed.code, 0) << fixed.output;
  EXPECT_THAT(fixed.output, HasSubstr("items: 1 ingested, 7 reused, 0 failed"));
  EXPECT_TRUE(fs::exists(run() / "items/vcv_apa.stamp.json"));
}

TEST_F(RunRobustness, AnnotationNotSpanningItsRecordingFailsThatItem) {
  // vcv_apa: annotated over its first half only; vcv_ipi: phones running 2 s past the recording.
  EditCorpusFile(corpus(), "ann/vcv_apa.TextGrid",
                 [](const fs::path& file) { ScaleTextGrid(file, 0.5); });
  EditCorpusFile(corpus(), "ann/vcv_ipi.TextGrid",
                 [](const fs::path& file) { ScaleTextGrid(file, 3.0); });
  const Result r = RunJob("--no-report --no-evaluate");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("items: 6 ingested, 0 reused, 2 failed"));
  const std::regex short_annotation(
      R"(failed vcv_apa: \S*ann/vcv_apa\.TextGrid: tier "phones": the annotation covers )"
      R"(0\.000-0\.53[0-9] s but the recording of item vcv_apa \(128 frames, 0\.000-1\.067 s\))");
  EXPECT_TRUE(std::regex_search(r.output, short_annotation)) << r.output;
  const std::regex long_annotation(
      R"(failed vcv_ipi: \S*ann/vcv_ipi\.TextGrid: line [0-9]+: phone '.' \([0-9.]+-[0-9.]+ s\) )"
      R"(lies outside the recording of item vcv_ipi)");
  EXPECT_TRUE(std::regex_search(r.output, long_annotation)) << r.output;
  EXPECT_TRUE(fs::exists(run() / "speaker.h5"));
  EXPECT_FALSE(fs::exists(run() / "items/vcv_apa.h5"));
  EXPECT_FALSE(fs::exists(run() / "items/vcv_ipi.h5"));
  ExpectConsistent(run());

  // A tolerance as wide as the missing half accepts the short one.
  const Result tolerant = RunJob("--no-report --no-evaluate --annotation-tolerance 0.6");
  EXPECT_EQ(tolerant.code, 1) << tolerant.output;
  // (The tolerance is part of every item's fingerprint: each is checked again.)
  EXPECT_THAT(tolerant.output, HasSubstr("items: 7 ingested, 0 reused, 1 failed"));
  EXPECT_THAT(tolerant.output, Not(HasSubstr("failed vcv_apa")));
}

TEST_F(RunRobustness, MarkersLostForASecondAreReportedAsAGapAndTheJobGoesOn) {
  // The lips (UL, LL) of s001 lost from 0.5 s to 1.5 s: LA and PR cannot be measured there. The
  // chin (JA) found 5 frames late: smoothing does not extrapolate, but that is no news. A lip
  // corner (ST) lost for the last 40 frames: that is.
  int frames = 0;
  EditCorpusFile(corpus(), "truth/s001.h5", [&frames](const fs::path& file) {
    MarkerTracks markers = TrackFileReader(file).ReadMarkers("s001");
    frames = static_cast<int>(markers.num_frames());
    for (const char* name : {"UL", "LL"}) {
      const int m = markers.MarkerIndex(name);
      ASSERT_GE(m, 0);
      markers.positions.block(60, 3 * m, 120, 3).setConstant(std::nan(""));
    }
    markers.positions.block(0, 3 * markers.MarkerIndex("CH"), 5, 3).setConstant(std::nan(""));
    markers.positions.block(frames - 40, 3 * markers.MarkerIndex("LC"), 40, 3)
        .setConstant(std::nan(""));
    TrackFileWriter writer(file);
    writer.AddMarkers("s001", markers);
    writer.Commit();
  });
  const Result r = RunJob("");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("items: 8 ingested, 0 reused, 0 failed"));
  for (const char* param : {"LA", "PR"}) {
    EXPECT_THAT(r.output, HasSubstr(std::string("warning s001: ") + param +
                                    ": 1.00 s gap (frames 60-179, 0.500-1.492 s) left unfilled"));
  }
  EXPECT_THAT(r.output, HasSubstr(fmt::format("warning s001: ST: 0.33 s gap (frames {}-{}, ",
                                              frames - 40, frames - 1)));
  EXPECT_THAT(r.output, HasSubstr(" s, at the end) left unfilled"));
  EXPECT_THAT(r.output, Not(HasSubstr("warning s001: JA")));
  EXPECT_THAT(ReadFile(run() / "report/index.html"), HasSubstr("left unfilled"));
  // The gap is in the parameters, not interpolated over.
  const ParamTracks params = TrackFileReader(run() / "items/s001.h5").ReadParams("s001");
  EXPECT_TRUE(std::isnan(params.values(120, 0)));
  EXPECT_TRUE(std::isfinite(params.values(120, 2)));
  EXPECT_TRUE(std::isnan(params.values(0, 3)));  // not filled, only not reported

  // A resumed run still reports it.
  const Result again = RunJob("--no-report");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("items: 0 ingested, 8 reused, 0 failed"));
  EXPECT_THAT(again.output, HasSubstr("warning s001: LA: 1.00 s gap"));
}

// `labial refset show` prints the paper's settings each parameter was given, naming synthesis's
// default where a set leaves a setting to it (NaN: a set of an older format), and each
// parameter's lag.
TEST_F(RunRobustness, RefsetShowPrintsThePapersSettingsOfEachParameter) {
  const Result trained = RunJob("--no-report --no-evaluate");
  ASSERT_EQ(trained.code, 0) << trained.output;
  ReferenceSet set = ReadReferenceSet(run() / "speaker.h5");
  SynthesisSettings& st = set.synthesis;
  st.selected = true;
  st.paradigmatic_scale = {0.5, 1.0, 0.5, 1.0};
  st.stiffness = {3.0, 0.3, std::nan(""), 1.0};
  st.context_vowel_targets = {0, 1, 0, 1};
  st.junction_incoming_weight = {0.9, 1.0, 0.75, std::nan("")};
  st.junction_blend = {1.0, 2.0, 1.0, std::nan("")};
  st.junction_relevel = {1.0, 0.0, std::nan(""), 1.0};
  st.method = "4-fold cross-validation over 9 training sentences";
  set.lag_s = {0.04, 0.085, 0.08, 0.065};
  const fs::path path = dir_ / "chosen.h5";
  WriteReferenceSet(path, set);
  const Result shown = Labial("refset show " + Quote(path));
  ASSERT_EQ(shown.code, 0) << shown.output;
  EXPECT_THAT(shown.output,
              HasSubstr("paper:    LA scale 0.5 stiffness 3 isolated vowel targets junction 0.9 "
                        "blend 1 relevel 1; PR scale 1 stiffness 0.3 in-context vowel targets "
                        "junction 1 blend 2 relevel 0; ST scale 0.5 stiffness 0.01 (default) "
                        "isolated vowel targets junction 0.75 blend 1 relevel 0 (default); JA "
                        "scale 1 stiffness 1 in-context vowel targets junction 0.5 (default) "
                        "blend 1 (default) relevel 1;"))
      << shown.output;
  EXPECT_THAT(shown.output, HasSubstr("4-fold cross-validation over 9 training sentences"));
  EXPECT_THAT(shown.output, HasSubstr("lag:      LA 40, PR 85, ST 80, JA 65 ms"));
  // Without a selection there is no such line.
  set.synthesis = SynthesisSettings();
  WriteReferenceSet(path, set);
  const Result plain = Labial("refset show " + Quote(path));
  ASSERT_EQ(plain.code, 0) << plain.output;
  EXPECT_THAT(plain.output, Not(HasSubstr("paper:")));
}

// A reference set cut in half, a track file (HDF5 of another layout), a text file:
// `labial refset show`, `labial synth` and `labial evaluate` name the file and the problem, exit
// with 1 and write nothing.
TEST_F(RunRobustness, TruncatedOrForeignReferenceSetIsRefusedByEveryCommand) {
  const Result trained = RunJob("--no-report --no-evaluate");
  ASSERT_EQ(trained.code, 0) << trained.output;
  const fs::path good = run() / "speaker.h5";
  const std::string bytes = ReadFile(good);
  const fs::path half = dir_ / "half.h5";
  WriteFileAtomically(half, bytes.substr(0, bytes.size() / 2));
  const fs::path text = dir_ / "text.h5";
  WriteFileAtomically(text, "speaker: spk01\nthis is not HDF5\n");
  const fs::path foreign = run() / "params.h5";
  const std::map<fs::path, std::string> cases = {{half, "truncated file"},
                                                 {text, "not an HDF5 file"},
                                                 {foreign, "not a labial reference set"}};
  const bool has_evaluate = Labial("evaluate --help").code == 0;
  const std::string annotation = Quote(corpus() / "ann/s003.TextGrid");
  for (const fs::path& refset : {good, half, text, foreign}) {
    const fs::path csv = dir_ / (refset.stem().string() + ".csv");
    std::vector<std::pair<std::string, std::string>> commands = {
        {"refset show", "refset show " + Quote(refset)},
        {"synth",
         "synth --refset " + Quote(refset) + " --in " + annotation + " --out " + Quote(csv)}};
    if (has_evaluate) {
      commands.push_back({"evaluate", "evaluate --manifest " + Quote(manifest()) + " --params " +
                                          Quote(run() / "params.h5") + " --refset " +
                                          Quote(refset) +
                                          " --no-baseline --no-ablation --no-plots --out " +
                                          Quote(dir_ / ("eval_" + refset.stem().string()))});
    }
    for (const auto& [name, args] : commands) {
      const Result r = Labial(args);
      if (refset == good) {
        EXPECT_EQ(r.code, 0) << name << ": " << r.output;  // the control
        continue;
      }
      EXPECT_EQ(r.code, 1) << name << " " << refset << ": " << r.output;
      EXPECT_THAT(r.output, HasSubstr(refset.string() + ": ")) << name;
      EXPECT_THAT(r.output, HasSubstr(cases.at(refset))) << name;
    }
    if (refset != good) {
      EXPECT_FALSE(fs::exists(csv)) << csv;
      EXPECT_FALSE(fs::exists(dir_ / ("eval_" + refset.stem().string()) / "summary.json"));
    }
  }
  EXPECT_THAT(Temporaries(dir_.path()), ::testing::IsEmpty());
}

// The output folder on a 3 MB file system. (1) The parameters, reference set and evaluation fit,
// the report's figures do not. (2) The disk filled up before the parameters are redone. Each time
// the error names the folder or file that could not be written, the run exits with 1, nothing
// half-written is left and every earlier result is intact; with room again, the job resumes.
TEST_F(RunRobustness, DiskFullNamesTheFileAndKeepsEarlierResults) {
  fs::create_directories(run());
  if (::mount("tmpfs", run().c_str(), "tmpfs", 0, "size=3m") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs on " << run()
                 << " (needs root): " << std::strerror(errno);
  }
  struct Unmount {
    fs::path path;
    ~Unmount() { ::umount2(path.c_str(), MNT_DETACH); }
  } unmount{run()};

  const Result first = RunJob("--no-report");
  ASSERT_EQ(first.code, 0) << first.output;
  const auto before = Snapshot(run());
  ASSERT_TRUE(before.count("speaker.h5"));
  ASSERT_TRUE(before.count("evaluation/summary.json"));

  const Result report = RunJob("");
  EXPECT_EQ(report.code, 1) << report.output;
  EXPECT_THAT(report.output, HasSubstr((run() / "report").string() +
                                       ": the report could not be written, the previous one is "
                                       "kept: "));
  EXPECT_TRUE(std::regex_search(report.output, std::regex("No space left on device|disk full")))
      << report.output;
  EXPECT_THAT(Temporaries(run()), ::testing::IsEmpty());
  EXPECT_FALSE(fs::exists(run() / "report/index.html"));
  EXPECT_FALSE(fs::exists(run() / "report/figures"));
  EXPECT_EQ(Snapshot(run()), before);  // byte for byte

  // Fill what is left, then redo every item.
  {
    std::FILE* filler = std::fopen((run() / "filler").c_str(), "wb");
    ASSERT_NE(filler, nullptr);
    const std::string block(64 * 1024, 'x');
    while (std::fwrite(block.data(), 1, block.size(), filler) == block.size()) {
    }
    std::fclose(filler);
  }
  const Result items = RunJob("--no-report --force");
  EXPECT_EQ(items.code, 1) << items.output;
  EXPECT_TRUE(std::regex_search(
      items.output,
      std::regex(std::regex_replace((run() / "items").string(),
                                    std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                 R"(/\w+\.(h5|stamp\.json): [\s\S]*(No space left on device|disk full)[\s\S]*the )"
                 R"(output )"
                 R"(folder cannot take the results)")))
      << items.output;
  EXPECT_THAT(items.output, Not(HasSubstr("training:")));  // stopped there
  EXPECT_THAT(Temporaries(run()), ::testing::IsEmpty());
  fs::remove(run() / "filler");
  EXPECT_EQ(Snapshot(run()), before);

  const Result resumed = RunJob("--no-report");
  EXPECT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("items: 0 ingested, 8 reused, 0 failed"));
}

// What a stopped run leaves (an atomic write's temporary, a staging folder) goes at the next start,
// when its process is gone; a running process's is left alone.
TEST_F(RunRobustness, LeftoversOfAStoppedRunAreRemovedAndThoseOfALiveOneKept) {
  const pid_t gone = ::fork();
  ASSERT_GE(gone, 0);
  if (gone == 0) ::_exit(0);
  ::waitpid(gone, nullptr, 0);
  const fs::path stale_file = run() / "items" / fmt::format("vowel_a.h5.tmp.{}.1f2e", gone);
  const fs::path stale_dir = run() / fmt::format("evaluation.tmp.{}.0", gone);
  const fs::path stale_old = run() / "report" / fmt::format("figures.tmp.{}.old", gone);
  const fs::path live_file = run() / "items" / fmt::format("s001.h5.tmp.{}.77", ::getpid());
  WriteFileAtomically(stale_file, "half an HDF5 file");
  WriteFileAtomically(stale_dir / "summary.json", "{");
  WriteFileAtomically(stale_old / "a.png", "png");
  WriteFileAtomically(live_file, "being written");
  const Result r = RunJob("--no-train --no-report");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(stale_file));
  EXPECT_FALSE(fs::exists(stale_dir));
  EXPECT_FALSE(fs::exists(stale_old));
  EXPECT_TRUE(fs::exists(live_file));
  EXPECT_THAT(r.output, HasSubstr("removed " + stale_file.string() +
                                  ", left by a run that was "
                                  "stopped"));
}

// Two shards ingested apart (one of them killed earlier, leaving a temporary), merged, then the
// final run trains on them: every item reused, the same item results as one run over the corpus.
TEST_F(RunRobustness, ShardsMergedThenTrainedEqualOneRun) {
  const fs::path one = dir_ / "one";
  const Result whole = Labial("run " + Quote(manifest()) + " --out " + Quote(one) + " --no-report");
  ASSERT_EQ(whole.code, 0) << whole.output;
  int items = 0;
  for (const char* shard : {"1/2", "2/2"}) {
    const fs::path out = dir_ / (std::string("shard") + shard[0]);
    const Result r = Labial("run " + Quote(manifest()) + " --out " + Quote(out) + " --shard " +
                            shard + " --no-report");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr(" in other shards"));
    items += CountItemStamps(out);
  }
  ASSERT_EQ(items, 8);  // each item in exactly one shard
  WriteFileAtomically(dir_ / "shard1/items/s001.h5.tmp.999999.ab", "half");
  const Result merged = Labial("merge " + Quote(dir_ / "shard1") + " " + Quote(dir_ / "shard2") +
                               " --out " + Quote(run()));
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_THAT(merged.output, HasSubstr("merged 8 item results"));
  EXPECT_THAT(Temporaries(run()), ::testing::IsEmpty());
  const Result trained = RunJob("--no-report");
  ASSERT_EQ(trained.code, 0) << trained.output;
  EXPECT_THAT(trained.output, HasSubstr("items: 0 ingested, 8 reused, 0 failed"));
  for (const auto& entry : fs::directory_iterator(one / "items")) {
    EXPECT_EQ(ReadFile(run() / "items" / entry.path().filename()), ReadFile(entry.path()))
        << entry.path().filename();
  }
  EXPECT_EQ(ReadFile(run() / "params.h5"), ReadFile(one / "params.h5"));
}

// `labial run` killed with SIGKILL once a few items are done, then run again: the second run
// redoes only what was not finished, and every result equals that of a run never interrupted.
TEST_F(RunRobustness, KilledHalfWayThenResumedEqualsAnUninterruptedRun) {
  const fs::path reference = dir_ / "reference";
  const Result whole =
      Labial("run " + Quote(manifest()) + " --out " + Quote(reference) + " --no-report");
  ASSERT_EQ(whole.code, 0) << whole.output;

  fs::create_directories(run() / "items");
  const int watch = ::inotify_init1(IN_CLOEXEC);
  ASSERT_GE(watch, 0);
  ASSERT_GE(::inotify_add_watch(watch, (run() / "items").c_str(), IN_MOVED_TO), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string program = testing::LabialProgram().string();
    const std::string manifest_path = manifest().string();
    const std::string out = run().string();
    ::execl(program.c_str(), program.c_str(), "--log-level", "off", "run", manifest_path.c_str(),
            "--out", out.c_str(), "--threads", "1", "--no-report", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it as soon as the second item's stamp is renamed into place.
  int stamps = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (stamps < 2 && std::chrono::steady_clock::now() < deadline) {
    pollfd fd{watch, POLLIN, 0};
    if (::poll(&fd, 1, 100) <= 0) continue;
    alignas(inotify_event) char buffer[4096];
    const ssize_t n = ::read(watch, buffer, sizeof buffer);
    for (ssize_t at = 0; at < n;) {
      const auto* event = reinterpret_cast<const inotify_event*>(buffer + at);
      const std::string name = event->len > 0 ? event->name : "";
      if (name.size() > 11 && name.substr(name.size() - 11) == ".stamp.json") ++stamps;
      at += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
    }
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(watch);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";
  const int done = CountItemStamps(run());
  ASSERT_GE(done, 2);
  ASSERT_LT(done, 8) << "every item was done before the kill: nothing left to resume";
  EXPECT_FALSE(fs::exists(run() / "speaker.stamp.json"));

  const Result resumed = RunJob("--no-report");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_THAT(resumed.output,
              HasSubstr(fmt::format("items: {} ingested, {} reused, 0 failed", 8 - done, done)));
  EXPECT_THAT(Temporaries(run()), ::testing::IsEmpty());

  // Every result equal to the uninterrupted run's: item files and parameters byte for byte, the
  // reference set's sigmoids, the evaluation's figures.
  for (const auto& entry : fs::directory_iterator(reference / "items")) {
    const fs::path mine = run() / "items" / entry.path().filename();
    ASSERT_TRUE(fs::exists(mine)) << mine;
    EXPECT_EQ(ReadFile(mine), ReadFile(entry.path())) << mine;
  }
  EXPECT_EQ(ReadFile(run() / "params.h5"), ReadFile(reference / "params.h5"));
  EXPECT_EQ(ReadFile(run() / "evaluation/trajectories.h5"),
            ReadFile(reference / "evaluation/trajectories.h5"));
  const ReferenceSet a = ReadReferenceSet(run() / "speaker.h5");
  const ReferenceSet b = ReadReferenceSet(reference / "speaker.h5");
  ASSERT_EQ(a.sigmoids.size(), b.sigmoids.size());
  ASSERT_FALSE(a.sigmoids.empty());
  for (auto it = a.sigmoids.begin(), jt = b.sigmoids.begin(); it != a.sigmoids.end(); ++it, ++jt) {
    ASSERT_TRUE(it->first == jt->first);
    EXPECT_EQ(it->second.vi, jt->second.vi);
    EXPECT_EQ(it->second.vf, jt->second.vf);
    EXPECT_EQ(it->second.c, jt->second.c);
    EXPECT_EQ(it->second.source_items, jt->second.source_items);
  }
  auto summary = [](const fs::path& file) {
    auto json = nlohmann::json::parse(ReadFile(file));
    json.erase("time_s");
    return json;
  };
  EXPECT_EQ(summary(run() / "evaluation/summary.json"),
            summary(reference / "evaluation/summary.json"));
}

}  // namespace
}  // namespace labial::e2e
