#include "pipeline/stamp.h"

#include <map>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::pipeline {
namespace {

TEST(Stamp, CurrentOnlyWithMatchingFingerprintAndOutputs) {
  testing::TempDir dir;
  const auto stamp_path = dir / "item" / "stamp.json";
  WriteFileAtomically(dir / "item" / "params.h5", "data");
  WriteStamp(stamp_path, Stamp{"abc", {"params.h5"}, R"({"frames": 12})"});
  EXPECT_TRUE(StampIsCurrent(stamp_path, "abc"));
  EXPECT_FALSE(StampIsCurrent(stamp_path, "abd"));
  EXPECT_EQ(ReadStamp(stamp_path).summary_json, R"({"frames":12})");
  std::filesystem::remove(dir / "item" / "params.h5");
  EXPECT_FALSE(StampIsCurrent(stamp_path, "abc"));
  // A damaged stamp is not current, and reading it names the file.
  WriteFileAtomically(stamp_path, "{not json");
  EXPECT_FALSE(StampIsCurrent(stamp_path, "abc"));
  EXPECT_THROW(ReadStamp(stamp_path), DataError);
}

TEST(Shard, EveryItemInExactlyOneShardAndStable) {
  std::map<int, int> counts;
  for (int i = 0; i < 400; ++i) {
    const std::string id = "item_" + std::to_string(i);
    const int shard = ShardOfItem(id, 4);
    ASSERT_GE(shard, 0);
    ASSERT_LT(shard, 4);
    EXPECT_EQ(shard, ShardOfItem(id, 4));
    ++counts[shard];
  }
  for (const auto& [shard, count] : counts) EXPECT_GT(count, 60) << "shard " << shard;
  EXPECT_EQ(ShardOfItem("anything", 1), 0);
}

TEST(Shard, ParsesOneBasedIndex) {
  int index = -1;
  int count = -1;
  ParseShard("2/8", &index, &count);
  EXPECT_EQ(index, 1);
  EXPECT_EQ(count, 8);
  EXPECT_THROW(ParseShard("0/8", &index, &count), UsageError);
  EXPECT_THROW(ParseShard("9/8", &index, &count), UsageError);
  EXPECT_THROW(ParseShard("2-8", &index, &count), UsageError);
  EXPECT_THROW(ParseShard("2/", &index, &count), UsageError);
}

TEST(StagingDir, ReplacesTheFolderOnlyOnCommit) {
  testing::TempDir dir;
  const auto final_dir = dir / "evaluation";
  WriteFileAtomically(final_dir / "summary.json", "old");
  WriteFileAtomically(final_dir / "items/a.png", "old plot");
  {
    StagingDir staging(final_dir);
    EXPECT_NE(staging.path(), final_dir);
    EXPECT_EQ(staging.path().parent_path(), final_dir.parent_path());
    WriteFileAtomically(staging.path() / "summary.json", "half");
    // No Commit(): as when the disk fills up half-way.
  }
  EXPECT_EQ(ReadFile(final_dir / "summary.json"), "old");
  EXPECT_EQ(ReadFile(final_dir / "items/a.png"), "old plot");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);  // the staging folder is gone
  {
    StagingDir staging(final_dir);
    WriteFileAtomically(staging.path() / "summary.json", "new");
    staging.Commit();
  }
  EXPECT_EQ(ReadFile(final_dir / "summary.json"), "new");
  EXPECT_FALSE(std::filesystem::exists(final_dir / "items/a.png"));  // replaced as a whole
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
  // A first commit, with no previous folder.
  const auto fresh = dir / "figures";
  StagingDir staging(fresh);
  WriteFileAtomically(staging.path() / "a.png", "png");
  staging.Commit();
  EXPECT_EQ(ReadFile(fresh / "a.png"), "png");
}

}  // namespace
}  // namespace labial::pipeline
