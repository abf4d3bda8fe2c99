#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/io/manifest.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::HasSubstr;

std::filesystem::path Example() { return testing::SourceDir() / "corpus_manifest/example.yaml"; }

TEST(ExampleManifest, LoadsWithEveryCheck) {
  const Manifest m = LoadManifest(Example());
  EXPECT_EQ(m.speaker.id, "example01");
  EXPECT_EQ(m.items.size(), 4u);
  EXPECT_EQ(m.CountItems(ItemCategory::kSentence, Split::kTest), 1u);
  EXPECT_EQ(m.markers.template_markers.size(), 9u);
  EXPECT_EQ(m.stats.sha256_checked, 1u);
  for (const ManifestItem& item : m.items) {
    EXPECT_EQ(item.recording_kind, RecordingKind::kTracks);
    EXPECT_TRUE(std::filesystem::exists(item.tracks.file.path)) << item.tracks.file.path;
    ASSERT_TRUE(item.annotation.has_value());
    EXPECT_EQ(item.annotation->tier, "phones");
  }
}

TEST(ExampleManifest, CheckCommandPrintsSummaryOrEveryProblem) {
  if (!std::filesystem::exists(testing::LabialProgram())) GTEST_SKIP() << "labial not built";
  std::string out;
  const std::string program = testing::LabialProgram().string();
  EXPECT_EQ(testing::RunCommand(program + " manifest check '" + Example().string() + "'", &out), 0)
      << out;
  EXPECT_THAT(out, HasSubstr("speaker:  example01 (language fr), 120 Hz"));
  EXPECT_THAT(out, HasSubstr("SHA-256 verified: 1"));
  EXPECT_THAT(out, HasSubstr("annotations: 4 of 4 items (4 read and valid)"));
  EXPECT_THAT(out, HasSubstr("OK"));

  testing::TempDir dir;
  std::string text = ReadFile(Example());
  text.replace(text.find("category: cv\n"), 13, "category: cvc\n");
  text.replace(text.find("split: test"), 11, "split: dev");
  WriteFileAtomically(dir / "bad.yaml", text);
  EXPECT_EQ(
      testing::RunCommand(program + " manifest check '" + (dir / "bad.yaml").string() + "'", &out),
      1)
      << out;
  EXPECT_THAT(out, HasSubstr((dir / "bad.yaml").string() +
                             ": line 32: item 'cv_pa': unknown category 'cvc'"));
  EXPECT_THAT(out, HasSubstr((dir / "bad.yaml").string() +
                             ": line 43: item 'sent_01': unknown split 'dev'"));
  // The example's relative paths now point into the temporary folder: missing files are named.
  EXPECT_THAT(out, HasSubstr("file not found: " + (dir / "example/rec/vowel_a.trc").string()));
}

}  // namespace
}  // namespace labial
