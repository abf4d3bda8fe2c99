// End-to-end: `labial annotation check|convert` and `labial phonemize` on good and bad files.
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/annotation/annotation.h"
#include "core/atomic_file.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

struct CommandRun {
  int status = -1;
  std::string stdout_text;
  std::string stderr_text;
};

CommandRun Labial(const std::string& args, const labial::testing::TempDir& dir) {
  CommandRun run;
  const auto err = dir / "stderr.txt";
  const std::string command = "( '" + labial::testing::LabialProgram().string() + "' " + args +
                              " 2> '" + err.string() + "' )";
  run.status = labial::testing::RunCommand(command, &run.stdout_text);
  run.stderr_text = ReadFile(err);
  return run;
}

std::size_t CountLines(const std::string& text) {
  std::size_t n = 0;
  for (const char c : text) n += c == '\n';
  return n;
}

constexpr char kGood[] = R"(File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 0.3
tiers? <exists>
size = 1
item []:
    item [1]:
        class = "IntervalTier"
        name = "PhonAlign"
        xmin = 0
        xmax = 0.3
        intervals: size = 3
        intervals [1]:
            xmin = 0
            xmax = 0.1
            text = "Z"
        intervals [2]:
            xmin = 0.1
            xmax = 0.2
            text = "u"
        intervals [3]:
            xmin = 0.2
            xmax = 0.3
            text = "#"
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

class BadAnnotation : public ::testing::TestWithParam<const char*> {};

// Each bad file gives exit code 1 and ONE line on stderr naming the file, the line and what was
// expected.
TEST_P(BadAnnotation, GivesOneLineNamingFileLineAndExpectation) {
  labial::testing::TempDir dir;
  const std::string kind = GetParam();
  std::string bytes;
  std::size_t expected_line = 0;
  if (kind == std::string("truncated")) {
    bytes = std::string(kGood).substr(0, std::string(kGood).find("intervals [3]:") + 40);
    expected_line = 25;
  } else if (kind == std::string("overlapping")) {
    bytes = Replace(kGood, "            xmin = 0.1\n", "            xmin = 0.05\n");
    expected_line = 22;
  } else if (kind == std::string("unknown_symbol")) {
    bytes = Replace(kGood, "text = \"u\"", "text = \"uu\"");
    expected_line = 22;
  } else if (kind == std::string("wrong_encoding")) {
    bytes = Replace(kGood, "text = \"u\"", "text = \"\xE9\"");  // Latin-1 é
    expected_line = 22;
  } else if (kind == std::string("zero_length")) {
    bytes = Replace(kGood, "            xmin = 0.1\n            xmax = 0.2\n",
                    "            xmin = 0.1\n            xmax = 0.1\n");
    expected_line = 22;
  } else if (kind == std::string("empty")) {
    bytes = "";
    expected_line = 1;
  }
  const auto path = dir / (kind + ".TextGrid");
  {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  const CommandRun run = Labial("annotation check '" + path.string() + "' --lang fr", dir);
  EXPECT_EQ(run.status, 1) << run.stdout_text << run.stderr_text;
  EXPECT_EQ(CountLines(run.stderr_text), 1u) << run.stderr_text;
  EXPECT_THAT(run.stderr_text,
              HasSubstr(path.string() + ": line " + std::to_string(expected_line) + ":"));
  EXPECT_THAT(run.stderr_text, HasSubstr("expected"));
}

INSTANTIATE_TEST_SUITE_P(Kinds, BadAnnotation,
                         ::testing::Values("truncated", "overlapping", "unknown_symbol",
                                           "wrong_encoding", "zero_length", "empty"));

TEST(AnnotationCheck, ListsEveryUnmappedSymbolWithItsCount) {
  labial::testing::TempDir dir;
  std::string bytes = Replace(kGood, "text = \"u\"", "text = \"uu\"");
  bytes = Replace(bytes, "text = \"Z\"", "text = \"uu\"");
  bytes = Replace(bytes, "text = \"#\"", "text = \"qq\"");
  WriteFileAtomically(dir / "two.TextGrid", bytes);
  const CommandRun run = Labial("annotation check '" + (dir / "two.TextGrid").string() + "'", dir);
  EXPECT_EQ(run.status, 1);
  EXPECT_THAT(run.stdout_text, HasSubstr("unmapped\tuu\t2"));
  EXPECT_THAT(run.stdout_text, HasSubstr("unmapped\tqq\t1"));
  EXPECT_THAT(run.stdout_text, HasSubstr("2 unmapped symbols"));
}

TEST(AnnotationCheck, UserMapMapsAnUnknownSymbol) {
  labial::testing::TempDir dir;
  WriteFileAtomically(dir / "uu.TextGrid", Replace(kGood, "text = \"u\"", "text = \"uu\""));
  WriteFileAtomically(dir / "map.tsv", "% my labels\nuu\tu\n");
  const CommandRun run = Labial("annotation check '" + (dir / "uu.TextGrid").string() +
                                    "' --map '" + (dir / "map.tsv").string() + "'",
                                dir);
  EXPECT_EQ(run.status, 0) << run.stderr_text;
  EXPECT_THAT(run.stdout_text, HasSubstr("2 phonemes, 1 pauses, 0 unmapped symbols"));
}

// All 13 real SPPAS alignments pass `labial annotation check --lang fr` with no unmapped symbol.
TEST(AnnotationCheck, EverySppasFilePasses) {
  LABIAL_REQUIRE_SHARED_DATA("french/sppas");
  labial::testing::TempDir dir;
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(labial::testing::SharedDataDir() / "french/sppas")) {
    if (entry.path().extension() != ".TextGrid") continue;
    ++files;
    const CommandRun run =
        Labial("annotation check '" + entry.path().string() + "' --lang fr --tier PhonAlign", dir);
    EXPECT_EQ(run.status, 0) << entry.path() << run.stdout_text << run.stderr_text;
    EXPECT_THAT(run.stdout_text, HasSubstr(" 0 unmapped symbols")) << entry.path();
  }
  EXPECT_EQ(files, 13);
}

TEST(AnnotationConvert, ConvertsByExtension) {
  labial::testing::TempDir dir;
  WriteFileAtomically(dir / "in.TextGrid", kGood);
  const CommandRun run = Labial("annotation convert '" + (dir / "in.TextGrid").string() +
                                    "' --out '" + (dir / "out.lab").string() + "'",
                                dir);
  ASSERT_EQ(run.status, 0) << run.stderr_text;
  EXPECT_EQ(ReadFile(dir / "out.lab"), "0 1000000 Z\n1000000 2000000 u\n2000000 3000000 #\n");
}

// Issue 16: a .lab in seconds is read in seconds, and the log says so; --lab-units imposes units.
TEST(AnnotationConvert, LabUnitsDecidedFromTheFileOrImposed) {
  labial::testing::TempDir dir;
  WriteFileAtomically(dir / "s.lab", "0 0.1 Z\n0.1 0.3 u\n");
  const auto out = (dir / "s.TextGrid").string();
  const CommandRun run =
      Labial("annotation convert '" + (dir / "s.lab").string() + "' --out '" + out + "'", dir);
  ASSERT_EQ(run.status, 0) << run.stderr_text;
  EXPECT_THAT(run.stderr_text,
              HasSubstr((dir / "s.lab").string() + ": .lab times read in seconds (a time has a "
                                                   "fraction ('0.1')"));
  EXPECT_DOUBLE_EQ(ReadAnnotation(out).xmax, 0.3);

  const CommandRun htk = Labial(
      "annotation convert '" + (dir / "s.lab").string() + "' --out '" + out + "' --lab-units htk",
      dir);
  ASSERT_EQ(htk.status, 0) << htk.stderr_text;
  EXPECT_EQ(htk.stderr_text, "");
  EXPECT_NEAR(ReadAnnotation(out).xmax, 3e-8, 1e-15);

  // Integers only, all small: seconds, said as a warning; HTK units when imposed.
  WriteFileAtomically(dir / "i.lab", "0 1 Z\n1 2 u\n");
  const CommandRun small = Labial("annotation check '" + (dir / "i.lab").string() + "'", dir);
  ASSERT_EQ(small.status, 0) << small.stderr_text;
  EXPECT_THAT(small.stderr_text, HasSubstr("[warning]"));
  EXPECT_THAT(small.stderr_text, HasSubstr("read in seconds (integer times all below 10000"));
  EXPECT_EQ(
      Labial("annotation check '" + (dir / "i.lab").string() + "' --lab-units ms", dir).status, 2);
}

// The French sentences of issue 16, and English and German text.
TEST(Phonemize, OrdinaryTextInThreeLanguages) {
  labial::testing::TempDir dir;
  for (const char* args :
       {"--lang fr --text \"Bonjour, je m'appelle Marie et j'habite à Paris.\"",
        "--lang fr --text \"Il y a des années que je ne l'ai pas vu.\"",
        "--lang en --text \"Hello, I'm John. It's 3.5 dollars, isn't it?\"",
        "--lang de --text \"Guten Tag, ich heiße Jürgen und wohne in München.\""}) {
    const CommandRun run = Labial(std::string("phonemize ") + args, dir);
    EXPECT_EQ(run.status, 0) << args << "\n" << run.stderr_text;
    EXPECT_GT(CountLines(run.stdout_text), 10u) << args;
  }
}

TEST(Phonemize, WritesATextGridAndPrintsToStdout) {
  labial::testing::TempDir dir;
  const CommandRun to_file = Labial(
      "phonemize --lang fr --text 'bonjour' --out '" + (dir / "b.TextGrid").string() + "'", dir);
  ASSERT_EQ(to_file.status, 0) << to_file.stderr_text;
  const Tier tier = ReadPhoneTier(dir / "b.TextGrid");
  std::string labels;
  for (const auto& iv : tier.intervals) {
    if (!iv.label.empty()) labels += iv.label + " ";
  }
  EXPECT_EQ(labels, "b o~ Z u R ");
  const CommandRun to_stdout = Labial("phonemize --lang fr --text 'bonjour'", dir);
  ASSERT_EQ(to_stdout.status, 0);
  EXPECT_THAT(to_stdout.stdout_text, HasSubstr("\tb\n"));
}

TEST(Phonemize, BadUsageExitsWithTwo) {
  labial::testing::TempDir dir;
  EXPECT_EQ(Labial("phonemize --lang fr", dir).status, 2);  // --text is required
  EXPECT_EQ(Labial("phonemize --lang fr --text x --rate 5", dir).status, 2);
}

}  // namespace
}  // namespace labial
