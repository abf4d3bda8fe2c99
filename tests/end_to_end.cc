#include "tests/end_to_end.h"

#include <regex>

#include "core/atomic_file.h"
#include "core/io/sha256.h"
#include "core/testing/testing.h"

namespace labial::e2e {

std::string Quote(const fs::path& path) {
  std::string out = "'";
  for (const char c : path.string()) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

Result Labial(const std::string& args) {
  Result result;
  result.code = testing::RunCommand(Quote(testing::LabialProgram()) + " " + args, &result.output);
  return result;
}

void SimulateTracksCorpus(const fs::path& dir, int seed) {
  const Result r = Labial("simulate --preset tiny --no-render --seed " + std::to_string(seed) +
                          " --out " + Quote(dir));
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir / "manifest.yaml")) << r.output;
}

void ReplaceInFile(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = ReadFile(file);
  std::size_t count = 0;
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
    ++count;
  }
  ASSERT_GT(count, 0u) << "'" << from << "' not found in " << file;
  WriteFileAtomically(file, text);
}

void EditCorpusFile(const fs::path& corpus, const fs::path& relative,
                    const std::function<void(const fs::path&)>& edit) {
  const fs::path file = corpus / relative;
  const std::string before = Sha256OfFile(file);
  edit(file);
  const std::string after = Sha256OfFile(file);
  ASSERT_NE(before, after) << "the edit did not change " << file;
  ReplaceInFile(corpus / "manifest.yaml", before, after);
}

std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      out[fs::relative(entry.path(), dir).string()] = Sha256OfFile(entry.path());
    }
  }
  return out;
}

std::vector<fs::path> Temporaries(const fs::path& dir) {
  static const std::regex temporary(R"(.*\.tmp\.[0-9]+\.(?:[0-9a-f]+|old))");
  std::vector<fs::path> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (std::regex_match(entry.path().filename().string(), temporary)) out.push_back(entry.path());
  }
  return out;
}

int CountItemStamps(const fs::path& run_dir) {
  int n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(run_dir / "items", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() > 11 && name.compare(name.size() - 11, 11, ".stamp.json") == 0) ++n;
  }
  return n;
}

}  // namespace labial::e2e
