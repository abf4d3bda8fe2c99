#ifndef LABIAL_PIPELINE_STAMP_H_
#define LABIAL_PIPELINE_STAMP_H_

// Resumable results. Every result the main job keeps (an item's tracks and parameters, the
// reference set, the evaluation) sits beside a stamp: the fingerprint of everything that produced
// it (inputs, options, tool version). A result is reused only when its stamp matches the
// fingerprint of the current run and every file it names exists; otherwise it is redone. Results
// are written atomically first and the stamp last, so a run killed half-way leaves either a
// complete, stamped result or one that the next run redoes.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/fingerprint.h"

namespace labial::pipeline {

// The fingerprint of a result: core/io/fingerprint.h's, the one every stored result carries.
using ::labial::Fingerprint;

// The stamp file of a result: JSON {"fingerprint": ..., "outputs": [...], "summary": {...}}.
struct Stamp {
  std::string fingerprint;
  std::vector<std::filesystem::path> outputs;  // relative to the stamp's folder
  std::string summary_json = "{}";             // free-form JSON object saved with the result
};

// True when `stamp_path` exists, parses, carries `fingerprint`, and all its outputs exist.
bool StampIsCurrent(const std::filesystem::path& stamp_path, const std::string& fingerprint);

// Reads a stamp; throws DataError naming the file when it is not a stamp.
Stamp ReadStamp(const std::filesystem::path& stamp_path);

// Writes the stamp atomically (after its outputs were committed).
void WriteStamp(const std::filesystem::path& stamp_path, const Stamp& stamp);

// A folder of results written as a whole: its files go to path() (DIR.tmp.PID.N beside DIR, the
// name a later run recognises as left over and removes), and Commit() replaces DIR with it. Without
// Commit() (an exception, a full disk) the destructor removes it and DIR stays as it was.
class StagingDir {
 public:
  explicit StagingDir(std::filesystem::path final_dir);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  // Throws DataError naming the folder when it cannot be put in place.
  void Commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

// The shard (0-based) an item belongs to among `count` shards: a stable hash of its id, so the
// same item always goes to the same shard whatever the manifest's order.
int ShardOfItem(std::string_view item_id, int count);

// Parses "I/N" (1-based I, as schedulers number array tasks: 1/4 ... 4/4) into a 0-based index
// and a count. Throws UsageError on anything else.
void ParseShard(std::string_view text, int* index, int* count);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_STAMP_H_
