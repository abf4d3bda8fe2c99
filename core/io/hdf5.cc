#include "core/io/hdf5.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>
#include <type_traits>
#include <utility>

#include <hdf5.h>

#include "core/error.h"

namespace labial::hdf5 {

static_assert(std::is_same_v<Id, hid_t>, "hid_t must be int64_t (HDF5 >= 1.10)");

namespace {

// HDF5 prints its error stack to stderr unless told not to; the setting is per thread in
// thread-safe builds, so every entry point calls this.
void Silence() {
  thread_local bool silenced = false;
  if (!silenced) {
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    silenced = true;
  }
}

// One line of an HDF5 error description: the system's message where HDF5 quotes it (its
// low-level write errors list time, file name, descriptor, errno, "error message = '...'", buffer
// and sizes over several lines), otherwise the description with its whitespace collapsed.
std::string OneLine(const char* desc) {
  std::string d = desc;
  const std::string key = "error message = '";
  const std::size_t k = d.find(key);
  if (k != std::string::npos) {
    const std::size_t end = d.find('\'', k + key.size());
    if (end != std::string::npos) {
      const std::size_t head = d.find_first_of(":,");
      return d.substr(0, std::min(head, k)) + ": " + d.substr(k + key.size(), end - k - key.size());
    }
  }
  std::string out;
  for (char c : d) {
    const bool space = c == '\n' || c == '\r' || c == '\t' || c == ' ';
    if (space && (out.empty() || out.back() == ' ')) continue;
    out += space ? ' ' : c;
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

herr_t CollectError(unsigned n, const H5E_error2_t* error, void* data) {
  auto* messages = static_cast<std::vector<std::string>*>(data);
  if (error->desc != nullptr && error->desc[0] != '\0') messages->push_back(OneLine(error->desc));
  (void)n;
  return 0;
}

// The outermost and innermost descriptions of the current error stack, then clears it.
std::string StackMessage() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, CollectError, &messages);
  H5Eclear2(H5E_DEFAULT);
  if (messages.empty()) return "HDF5 error";
  if (messages.size() == 1) return messages.front();
  return messages.front() + " (" + messages.back() + ")";
}

// Closes any HDF5 identifier by its kind.
void CloseId(hid_t id) {
  if (id < 0) return;
  switch (H5Iget_type(id)) {
    case H5I_FILE:
      H5Fclose(id);
      break;
    case H5I_GROUP:
      H5Gclose(id);
      break;
    case H5I_DATASET:
      H5Dclose(id);
      break;
    case H5I_DATASPACE:
      H5Sclose(id);
      break;
    case H5I_DATATYPE:
      H5Tclose(id);
      break;
    case H5I_ATTR:
      H5Aclose(id);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id);
      break;
    default:
      break;
  }
  H5Eclear2(H5E_DEFAULT);
}

// A temporary identifier (dataspace, type, property list, attribute) closed at scope end.
class Scoped {
 public:
  explicit Scoped(hid_t id = -1) : id_(id) {}
  ~Scoped() { CloseId(id_); }
  Scoped(const Scoped&) = delete;
  Scoped& operator=(const Scoped&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
};

hid_t ObjectCreateList(hid_t property_class) {
  hid_t plist = H5Pcreate(property_class);
  H5Pset_obj_track_times(plist, false);
  return plist;
}

hid_t LinkCreateList() {
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  H5Pset_char_encoding(lcpl, H5T_CSET_UTF8);
  return lcpl;
}

hid_t Utf8VlenStringType() {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

template <typename T>
struct TypeOf;
template <>
struct TypeOf<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <>
struct TypeOf<float> {
  static hid_t mem() { return H5T_NATIVE_FLOAT; }
  static hid_t file() { return H5T_IEEE_F32LE; }
};
template <>
struct TypeOf<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};
template <>
struct TypeOf<int> {
  static hid_t mem() { return H5T_NATIVE_INT; }
  static hid_t file() { return H5T_STD_I32LE; }
};

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string current;
  for (char c : path) {
    if (c == '/') {
      if (!current.empty()) parts.push_back(std::move(current));
      current.clear();
    } else {
      current += c;
    }
  }
  if (!current.empty()) parts.push_back(std::move(current));
  return parts;
}

bool IsNumericClass(H5T_class_t type_class) {
  return type_class == H5T_INTEGER || type_class == H5T_FLOAT;
}

std::vector<std::string> ReadStringBuffer(hid_t object, bool is_attribute, hid_t file_type,
                                          hid_t space, std::size_t count, const Object& where,
                                          const std::string& what) {
  std::vector<std::string> out;
  out.reserve(count);
  if (count == 0) return out;
  if (H5Tis_variable_str(file_type) > 0) {
    Scoped mem_type(Utf8VlenStringType());
    std::vector<char*> buffer(count, nullptr);
    const herr_t rc = is_attribute ? H5Aread(object, mem_type.get(), buffer.data())
                                   : H5Dread(object, mem_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                             buffer.data());
    if (rc < 0) where.Fail("cannot read " + what + ": " + StackMessage());
    for (char* s : buffer) out.emplace_back(s == nullptr ? "" : s);
    H5Dvlen_reclaim(mem_type.get(), space, H5P_DEFAULT, buffer.data());
    return out;
  }
  const std::size_t size = H5Tget_size(file_type);
  if (size == 0) where.Fail("cannot read " + what + ": string size 0");
  Scoped mem_type(H5Tcopy(H5T_C_S1));
  H5Tset_size(mem_type.get(), size);
  const H5T_str_t pad = H5Tget_strpad(file_type);
  H5Tset_strpad(mem_type.get(), pad == H5T_STR_SPACEPAD ? H5T_STR_SPACEPAD : H5T_STR_NULLPAD);
  std::vector<char> buffer(size * count, '\0');
  const herr_t rc =
      is_attribute ? H5Aread(object, mem_type.get(), buffer.data())
                   : H5Dread(object, mem_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data());
  if (rc < 0) where.Fail("cannot read " + what + ": " + StackMessage());
  for (std::size_t i = 0; i < count; ++i) {
    const char* begin = buffer.data() + i * size;
    std::size_t length = strnlen(begin, size);
    if (pad == H5T_STR_SPACEPAD) {
      while (length > 0 && begin[length - 1] == ' ') --length;
    }
    out.emplace_back(begin, length);
  }
  return out;
}

std::vector<std::size_t> SpaceDims(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank <= 0) return {};
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return std::vector<std::size_t>(dims.begin(), dims.end());
}

std::size_t Product(const std::vector<std::size_t>& dims) {
  std::size_t n = 1;
  for (std::size_t d : dims) n *= d;
  return n;
}

}  // namespace

bool DatasetOptions::Check() const {
  return deflate_level >= 0 && deflate_level <= 9 && chunk_bytes >= 64;
}

// ---------------------------------------------------------------- Object

Object::Object(Id id, std::filesystem::path file_path, std::string object_path)
    : id_(id), file_path_(std::move(file_path)), object_path_(std::move(object_path)) {}

Object::Object(Object&& other) noexcept
    : id_(std::exchange(other.id_, -1)),
      file_path_(std::move(other.file_path_)),
      object_path_(std::move(other.object_path_)) {}

Object& Object::operator=(Object&& other) noexcept {
  if (this != &other) {
    Silence();
    CloseId(id_);
    id_ = std::exchange(other.id_, -1);
    file_path_ = std::move(other.file_path_);
    object_path_ = std::move(other.object_path_);
  }
  return *this;
}

Object::~Object() {
  Silence();
  CloseId(id_);
}

void Object::Fail(const std::string& message) const {
  throw DataError(file_path_, object_path_, message);
}

std::string Object::ChildPath(const std::string& name) const {
  if (!name.empty() && name.front() == '/') return name;
  if (object_path_.empty() || object_path_ == "/") return "/" + name;
  return object_path_ + "/" + name;
}

bool Object::HasAttribute(const std::string& name) const {
  Silence();
  const htri_t exists = H5Aexists(id_, name.c_str());
  if (exists < 0) Fail("cannot look up attribute '" + name + "': " + StackMessage());
  return exists > 0;
}

namespace {

// Creates (replacing) an attribute and writes `data` of `mem_type`.
void WriteAttribute(const Object& object, const std::string& name, hid_t file_type, hid_t mem_type,
                    hid_t space, const void* data) {
  Silence();
  if (H5Aexists(object.id(), name.c_str()) > 0) H5Adelete(object.id(), name.c_str());
  Scoped acpl(H5Pcreate(H5P_ATTRIBUTE_CREATE));
  H5Pset_char_encoding(acpl.get(), H5T_CSET_UTF8);
  Scoped attr(H5Acreate2(object.id(), name.c_str(), file_type, space, acpl.get(), H5P_DEFAULT));
  if (!attr.ok()) object.Fail("cannot create attribute '" + name + "': " + StackMessage());
  if (H5Sget_simple_extent_npoints(space) == 0) return;  // an empty vector: nothing to write
  if (H5Awrite(attr.get(), mem_type, data) < 0) {
    object.Fail("cannot write attribute '" + name + "': " + StackMessage());
  }
}

hid_t VectorSpace(std::size_t n) {
  const hsize_t dims[1] = {static_cast<hsize_t>(n)};
  return H5Screate_simple(1, dims, nullptr);
}

struct OpenAttribute {
  Scoped attr;
  Scoped type;
  Scoped space;
  std::size_t count = 0;
  H5T_class_t type_class = H5T_NO_CLASS;
};

void Open(const Object& object, const std::string& name, OpenAttribute* out) {
  Silence();
  if (H5Aexists(object.id(), name.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    object.Fail("missing attribute '" + name + "'");
  }
  new (&out->attr) Scoped(H5Aopen(object.id(), name.c_str(), H5P_DEFAULT));
  if (!out->attr.ok()) object.Fail("cannot open attribute '" + name + "': " + StackMessage());
  new (&out->type) Scoped(H5Aget_type(out->attr.get()));
  new (&out->space) Scoped(H5Aget_space(out->attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(out->space.get());
  out->count = n < 0 ? 0 : static_cast<std::size_t>(n);
  if (H5Sget_simple_extent_type(out->space.get()) == H5S_NULL) out->count = 0;
  out->type_class = H5Tget_class(out->type.get());
}

template <typename T>
std::vector<T> ReadNumericAttribute(const Object& object, const std::string& name) {
  OpenAttribute a;
  Open(object, name, &a);
  if (!IsNumericClass(a.type_class)) object.Fail("attribute '" + name + "' is not numeric");
  std::vector<T> values(a.count);
  if (a.count > 0 && H5Aread(a.attr.get(), TypeOf<T>::mem(), values.data()) < 0) {
    object.Fail("cannot read attribute '" + name + "': " + StackMessage());
  }
  return values;
}

}  // namespace

void Object::SetAttribute(const std::string& name, double value) const {
  Scoped space(H5Screate(H5S_SCALAR));
  WriteAttribute(*this, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), &value);
}

void Object::SetAttribute(const std::string& name, std::int64_t value) const {
  Scoped space(H5Screate(H5S_SCALAR));
  WriteAttribute(*this, name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(), &value);
}

void Object::SetAttribute(const std::string& name, const std::string& value) const {
  Scoped space(H5Screate(H5S_SCALAR));
  Scoped type(Utf8VlenStringType());
  const char* data = value.c_str();
  WriteAttribute(*this, name, type.get(), type.get(), space.get(), &data);
}

void Object::SetAttribute(const std::string& name, const std::vector<double>& values) const {
  Scoped space(VectorSpace(values.size()));
  WriteAttribute(*this, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), values.data());
}

void Object::SetAttribute(const std::string& name, const std::vector<std::int64_t>& values) const {
  Scoped space(VectorSpace(values.size()));
  WriteAttribute(*this, name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(), values.data());
}

void Object::SetAttribute(const std::string& name, const std::vector<std::string>& values) const {
  Scoped space(VectorSpace(values.size()));
  Scoped type(Utf8VlenStringType());
  std::vector<const char*> data;
  data.reserve(values.size());
  for (const std::string& v : values) data.push_back(v.c_str());
  WriteAttribute(*this, name, type.get(), type.get(), space.get(), data.data());
}

double Object::ReadDoubleAttribute(const std::string& name) const {
  const std::vector<double> values = ReadNumericAttribute<double>(*this, name);
  if (values.size() != 1) {
    Fail("attribute '" + name + "' has " + std::to_string(values.size()) + " values, expected one");
  }
  return values[0];
}

std::int64_t Object::ReadIntAttribute(const std::string& name) const {
  const std::vector<std::int64_t> values = ReadNumericAttribute<std::int64_t>(*this, name);
  if (values.size() != 1) {
    Fail("attribute '" + name + "' has " + std::to_string(values.size()) + " values, expected one");
  }
  return values[0];
}

std::vector<double> Object::ReadDoubleVectorAttribute(const std::string& name) const {
  return ReadNumericAttribute<double>(*this, name);
}

std::vector<std::int64_t> Object::ReadIntVectorAttribute(const std::string& name) const {
  return ReadNumericAttribute<std::int64_t>(*this, name);
}

std::vector<std::string> Object::ReadStringVectorAttribute(const std::string& name) const {
  OpenAttribute a;
  Open(*this, name, &a);
  if (a.type_class != H5T_STRING) Fail("attribute '" + name + "' is not a string");
  return ReadStringBuffer(a.attr.get(), true, a.type.get(), a.space.get(), a.count, *this,
                          "attribute '" + name + "'");
}

std::string Object::ReadStringAttribute(const std::string& name) const {
  const std::vector<std::string> values = ReadStringVectorAttribute(name);
  if (values.size() != 1) {
    Fail("attribute '" + name + "' has " + std::to_string(values.size()) +
         " strings, expected one");
  }
  return values[0];
}

namespace {
herr_t CollectAttributeName(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
herr_t CollectLinkName(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> Object::AttributeNames() const {
  Silence();
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Aiterate2(id_, H5_INDEX_NAME, H5_ITER_INC, &index, CollectAttributeName, &names) < 0) {
    Fail("cannot list attributes: " + StackMessage());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// ---------------------------------------------------------------- Dataset

std::vector<std::size_t> Dataset::Shape() const {
  Silence();
  Scoped space(H5Dget_space(id_));
  if (!space.ok()) Fail("cannot read the shape: " + StackMessage());
  return SpaceDims(space.get());
}

// ---------------------------------------------------------------- Group

bool Group::Has(const std::string& name) const {
  Silence();
  const std::vector<std::string> parts = SplitPath(name);
  if (parts.empty()) return true;
  std::string prefix = (!name.empty() && name.front() == '/') ? "/" : "";
  for (const std::string& part : parts) {
    prefix += part;
    const htri_t exists = H5Lexists(id_, prefix.c_str(), H5P_DEFAULT);
    if (exists <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    prefix += "/";
  }
  return true;
}

namespace {
H5I_type_t ChildType(hid_t group, const std::string& name) {
  Scoped object(H5Oopen(group, name.c_str(), H5P_DEFAULT));
  if (!object.ok()) {
    H5Eclear2(H5E_DEFAULT);
    return H5I_BADID;
  }
  return H5Iget_type(object.get());
}
}  // namespace

bool Group::HasGroup(const std::string& name) const {
  return Has(name) && ChildType(id_, name) == H5I_GROUP;
}

bool Group::HasDataset(const std::string& name) const {
  return Has(name) && ChildType(id_, name) == H5I_DATASET;
}

Group Group::CreateGroup(const std::string& name) const {
  Silence();
  if (Has(name)) throw DataError(file_path_, ChildPath(name), "already exists");
  Scoped lcpl(LinkCreateList());
  Scoped gcpl(ObjectCreateList(H5P_GROUP_CREATE));
  const hid_t id = H5Gcreate2(id_, name.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT);
  if (id < 0) {
    throw DataError(file_path_, ChildPath(name), "cannot create group: " + StackMessage());
  }
  return Group(id, file_path_, ChildPath(name));
}

Group Group::OpenGroup(const std::string& name) const {
  Silence();
  if (!Has(name)) throw DataError(file_path_, ChildPath(name), "no such group");
  const hid_t id = H5Gopen2(id_, name.c_str(), H5P_DEFAULT);
  if (id < 0) {
    throw DataError(file_path_, ChildPath(name), "is not a group: " + StackMessage());
  }
  return Group(id, file_path_, ChildPath(name));
}

Group Group::OpenOrCreateGroup(const std::string& name) const {
  return Has(name) ? OpenGroup(name) : CreateGroup(name);
}

std::vector<std::string> Group::ChildNames() const {
  Silence();
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Literate(id_, H5_INDEX_NAME, H5_ITER_INC, &index, CollectLinkName, &names) < 0) {
    Fail("cannot list the children: " + StackMessage());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Dataset Group::OpenDataset(const std::string& name) const {
  Silence();
  if (!Has(name)) throw DataError(file_path_, ChildPath(name), "no such dataset");
  const hid_t id = H5Dopen2(id_, name.c_str(), H5P_DEFAULT);
  if (id < 0) {
    throw DataError(file_path_, ChildPath(name), "is not a dataset: " + StackMessage());
  }
  return Dataset(id, file_path_, ChildPath(name));
}

namespace {

// Creates and writes a dataset; returns its open identifier (the caller owns it).
template <typename T>
hid_t WriteNumeric(const Group& group, const std::string& name, const std::string& path,
                   const std::vector<std::size_t>& dims, const T* data,
                   const DatasetOptions& options) {
  Silence();
  if (group.Has(name)) throw DataError(group.file_path(), path, "already exists");
  if (!options.Check()) throw DataError(group.file_path(), path, "invalid DatasetOptions");
  std::vector<hsize_t> hdims(dims.begin(), dims.end());
  Scoped space(H5Screate_simple(static_cast<int>(hdims.size()), hdims.data(), nullptr));
  Scoped lcpl(LinkCreateList());
  Scoped dcpl(ObjectCreateList(H5P_DATASET_CREATE));
  const std::size_t elements = Product(dims);
  if (!dims.empty() && dims[0] > 0 && elements > 0 && elements >= options.compress_min_elements) {
    const std::size_t row_elements = elements / dims[0];
    const std::size_t row_bytes = std::max<std::size_t>(1, row_elements * sizeof(T));
    const std::size_t rows = std::clamp<std::size_t>(options.chunk_bytes / row_bytes, 1, dims[0]);
    std::vector<hsize_t> chunk = hdims;
    chunk[0] = rows;
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    if (options.deflate_level > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
      if (options.shuffle) H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate_level));
    }
  }
  const hid_t id = H5Dcreate2(group.id(), name.c_str(), TypeOf<T>::file(), space.get(), lcpl.get(),
                              dcpl.get(), H5P_DEFAULT);
  if (id < 0) throw DataError(group.file_path(), path, "cannot create: " + StackMessage());
  if (elements > 0 && H5Dwrite(id, TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    const std::string message = StackMessage();
    H5Dclose(id);
    throw DataError(group.file_path(), path, "cannot write: " + message);
  }
  return id;
}

template <typename T>
Array<T> ReadNumeric(const Group& group, const std::string& name, const std::string& path) {
  Silence();
  if (!group.HasDataset(name)) throw DataError(group.file_path(), path, "no such dataset");
  Scoped dataset(H5Dopen2(group.id(), name.c_str(), H5P_DEFAULT));
  if (!dataset.ok()) throw DataError(group.file_path(), path, "cannot open: " + StackMessage());
  Scoped type(H5Dget_type(dataset.get()));
  if (!IsNumericClass(H5Tget_class(type.get()))) {
    throw DataError(group.file_path(), path, "is not a numeric dataset");
  }
  Scoped space(H5Dget_space(dataset.get()));
  Array<T> array;
  array.dims = SpaceDims(space.get());
  array.values.resize(array.size());
  if (!array.values.empty() && H5Dread(dataset.get(), TypeOf<T>::mem(), H5S_ALL, H5S_ALL,
                                       H5P_DEFAULT, array.values.data()) < 0) {
    throw DataError(group.file_path(), path, "cannot read: " + StackMessage());
  }
  return array;
}

template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> ToMatrix(const Array<Scalar>& array,
                                                               const Group& group,
                                                               const std::string& path) {
  using RowMajor = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Index rows = 0, cols = 0;
  if (array.dims.size() == 1) {
    rows = static_cast<Eigen::Index>(array.dims[0]);
    cols = 1;
  } else if (array.dims.size() == 2) {
    rows = static_cast<Eigen::Index>(array.dims[0]);
    cols = static_cast<Eigen::Index>(array.dims[1]);
  } else {
    throw DataError(group.file_path(), path,
                    "has " + std::to_string(array.dims.size()) + " dimensions, expected 1 or 2");
  }
  return Eigen::Map<const RowMajor>(array.values.data(), rows, cols);
}

}  // namespace

Dataset Group::WriteMatrix(const std::string& name, const Eigen::MatrixXd& values,
                           const DatasetOptions& options) const {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = values;
  return Dataset(WriteNumeric<double>(*this, name, ChildPath(name),
                                      {static_cast<std::size_t>(values.rows()),
                                       static_cast<std::size_t>(values.cols())},
                                      row_major.data(), options),
                 file_path_, ChildPath(name));
}

Dataset Group::WriteFloatMatrix(const std::string& name, const Eigen::MatrixXf& values,
                                const DatasetOptions& options) const {
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = values;
  return Dataset(WriteNumeric<float>(*this, name, ChildPath(name),
                                     {static_cast<std::size_t>(values.rows()),
                                      static_cast<std::size_t>(values.cols())},
                                     row_major.data(), options),
                 file_path_, ChildPath(name));
}

Dataset Group::WriteIntMatrix(const std::string& name, const Eigen::MatrixXi& values,
                              const DatasetOptions& options) const {
  const Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = values;
  return Dataset(WriteNumeric<int>(*this, name, ChildPath(name),
                                   {static_cast<std::size_t>(values.rows()),
                                    static_cast<std::size_t>(values.cols())},
                                   row_major.data(), options),
                 file_path_, ChildPath(name));
}

Dataset Group::WriteVector(const std::string& name, const std::vector<double>& values,
                           const DatasetOptions& options) const {
  return Dataset(
      WriteNumeric<double>(*this, name, ChildPath(name), {values.size()}, values.data(), options),
      file_path_, ChildPath(name));
}

Dataset Group::WriteVector(const std::string& name, const std::vector<float>& values,
                           const DatasetOptions& options) const {
  return Dataset(
      WriteNumeric<float>(*this, name, ChildPath(name), {values.size()}, values.data(), options),
      file_path_, ChildPath(name));
}

Dataset Group::WriteVector(const std::string& name, const std::vector<std::int64_t>& values,
                           const DatasetOptions& options) const {
  return Dataset(WriteNumeric<std::int64_t>(*this, name, ChildPath(name), {values.size()},
                                            values.data(), options),
                 file_path_, ChildPath(name));
}

Dataset Group::WriteVector(const std::string& name, const std::vector<int>& values,
                           const DatasetOptions& options) const {
  return Dataset(
      WriteNumeric<int>(*this, name, ChildPath(name), {values.size()}, values.data(), options),
      file_path_, ChildPath(name));
}

namespace {
template <typename T>
void CheckArray(const Group& group, const std::string& path, const Array<T>& array) {
  if (array.dims.empty()) throw DataError(group.file_path(), path, "array without dimensions");
  if (array.size() != array.values.size()) {
    throw DataError(group.file_path(), path,
                    "array has " + std::to_string(array.values.size()) + " values for a shape of " +
                        std::to_string(array.size()));
  }
}
}  // namespace

Dataset Group::WriteArray(const std::string& name, const Array<double>& array,
                          const DatasetOptions& options) const {
  CheckArray(*this, ChildPath(name), array);
  return Dataset(
      WriteNumeric<double>(*this, name, ChildPath(name), array.dims, array.values.data(), options),
      file_path_, ChildPath(name));
}

Dataset Group::WriteArray(const std::string& name, const Array<float>& array,
                          const DatasetOptions& options) const {
  CheckArray(*this, ChildPath(name), array);
  return Dataset(
      WriteNumeric<float>(*this, name, ChildPath(name), array.dims, array.values.data(), options),
      file_path_, ChildPath(name));
}

Dataset Group::WriteArray(const std::string& name, const Array<std::int64_t>& array,
                          const DatasetOptions& options) const {
  CheckArray(*this, ChildPath(name), array);
  return Dataset(WriteNumeric<std::int64_t>(*this, name, ChildPath(name), array.dims,
                                            array.values.data(), options),
                 file_path_, ChildPath(name));
}

namespace {
hid_t WriteStringData(const Group& group, const std::string& name, const std::string& path,
                      const std::vector<std::string>& values, bool scalar) {
  Silence();
  if (group.Has(name)) throw DataError(group.file_path(), path, "already exists");
  Scoped space(scalar ? H5Screate(H5S_SCALAR) : VectorSpace(values.size()));
  Scoped type(Utf8VlenStringType());
  Scoped lcpl(LinkCreateList());
  Scoped dcpl(ObjectCreateList(H5P_DATASET_CREATE));
  const hid_t id = H5Dcreate2(group.id(), name.c_str(), type.get(), space.get(), lcpl.get(),
                              dcpl.get(), H5P_DEFAULT);
  if (id < 0) throw DataError(group.file_path(), path, "cannot create: " + StackMessage());
  std::vector<const char*> data;
  data.reserve(values.size());
  for (const std::string& v : values) data.push_back(v.c_str());
  if (!data.empty() && H5Dwrite(id, type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
    const std::string message = StackMessage();
    H5Dclose(id);
    throw DataError(group.file_path(), path, "cannot write: " + message);
  }
  return id;
}
}  // namespace

Dataset Group::WriteStrings(const std::string& name, const std::vector<std::string>& values) const {
  return Dataset(WriteStringData(*this, name, ChildPath(name), values, false), file_path_,
                 ChildPath(name));
}

Dataset Group::WriteString(const std::string& name, const std::string& value) const {
  return Dataset(WriteStringData(*this, name, ChildPath(name), {value}, true), file_path_,
                 ChildPath(name));
}

Eigen::MatrixXd Group::ReadMatrix(const std::string& name) const {
  return ToMatrix(ReadNumeric<double>(*this, name, ChildPath(name)), *this, ChildPath(name));
}

Eigen::MatrixXi Group::ReadIntMatrix(const std::string& name) const {
  return ToMatrix(ReadNumeric<int>(*this, name, ChildPath(name)), *this, ChildPath(name));
}

namespace {
template <typename T>
std::vector<T> ToVector(Array<T> array, const Group& group, const std::string& path) {
  const bool ok = array.dims.size() == 1 ||
                  (array.dims.size() == 2 && (array.dims[0] == 1 || array.dims[1] == 1));
  if (!ok) {
    throw DataError(group.file_path(), path, "is not a vector (1-D, or 2-D with one column)");
  }
  return std::move(array.values);
}
}  // namespace

std::vector<double> Group::ReadVector(const std::string& name) const {
  return ToVector(ReadNumeric<double>(*this, name, ChildPath(name)), *this, ChildPath(name));
}

std::vector<std::int64_t> Group::ReadIntVector(const std::string& name) const {
  return ToVector(ReadNumeric<std::int64_t>(*this, name, ChildPath(name)), *this, ChildPath(name));
}

Array<double> Group::ReadArray(const std::string& name) const {
  return ReadNumeric<double>(*this, name, ChildPath(name));
}

std::vector<std::string> Group::ReadStrings(const std::string& name) const {
  Silence();
  const std::string path = ChildPath(name);
  if (!HasDataset(name)) throw DataError(file_path_, path, "no such dataset");
  Scoped dataset(H5Dopen2(id_, name.c_str(), H5P_DEFAULT));
  if (!dataset.ok()) throw DataError(file_path_, path, "cannot open: " + StackMessage());
  Scoped type(H5Dget_type(dataset.get()));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw DataError(file_path_, path, "is not a string dataset");
  }
  Scoped space(H5Dget_space(dataset.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  return ReadStringBuffer(dataset.get(), false, type.get(), space.get(),
                          n < 0 ? 0 : static_cast<std::size_t>(n), *this, "dataset " + path);
}

std::string Group::ReadString(const std::string& name) const {
  const std::vector<std::string> values = ReadStrings(name);
  if (values.size() != 1) {
    throw DataError(file_path_, ChildPath(name),
                    "holds " + std::to_string(values.size()) + " strings, expected one");
  }
  return values[0];
}

// ---------------------------------------------------------------- File

File::File(Id file_id, Id root_id, std::filesystem::path path)
    : Group(root_id, std::move(path), "/"), file_id_(file_id) {}

File::File(File&& other) noexcept
    : Group(std::move(other)), file_id_(std::exchange(other.file_id_, -1)) {}

File& File::operator=(File&& other) noexcept {
  if (this != &other) {
    Close_noexcept();
    Group::operator=(std::move(other));
    file_id_ = std::exchange(other.file_id_, -1);
  }
  return *this;
}

void File::Close_noexcept() {
  Silence();
  CloseId(id_);
  id_ = -1;
  CloseId(file_id_);
  file_id_ = -1;
}

File::~File() { Close_noexcept(); }

File File::CreateShown(const std::filesystem::path& path, const std::filesystem::path& shown,
                       bool strong_close) {
  Silence();
  Scoped fcpl(ObjectCreateList(H5P_FILE_CREATE));
  Scoped fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (strong_close) H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
  if (file < 0) throw DataError(shown, "", "cannot create HDF5 file: " + StackMessage());
  const hid_t root = H5Gopen2(file, "/", H5P_DEFAULT);
  if (root < 0) {
    H5Fclose(file);
    throw DataError(shown, "", "cannot open the root group: " + StackMessage());
  }
  return File(file, root, shown);
}

File File::Create(const std::filesystem::path& path) { return CreateShown(path, path, false); }

File File::OpenReadOnly(const std::filesystem::path& path) {
  Silence();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw DataError(path, "", "no such file");
  if (!IsHdf5File(path)) throw DataError(path, "", "is not an HDF5 file");
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw DataError(path, "", "cannot open HDF5 file: " + StackMessage());
  const hid_t root = H5Gopen2(file, "/", H5P_DEFAULT);
  if (root < 0) {
    H5Fclose(file);
    throw DataError(path, "", "cannot open the root group: " + StackMessage());
  }
  return File(file, root, path);
}

void File::Close() {
  Silence();
  if (file_id_ < 0) return;
  CloseId(id_);
  id_ = -1;
  const hid_t file = std::exchange(file_id_, -1);
  if (H5Fclose(file) < 0) Fail("cannot close (disk full?): " + StackMessage());
}

// ---------------------------------------------------------------- FileWriter

FileWriter::FileWriter(std::filesystem::path path) : atomic_(std::move(path)) {
  file_ = File::CreateShown(atomic_.temp_path(), atomic_.final_path(), true);
}

FileWriter::~FileWriter() {
  // Close before AtomicFile's destructor removes the temporary.
  file_ = File();
}

void FileWriter::Commit() {
  file_.Close();
  atomic_.Commit();
}

bool IsHdf5File(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  if (!in.read(signature, sizeof(signature))) return false;
  return std::memcmp(signature, "\x89HDF\r\n\x1a\n", 8) == 0;
}

}  // namespace labial::hdf5
