// Beyond one machine: the README's GNU parallel command, run for real. Four shards of the ingest
// (`labial run --shard I/4`) run as four jobs of GNU parallel, `labial merge` joins them, and the
// final run trains and evaluates: every item result, the parameters, the reference set and the
// evaluation are those of one run over the whole corpus.
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/testing/testing.h"
#include "tests/end_to_end.h"
#include "training/reference_set.h"

namespace labial::e2e {
namespace {

using ::testing::HasSubstr;

// summary.json without its timings (which differ from run to run).
nlohmann::json WithoutTimes(nlohmann::json j) {
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto& [key, value] : j.items()) {
      if (key.size() >= 6 && key.compare(key.size() - 6, 6, "time_s") == 0) continue;
      out[key] = WithoutTimes(value);
    }
    return out;
  }
  if (j.is_array()) {
    for (auto& value : j) value = WithoutTimes(value);
  }
  return j;
}

// `text` without its lines that contain any of `words`.
std::string WithoutLinesOf(const std::string& text, const std::vector<std::string>& words) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    bool drop = false;
    for (const std::string& w : words) drop |= line.find(w) != std::string::npos;
    if (!drop) out += line + "\n";
    start = end + 1;
  }
  return out;
}

bool HaveParallel() {
  std::string out;
  return testing::RunCommand("parallel --version", &out) == 0 &&
         out.find("GNU parallel") != std::string::npos;
}

TEST(ParallelShards, FourShardsThroughGnuParallelEqualOneRun) {
  LABIAL_REQUIRE_PROGRAM();
  if (!HaveParallel()) GTEST_SKIP() << "GNU parallel is not installed (scripts/packages.txt)";
  testing::TempDir dir;
  SimulateTracksCorpus(dir / "corpus");
  const fs::path manifest = dir / "corpus/manifest.yaml";
  const Result one = Labial("run " + Quote(manifest) + " --out " + Quote(dir / "one") +
                            " --no-report --threads 1");
  ASSERT_EQ(one.code, 0) << one.output;

  // The README's command, with the program's full path.
  std::string out;
  const std::string command = "parallel --will-cite --halt now,fail=1 " +
                              Quote(testing::LabialProgram()) + " run " + Quote(manifest) +
                              " --out " + Quote(dir / "shard{}") +
                              " --shard {}/4 --threads 1 ::: 1 2 3 4";
  ASSERT_EQ(testing::RunCommand(command, &out), 0) << out;
  int items = 0;
  for (int i = 1; i <= 4; ++i) items += CountItemStamps(dir / ("shard" + std::to_string(i)));
  EXPECT_EQ(items, 8);  // each item in exactly one shard
  const Result merged = Labial("merge " + Quote(dir / "shard1") + " " + Quote(dir / "shard2") +
                               " " + Quote(dir / "shard3") + " " + Quote(dir / "shard4") +
                               " --out " + Quote(dir / "merged"));
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_THAT(merged.output, HasSubstr("merged 8 item results"));
  const Result final_run = Labial("run " + Quote(manifest) + " --out " + Quote(dir / "merged") +
                                  " --no-report --threads 1");
  ASSERT_EQ(final_run.code, 0) << final_run.output;
  EXPECT_THAT(final_run.output, HasSubstr("items: 0 ingested, 8 reused, 0 failed"));

  for (const auto& entry : fs::directory_iterator(dir / "one/items")) {
    EXPECT_EQ(ReadFile(dir / "merged/items" / entry.path().filename()), ReadFile(entry.path()))
        << entry.path().filename();
  }
  EXPECT_TRUE(ReadFile(dir / "merged/params.h5") == ReadFile(dir / "one/params.h5"));
  // The reference sets: every sigmoid alike, and the summary `refset show` prints (the training
  // time differs).
  const ReferenceSet set_one = ReadReferenceSet(dir / "one/speaker.h5");
  const ReferenceSet set_merged = ReadReferenceSet(dir / "merged/speaker.h5");
  ASSERT_EQ(set_one.sigmoids.size(), set_merged.sigmoids.size());
  EXPECT_GT(set_one.sigmoids.size(), 10u);
  for (const auto& [key, s] : set_one.sigmoids) {
    const ReferenceSigmoid* m = set_merged.Find(key);
    ASSERT_NE(m, nullptr) << LabialParamName(key.param);
    EXPECT_EQ(s.vi, m->vi);
    EXPECT_EQ(s.vf, m->vf);
    EXPECT_EQ(s.c, m->c);
    EXPECT_EQ(s.rms_percent, m->rms_percent);
    EXPECT_EQ(s.source_items, m->source_items);
  }
  const Result show_one = Labial("refset show " + Quote(dir / "one/speaker.h5"));
  const Result show_merged = Labial("refset show " + Quote(dir / "merged/speaker.h5"));
  ASSERT_EQ(show_one.code, 0) << show_one.output;
  EXPECT_EQ(WithoutLinesOf(show_merged.output, {"trained:", "reference set:"}),
            WithoutLinesOf(show_one.output, {"trained:", "reference set:"}));
  const nlohmann::json a = nlohmann::json::parse(ReadFile(dir / "one/evaluation/summary.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadFile(dir / "merged/evaluation/summary.json"));
  EXPECT_EQ(WithoutTimes(a), WithoutTimes(b));
  EXPECT_GT(a["overall"]["r"].get<double>(), 0.0);
}

}  // namespace
}  // namespace labial::e2e
