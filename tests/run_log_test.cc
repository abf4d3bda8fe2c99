// The main job's log says each thing once: model selection trains every candidate on every fold,
// and each training's remarks (ST on PR, item warnings) came again for each. Exact repeats are
// shown at debug level only, and ST on PR is stated once, for the reference set kept.
#include <regex>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/testing/testing.h"
#include "tests/end_to_end.h"

namespace labial::e2e {
namespace {

int CountMatches(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  return static_cast<int>(
      std::distance(std::sregex_iterator(text.begin(), text.end(), re), std::sregex_iterator()));
}

TEST(RunLog, RepeatedLinesOnceAndAtDebugLevel) {
  LABIAL_REQUIRE_PROGRAM();
  testing::TempDir dir;
  SimulateTracksCorpus(dir / "corpus");
  // Five training "sentences" (the logatoms relabelled), so that the model selection's 4-fold
  // cross-validation runs.
  for (const char* category : {"vcv", "vccv"}) {
    ReplaceInFile(dir / "corpus/manifest.yaml", std::string("category: ") + category,
                  "category: sentence");
  }
  const Result info = Labial("run " + Quote(dir / "corpus/manifest.yaml") + " --out " +
                             Quote(dir / "info") + " --no-report");
  ASSERT_EQ(info.code, 0) << info.output;
  ASSERT_THAT(info.output, ::testing::HasSubstr("Model selection: 4-fold cross-validation"));
  EXPECT_EQ(CountMatches(info.output, R"(\[info\] ST on PR: slope)"), 1) << info.output;
  EXPECT_EQ(CountMatches(info.output, R"(\[debug\])"), 0);

  const Result debug = Labial("--log-level debug run " + Quote(dir / "corpus/manifest.yaml") +
                              " --out " + Quote(dir / "debug") + " --no-report");
  ASSERT_EQ(debug.code, 0) << debug.output;
  EXPECT_EQ(CountMatches(debug.output, R"(\[info\] ST on PR: slope)"), 1);
  EXPECT_GT(CountMatches(debug.output, R"(\[debug\] ST on PR: slope)"), 4);  // folds x candidates
}

}  // namespace
}  // namespace labial::e2e
