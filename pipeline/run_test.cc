#include "pipeline/run.h"

#include <gtest/gtest.h>

namespace labial::pipeline {
namespace {

TEST(RunOptions, DefaultsPassCheckOnceAnOutputFolderIsGiven) {
  RunOptions options;
  EXPECT_FALSE(options.Check());
  EXPECT_EQ(options.Problems(), "no output folder");
  options.out_dir = "out";
  EXPECT_EQ(options.Problems(), "");
  EXPECT_TRUE(options.Check());
  EXPECT_TRUE(options.evaluation.Check());
  EXPECT_TRUE(options.evaluation.synthesis.Check());
  EXPECT_TRUE(options.evaluation.baseline.Check());
  options.annotation_tolerance_s = -1.0;
  options.shard_index = 3;
  options.shard_count = 2;
  EXPECT_EQ(options.Problems(), "shard 4 of 2; annotation tolerance -1 s");
}

}  // namespace
}  // namespace labial::pipeline
