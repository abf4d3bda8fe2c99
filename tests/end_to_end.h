#ifndef LABIAL_TESTS_END_TO_END_H_
#define LABIAL_TESTS_END_TO_END_H_

// Helpers of the end-to-end tests: the built `labial` program run on simulated corpora that the
// tests then break on purpose, and checks that a failed run lost nothing.

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/testing/testing.h"

namespace labial::e2e {

namespace fs = std::filesystem;

struct Result {
  int code = -1;       // exit status (-1: killed by a signal)
  std::string output;  // stdout and stderr
};

// Runs `labial ARGS` (a shell command line; quote paths with Quote()).
Result Labial(const std::string& args);

// 'text' quoted for the shell.
std::string Quote(const fs::path& path);

// `labial simulate --preset tiny --seed SEED --no-render --out DIR`: 8 items recorded as tracks
// (DIR/truth/<id>.h5), annotations DIR/ann/<id>.TextGrid, DIR/manifest.yaml with checksums.
void SimulateTracksCorpus(const fs::path& dir, int seed = 1);

// Edits a file of a corpus (`edit` changes it in place) and replaces its SHA-256 in the corpus's
// manifest.yaml, so that the manifest still loads and only the edit is tested.
void EditCorpusFile(const fs::path& corpus, const fs::path& relative,
                    const std::function<void(const fs::path&)>& edit);

// Replaces every occurrence of `from` by `to` in a text file.
void ReplaceInFile(const fs::path& file, const std::string& from, const std::string& to);

// SHA-256 of every regular file under `dir`, by path relative to it.
std::map<std::string, std::string> Snapshot(const fs::path& dir);

// Files under `dir` that an atomic write leaves while in progress (NAME.tmp.PID.N).
std::vector<fs::path> Temporaries(const fs::path& dir);

// Number of item stamps (DIR/items/<id>.stamp.json) of a run folder.
int CountItemStamps(const fs::path& run_dir);

}  // namespace labial::e2e

#endif  // LABIAL_TESTS_END_TO_END_H_
