// End-to-end test of `labial evaluate` as a user runs it: a simulated corpus (`labial simulate
// --no-render`), its reference set (`labial train`), then the evaluation of the test split with
// the baseline and the ablation; and its usage and data errors. Skipped when labial is not built.
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

std::string Labial() { return "'" + testing::LabialProgram().string() + "'"; }
std::string Q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

class EvaluateCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(testing::LabialProgram())) return;
    dir_ = new testing::TempDir;
    std::string out;
    const std::filesystem::path corpus = dir_->path() / "corpus";
    ASSERT_EQ(
        testing::RunCommand(
            Labial() + " simulate --preset demo --seed 3 --no-render --out " + Q(corpus), &out),
        0)
        << out;
    ASSERT_EQ(testing::RunCommand(Labial() + " train " + Q(corpus / "manifest.yaml") +
                                      " --recorded-params --out " + Q(dir_->path() / "spk.h5"),
                                  &out),
              0)
        << out;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path Manifest() { return dir_->path() / "corpus" / "manifest.yaml"; }
  static std::filesystem::path Refset() { return dir_->path() / "spk.h5"; }
  static testing::TempDir* dir_;
};
testing::TempDir* EvaluateCommandTest::dir_ = nullptr;

TEST_F(EvaluateCommandTest, WritesSummaryPlotsAndPageWithTheSideBySideTable) {
  LABIAL_REQUIRE_PROGRAM();
  const std::filesystem::path out_dir = dir_->path() / "eval";
  std::string out;
  ASSERT_EQ(
      testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                              Q(Manifest()) + " --split test --recorded-params --out " + Q(out_dir),
                          &out),
      0)
      << out;
  // The table on stdout: labial, the baseline, the ablation and the paper's figures.
  EXPECT_NE(out.find("| labial |"), std::string::npos) << out;
  EXPECT_NE(out.find("Cohen & Massaro"), std::string::npos) << out;
  EXPECT_NE(out.find("without amplitude adaptation"), std::string::npos) << out;
  EXPECT_NE(out.find("| 11.66 | 0.67 |"), std::string::npos) << out;

  const nlohmann::json j = nlohmann::json::parse(ReadFile(out_dir / "summary.json"));
  ASSERT_TRUE(j["overall"]["rmse_percent"].is_number()) << j.dump(1);
  EXPECT_GT(j["overall"]["rmse_percent"].get<double>(), 0.0);
  EXPECT_LT(j["overall"]["rmse_percent"].get<double>(), 30.0);
  EXPECT_GT(j["overall"]["r"].get<double>(), 0.3);
  for (const char* p : {"LA", "PR", "ST", "JA"}) {
    ASSERT_TRUE(j["parameters"][p]["rmse_percent"].is_number()) << p;
    ASSERT_TRUE(j["parameters"][p]["r"].is_number()) << p;
  }
  // Every test item of the manifest, with its own figures and its plot.
  const std::string manifest = ReadFile(Manifest());
  std::size_t test_items = 0;
  for (std::size_t at = manifest.find("split: test"); at != std::string::npos;
       at = manifest.find("split: test", at + 1)) {
    ++test_items;
  }
  ASSERT_GT(test_items, 0u);
  ASSERT_EQ(j["items"].size(), test_items);
  const std::string html = ReadFile(out_dir / "index.html");
  for (const auto& item : j["items"]) {
    const std::string id = item["id"];
    EXPECT_TRUE(item["overall"]["rmse_percent"].is_number()) << id;
    EXPECT_TRUE(item["baseline"]["overall"]["r"].is_number()) << id;
    EXPECT_TRUE(std::filesystem::exists(out_dir / item["plot"].get<std::string>())) << id;
    EXPECT_NE(html.find("id=\"" + id + "\""), std::string::npos) << id;
  }
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(j["comparison"].size(), 4u);
  EXPECT_TRUE(j["bilabial_closure"]["labial"]["fraction"].is_number());
}

TEST_F(EvaluateCommandTest, BadUsageAndBadDataFail) {
  LABIAL_REQUIRE_PROGRAM();
  std::string out;
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                                    Q(Manifest()) + " --split dev --out " + Q(dir_->path() / "x"),
                                &out),
            2)
      << out;
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                                    Q(Manifest()) + " --tolerance 0 --out " + Q(dir_->path() / "x"),
                                &out),
            2)
      << out;
  // A reference set that is not one: exit 1, the file named.
  const std::filesystem::path bogus = dir_->path() / "bogus.h5";
  WriteFileAtomically(bogus, "not an HDF5 file\n");
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(bogus) + " --manifest " +
                                    Q(Manifest()) + " --out " + Q(dir_->path() / "x"),
                                &out),
            1)
      << out;
  EXPECT_NE(out.find("bogus.h5"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir_->path() / "x" / "summary.json"));
}

}  // namespace
}  // namespace labial
