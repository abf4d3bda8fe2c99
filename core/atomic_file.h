#ifndef LABIAL_CORE_ATOMIC_FILE_H_
#define LABIAL_CORE_ATOMIC_FILE_H_

#include <filesystem>
#include <string_view>

namespace labial {

// Writes a file under a temporary name beside its final one and renames it into place on
// Commit(), so that a crash, a full disk or an exception never leaves a half-written file and
// never destroys the previous version. Without Commit() the destructor removes the temporary.
//
//   AtomicFile out(path);
//   WriteHdf5(out.temp_path(), ...);   // any writer that takes a path
//   out.Commit();
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }

  // Flushes the temporary to disk and renames it to the final path. Throws DataError (naming the
  // final path) when the disk is full or the rename fails; the previous file is then intact.
  void Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically (AtomicFile). Creates missing parent directories.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

// Reads a whole file; throws DataError naming the file when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace labial

#endif  // LABIAL_CORE_ATOMIC_FILE_H_
