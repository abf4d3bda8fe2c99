#ifndef LABIAL_CORE_IO_HDF5_H_
#define LABIAL_CORE_IO_HDF5_H_

// A small RAII layer over the HDF5 C API (1.10) for the project's files: track files, reference
// sets, trajectories. It hides <hdf5.h> (identifiers are plain 64-bit integers here), so HDF5 stays
// a PRIVATE dependency of labial_core and every stage can use this header.
//
// Conventions:
// - Every failure throws DataError naming the file, the object path inside it ("/items/apa/params")
//   and what went wrong (the innermost message of HDF5's error stack). HDF5's own printing of its
//   error stack is switched off.
// - Arrays are row-major (C order) on disk, as h5py and numpy expect: an Eigen matrix rows x cols
//   becomes a dataset of shape (rows, cols).
// - Files are byte-for-byte reproducible: object time stamps are off for every group and dataset.
//   Write the same content in the same order and you get the same bytes.
// - Datasets with many rows (long tracks) are chunked along their first dimension and compressed
//   with deflate (DatasetOptions).
// - Strings are UTF-8; string datasets and attributes are variable-length, so h5py reads
//   attributes as `str` and datasets with `.asstr()[...]`. Fixed-length string datasets written by
//   other tools are read too.
// - Debian's libhdf5 is built thread-safe (one global lock): calls from several threads are safe
//   but serialised; do not share one object between threads without your own lock.
//
//   hdf5::FileWriter out(path);                       // writes path.tmp.*, renamed on Commit()
//   hdf5::Group item = out.root().CreateGroup("items").CreateGroup("apa");
//   item.WriteMatrix("params", values);                // Eigen::MatrixXd frames x 4
//   item.Dataset("params").SetAttribute("unit", "mm");
//   out.Commit();
//
//   hdf5::File in = hdf5::File::OpenReadOnly(path);
//   Eigen::MatrixXd values = in.OpenGroup("items/apa").ReadMatrix("params");

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/atomic_file.h"

namespace labial::hdf5 {

// An HDF5 identifier (hid_t is int64_t in HDF5 1.10).
using Id = std::int64_t;

// How datasets are laid out.
struct DatasetOptions {
  // Datasets with at least this many elements are chunked and compressed; smaller ones are
  // contiguous (compression would only add overhead).
  std::size_t compress_min_elements = 4096;
  // Deflate (gzip) level 1..9 for chunked datasets; 0 disables compression (still chunked).
  int deflate_level = 4;
  // Byteshuffle before deflate (better ratios on float tracks).
  bool shuffle = true;
  // Target chunk size in bytes; a chunk holds whole rows (first dimension).
  std::size_t chunk_bytes = 64 * 1024;
  bool Check() const;
};

// An N-dimensional array in row-major order, for shapes Eigen matrices cannot hold (3-D marker
// tracks: frames x markers x 3).
template <typename T>
struct Array {
  std::vector<std::size_t> dims;  // outermost first
  std::vector<T> values;          // product(dims) values, row-major
  std::size_t size() const {
    std::size_t n = 1;
    for (std::size_t d : dims) n *= d;
    return n;
  }
};

class Dataset;
class Group;

// An open HDF5 object (file, group, dataset) with its attributes. Move-only; closes on
// destruction. Objects keep their file open while they live (HDF5 reference counting), so a Group
// may outlive the File object it came from.
class Object {
 public:
  Object() = default;
  Object(Object&& other) noexcept;
  Object& operator=(Object&& other) noexcept;
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  virtual ~Object();

  bool valid() const { return id_ >= 0; }
  Id id() const { return id_; }
  // The file this object lives in, for messages.
  const std::filesystem::path& file_path() const { return file_path_; }
  // The object's path inside the file ("/", "/items/apa", "/items/apa/params").
  const std::string& object_path() const { return object_path_; }

  // Attributes: scalar or 1-D. Writing replaces an attribute of the same name.
  bool HasAttribute(const std::string& name) const;
  void SetAttribute(const std::string& name, double value) const;
  void SetAttribute(const std::string& name, std::int64_t value) const;
  void SetAttribute(const std::string& name, int value) const {
    SetAttribute(name, static_cast<std::int64_t>(value));
  }
  void SetAttribute(const std::string& name, const std::string& value) const;
  void SetAttribute(const std::string& name, const char* value) const {
    SetAttribute(name, std::string(value));
  }
  void SetAttribute(const std::string& name, const std::vector<double>& values) const;
  void SetAttribute(const std::string& name, const std::vector<std::int64_t>& values) const;
  void SetAttribute(const std::string& name, const std::vector<std::string>& values) const;

  // Reading converts any numeric type (HDF5 converts integers to double and back). A scalar
  // attribute reads as a 1-element vector; a 1-element attribute reads as a scalar. Throws
  // DataError when the attribute is missing or has the wrong class (string vs number).
  double ReadDoubleAttribute(const std::string& name) const;
  std::int64_t ReadIntAttribute(const std::string& name) const;
  std::string ReadStringAttribute(const std::string& name) const;
  std::vector<double> ReadDoubleVectorAttribute(const std::string& name) const;
  std::vector<std::int64_t> ReadIntVectorAttribute(const std::string& name) const;
  std::vector<std::string> ReadStringVectorAttribute(const std::string& name) const;
  // Names of all attributes, sorted.
  std::vector<std::string> AttributeNames() const;

  // Throws DataError(file_path(), object_path(), message).
  [[noreturn]] void Fail(const std::string& message) const;

 protected:
  Object(Id id, std::filesystem::path file_path, std::string object_path);
  // The child's object path.
  std::string ChildPath(const std::string& name) const;

  Id id_ = -1;
  std::filesystem::path file_path_;
  std::string object_path_;
};

// A dataset, for its attributes and shape.
class Dataset : public Object {
 public:
  Dataset() = default;
  // Dimensions, outermost first (empty for a scalar dataset).
  std::vector<std::size_t> Shape() const;

 private:
  friend class Group;
  using Object::Object;
};

// A group: children are groups and datasets named by paths relative to it ("a/b").
class Group : public Object {
 public:
  Group() = default;

  // Creates a child group (intermediate groups too). Throws when it exists.
  Group CreateGroup(const std::string& name) const;
  // Opens a child group; throws DataError naming the path when it is missing.
  Group OpenGroup(const std::string& name) const;
  // Opens it, or creates it when missing.
  Group OpenOrCreateGroup(const std::string& name) const;
  // Whether a child (group or dataset) exists at this relative path.
  bool Has(const std::string& name) const;
  bool HasGroup(const std::string& name) const;
  bool HasDataset(const std::string& name) const;
  // Names of the direct children (groups and datasets), sorted by name.
  std::vector<std::string> ChildNames() const;
  // Opens a dataset for attributes and shape; throws when missing.
  Dataset OpenDataset(const std::string& name) const;

  // Writing. Each throws when the name exists. Returns the new dataset (for its attributes).
  // 2-D: rows x cols. An Eigen vector is written as 2-D (n x 1); use the std::vector overloads
  // for 1-D datasets.
  Dataset WriteMatrix(const std::string& name, const Eigen::MatrixXd& values,
                      const DatasetOptions& options = {}) const;
  // float32 and int32 on disk (separate names so that Eigen expressions are not ambiguous).
  Dataset WriteFloatMatrix(const std::string& name, const Eigen::MatrixXf& values,
                           const DatasetOptions& options = {}) const;
  Dataset WriteIntMatrix(const std::string& name, const Eigen::MatrixXi& values,
                         const DatasetOptions& options = {}) const;
  // 1-D.
  Dataset WriteVector(const std::string& name, const std::vector<double>& values,
                      const DatasetOptions& options = {}) const;
  Dataset WriteVector(const std::string& name, const std::vector<float>& values,
                      const DatasetOptions& options = {}) const;
  Dataset WriteVector(const std::string& name, const std::vector<std::int64_t>& values,
                      const DatasetOptions& options = {}) const;
  Dataset WriteVector(const std::string& name, const std::vector<int>& values,
                      const DatasetOptions& options = {}) const;
  // N-D (1, 2, 3 or more dimensions).
  Dataset WriteArray(const std::string& name, const Array<double>& array,
                     const DatasetOptions& options = {}) const;
  Dataset WriteArray(const std::string& name, const Array<float>& array,
                     const DatasetOptions& options = {}) const;
  Dataset WriteArray(const std::string& name, const Array<std::int64_t>& array,
                     const DatasetOptions& options = {}) const;
  // Variable-length UTF-8 strings: a 1-D dataset, or a scalar one.
  Dataset WriteStrings(const std::string& name, const std::vector<std::string>& values) const;
  Dataset WriteString(const std::string& name, const std::string& value) const;

  // Reading converts the stored numeric type. Throws DataError when missing or when the rank does
  // not fit: ReadMatrix takes 1-D (as n x 1) or 2-D; ReadVector takes 1-D, or 2-D with one column
  // or one row; ReadArray takes any rank.
  Eigen::MatrixXd ReadMatrix(const std::string& name) const;
  Eigen::MatrixXi ReadIntMatrix(const std::string& name) const;
  std::vector<double> ReadVector(const std::string& name) const;
  std::vector<std::int64_t> ReadIntVector(const std::string& name) const;
  Array<double> ReadArray(const std::string& name) const;
  // Variable- or fixed-length strings; a scalar dataset reads as one string.
  std::vector<std::string> ReadStrings(const std::string& name) const;
  std::string ReadString(const std::string& name) const;

 protected:
  friend class File;
  using Object::Object;
};

// An HDF5 file; the object itself is its root group "/".
class File : public Group {
 public:
  File() = default;
  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  ~File() override;

  // Creates (truncates) a file. Prefer FileWriter, which writes atomically.
  static File Create(const std::filesystem::path& path);
  // Opens an existing file for reading. Throws DataError naming the file when it is missing or is
  // not HDF5.
  static File OpenReadOnly(const std::filesystem::path& path);

  // Flushes and closes, reporting errors (the destructor closes silently).
  void Close();

 private:
  friend class FileWriter;
  File(Id file_id, Id root_id, std::filesystem::path path);
  // Creates `path`, naming `shown` in messages; strong close closes every object with the file.
  static File CreateShown(const std::filesystem::path& path, const std::filesystem::path& shown,
                          bool strong_close);
  void Close_noexcept();
  Id file_id_ = -1;
};

// A new HDF5 file written under a temporary name beside `path` and renamed into place by
// Commit(); without Commit() (an exception, a crash) the temporary is removed and an existing file
// at `path` stays as it was.
class FileWriter {
 public:
  explicit FileWriter(std::filesystem::path path);
  ~FileWriter();
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  // The root group of the new file. Valid until Commit().
  const Group& root() const { return file_; }
  const std::filesystem::path& path() const { return atomic_.final_path(); }
  // Closes the file and renames it into place. Groups and datasets obtained from root() become
  // invalid (the file is closed with HDF5's strong close degree).
  void Commit();

 private:
  AtomicFile atomic_;
  File file_;
};

// Whether `path` starts with the HDF5 signature (at offset 0; files with user blocks are not
// recognised).
bool IsHdf5File(const std::filesystem::path& path);

}  // namespace labial::hdf5

#endif  // LABIAL_CORE_IO_HDF5_H_
