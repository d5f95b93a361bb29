#include "data/hdf5_handles.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <new>

#include "trajcat/core/error.h"

namespace trajcat::data::hdf5 {
namespace {

herr_t keep_innermost(unsigned n, const H5E_error2_t* error, void* data) {
  if (n == 0 && error != nullptr && error->desc != nullptr) {
    *static_cast<std::string*>(data) = error->desc;
  }
  return 0;
}

/// The innermost message on HDF5's error stack ("" when empty); clears the stack.
std::string take_error_message() {
  std::string message;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &message);
  H5Eclear2(H5E_DEFAULT);
  return message;
}

std::string detail_suffix(const std::string& detail) {
  return detail.empty() ? std::string() : " (HDF5: " + detail + ")";
}

/// Throws "<where>: <what> (HDF5: <innermost message>)".
[[noreturn]] void fail_at(hid_t location, const std::string& child, const std::string& what) {
  std::string detail = take_error_message();  // before describe(), which resets the stack
  fail("{}: {}{}", describe(location, child), what, detail_suffix(detail));
}

template <typename T>
T check(T rc, hid_t location, const std::string& child, const char* what) {
  if (rc < 0) fail_at(location, child, what);
  return rc;
}

const char* class_name(H5T_class_t type_class) {
  switch (type_class) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_TIME:
      return "time";
    case H5T_STRING:
      return "string";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_COMPOUND:
      return "compound";
    case H5T_REFERENCE:
      return "reference";
    case H5T_ENUM:
      return "enum";
    case H5T_VLEN:
      return "variable-length";
    case H5T_ARRAY:
      return "array";
    default:
      return "unknown";
  }
}

int64_t element_count(hid_t space, hid_t location, const std::string& child) {
  hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail_at(location, child, "cannot read the dataspace");
  return static_cast<int64_t>(n);
}

Attribute open_attribute(hid_t object, const std::string& name) {
  return Attribute(check(H5Aopen(object, name.c_str(), H5P_DEFAULT), object, "",
                         ("cannot open attribute '" + name + "'").c_str()));
}

/// Checks that an attribute holds exactly one element.
void require_single(hid_t attribute, hid_t object, const std::string& name) {
  Dataspace space(check(H5Aget_space(attribute), object, "", "cannot read attribute dataspace"));
  int64_t n = element_count(space.get(), object, "");
  if (n != 1) {
    fail("{}: attribute '{}' holds {} values, expected one", describe(object), name, n);
  }
}

struct FreeHdf5Memory {
  void operator()(char* p) const { H5free_memory(p); }
};

}  // namespace

std::unique_lock<std::mutex> library_lock() {
  static std::mutex mutex;
  return std::unique_lock<std::mutex>(mutex);
}

void silence_errors() {
  static const bool silenced = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)silenced;
}

std::string describe(hid_t location, const std::string& child) {
  std::string file = "<hdf5>";
  ssize_t n = H5Fget_name(location, nullptr, 0);
  if (n > 0) {
    file.assign(static_cast<size_t>(n) + 1, '\0');
    H5Fget_name(location, file.data(), file.size());
    file.resize(static_cast<size_t>(n));
  }
  std::string path = "/";
  n = H5Iget_name(location, nullptr, 0);
  if (n > 0) {
    path.assign(static_cast<size_t>(n) + 1, '\0');
    H5Iget_name(location, path.data(), path.size());
    path.resize(static_cast<size_t>(n));
  }
  H5Eclear2(H5E_DEFAULT);
  if (!child.empty()) path += (path.back() == '/' ? "" : "/") + child;
  return fmt::format("'{}' {}", file, path);
}

File open_file(const std::string& path) {
  silence_errors();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail("'{}' does not exist", path);
  if (std::filesystem::is_directory(path, ec)) {
    fail("'{}' is a directory, expected an HDF5 file", path);
  }
#if H5_VERSION_GE(1, 12, 0)
  htri_t is_hdf5 = H5Fis_accessible(path.c_str(), H5P_DEFAULT);
#else
  htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
#endif
  if (is_hdf5 <= 0) {
    std::string detail = take_error_message();
    fail("'{}' is not an HDF5 file (no HDF5 signature found){}", path, detail_suffix(detail));
  }
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) {
    std::string detail = take_error_message();
    fail("'{}': cannot open HDF5 file: it is truncated or corrupt{}", path, detail_suffix(detail));
  }
  return File(id);
}

File create_file(const std::string& path) {
  silence_errors();
  PropertyList fapl(H5Pcreate(H5P_FILE_ACCESS));
#if H5_VERSION_GE(1, 10, 2)
  const H5F_libver_t format = H5F_LIBVER_V18;
#else
  const H5F_libver_t format = H5F_LIBVER_LATEST;
#endif
  if (!fapl.valid() || H5Pset_libver_bounds(fapl.get(), format, format) < 0 ||
      H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0) {
    std::string detail = take_error_message();
    fail("'{}': cannot set up HDF5 file access properties{}", path, detail_suffix(detail));
  }
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) {
    std::string detail = take_error_message();
    fail("'{}': cannot create HDF5 file{}", path, detail_suffix(detail));
  }
  return File(id);
}

void close_file(File& file, const std::string& path) {
  if (file.close() < 0) {
    std::string detail = take_error_message();
    fail("'{}': writing the HDF5 file failed when closing it{}", path, detail_suffix(detail));
  }
}

ObjectKind object_kind(hid_t location, const std::string& name) {
  htri_t exists =
      check(H5Lexists(location, name.c_str(), H5P_DEFAULT), location, name, "cannot look up link");
  if (exists == 0) return ObjectKind::kMissing;
  Object object(check(H5Oopen(location, name.c_str(), H5P_DEFAULT), location, name,
                      "cannot open object (dangling link or corrupt file)"));
  switch (H5Iget_type(object.get())) {
    case H5I_GROUP:
      return ObjectKind::kGroup;
    case H5I_DATASET:
      return ObjectKind::kDataset;
    default:
      return ObjectKind::kOther;
  }
}

std::vector<std::string> child_names(hid_t group) {
  H5G_info_t info;
  check(H5Gget_info(group, &info), group, "", "cannot list group members");
  std::vector<std::string> names;
  names.reserve(std::min<hsize_t>(info.nlinks, 4096));  // a corrupt count must not allocate
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t n = check(
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT),
        group, "", "cannot read a member name");
    std::string name(static_cast<size_t>(n) + 1, '\0');
    check(H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                             H5P_DEFAULT),
          group, "", "cannot read a member name");
    name.resize(static_cast<size_t>(n));
    names.push_back(std::move(name));
  }
  return names;
}

Group open_group(hid_t location, const std::string& name) {
  return Group(
      check(H5Gopen2(location, name.c_str(), H5P_DEFAULT), location, name, "cannot open group"));
}

Group create_group(hid_t location, const std::string& name) {
  return Group(check(H5Gcreate2(location, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     location, name, "cannot create group"));
}

Dataset open_dataset(hid_t location, const std::string& name) {
  return Dataset(
      check(H5Dopen2(location, name.c_str(), H5P_DEFAULT), location, name, "cannot open dataset"));
}

std::vector<int64_t> dataset_shape(hid_t dataset) {
  Dataspace space(check(H5Dget_space(dataset), dataset, "", "cannot read the dataspace"));
  int rank =
      check(H5Sget_simple_extent_ndims(space.get()), dataset, "", "cannot read the dataspace rank");
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), dataset, "",
        "cannot read the dataspace dimensions");
  return std::vector<int64_t>(dims.begin(), dims.end());
}

bool is_numeric(hid_t dataset) {
  Datatype type(check(H5Dget_type(dataset), dataset, "", "cannot read the datatype"));
  H5T_class_t type_class = H5Tget_class(type.get());
  return type_class == H5T_INTEGER || type_class == H5T_FLOAT;
}

namespace {

/// Refuses a dataset whose dimensions promise far more data than the file holds for it, before
/// anything is allocated: corrupt dimensions otherwise ask for hundreds of gigabytes (found by
/// fuzzing, docs/reliability.md). gzip, the filter of robomimic files, expands at most ~1,032:1;
/// a small allowance keeps tiny, compact or fill-value datasets readable.
void check_declared_size(hid_t dataset, hid_t file_type, int64_t n) {
  constexpr double kMaxExpansion = 1100.0;
  constexpr double kAllowance = 1 << 20;
  const double stored = static_cast<double>(H5Dget_storage_size(dataset));
  const double declared = static_cast<double>(n) * static_cast<double>(H5Tget_size(file_type));
  if (declared > stored * kMaxExpansion + kAllowance) {
    fail(
        "{}: its dimensions declare {} values ({:.0f} bytes) but the file stores {:.0f} bytes "
        "for it: the file is corrupt",
        describe(dataset), n, declared, stored);
  }
}

/// Reads every element of a numeric dataset converted to T (memory type `memory_type`).
template <typename T>
std::vector<T> read_numeric(hid_t dataset, hid_t memory_type) {
  Datatype type(check(H5Dget_type(dataset), dataset, "", "cannot read the datatype"));
  H5T_class_t type_class = H5Tget_class(type.get());
  if (type_class != H5T_INTEGER && type_class != H5T_FLOAT) {
    fail("{}: expected a numeric dataset (integer or float), got {}", describe(dataset),
         class_name(type_class));
  }
  Dataspace space(check(H5Dget_space(dataset), dataset, "", "cannot read the dataspace"));
  int64_t n = element_count(space.get(), dataset, "");
  check_declared_size(dataset, type.get(), n);
  std::vector<T> values;
  try {
    values.resize(static_cast<size_t>(n));
  } catch (const std::exception&) {  // bad_alloc or length_error
    fail("{}: cannot allocate {} values (corrupt dimensions?)", describe(dataset), n);
  }
  if (n > 0) {
    check(H5Dread(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), dataset, "",
          "cannot read dataset values (truncated or corrupt file?)");
  }
  return values;
}

/// Creates `name` with file type `file_type` and the given shape and writes `values` into it;
/// `creation` is the dataset creation property list (chunking, filters) or H5P_DEFAULT.
void write_numeric(hid_t location, const std::string& name, const std::vector<int64_t>& shape,
                   hid_t file_type, hid_t memory_type, const void* values,
                   hid_t creation = H5P_DEFAULT) {
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Dataspace space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                        location, name, "cannot create a dataspace"));
  Dataset dataset(check(H5Dcreate2(location, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                   creation, H5P_DEFAULT),
                        location, name, "cannot create dataset"));
  if (element_count(space.get(), location, name) > 0) {
    check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values), location,
          name, "cannot write dataset");
  }
}

}  // namespace

std::vector<float> read_floats(hid_t dataset) {
  return read_numeric<float>(dataset, H5T_NATIVE_FLOAT);
}

void write_floats(hid_t location, const std::string& name, const std::vector<int64_t>& shape,
                  const float* values) {
  write_numeric(location, name, shape, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, values);
}

bool is_uint8(hid_t dataset) {
  Datatype type(check(H5Dget_type(dataset), dataset, "", "cannot read the datatype"));
  return H5Tget_class(type.get()) == H5T_INTEGER && H5Tget_size(type.get()) == 1 &&
         H5Tget_sign(type.get()) == H5T_SGN_NONE;
}

std::vector<uint8_t> read_bytes(hid_t dataset) {
  return read_numeric<uint8_t>(dataset, H5T_NATIVE_UINT8);
}

void write_compressed_bytes(hid_t location, const std::string& name,
                            const std::vector<int64_t>& shape, const uint8_t* values) {
  PropertyList creation(
      check(H5Pcreate(H5P_DATASET_CREATE), location, name, "cannot create a property list"));
  std::vector<hsize_t> chunk(shape.begin(), shape.end());
  bool empty = false;
  for (hsize_t& c : chunk) empty = empty || c == 0;
  if (!chunk.empty() && !empty) {
    chunk[0] = 1;  // one frame per chunk: a reader of frame t decompresses frame t only
    check(H5Pset_chunk(creation.get(), static_cast<int>(chunk.size()), chunk.data()), location,
          name, "cannot set the chunk shape");
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
      check(H5Pset_deflate(creation.get(), 4), location, name, "cannot set gzip compression");
    }
  }
  write_numeric(location, name, shape, H5T_STD_U8LE, H5T_NATIVE_UINT8, values, creation.get());
}

std::vector<double> read_doubles(hid_t dataset) {
  return read_numeric<double>(dataset, H5T_NATIVE_DOUBLE);
}

void write_doubles(hid_t location, const std::string& name, const std::vector<int64_t>& shape,
                   const double* values) {
  write_numeric(location, name, shape, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values);
}

bool has_attribute(hid_t object, const std::string& name) {
  return check(H5Aexists(object, name.c_str()), object, "",
               ("cannot look up attribute '" + name + "'").c_str()) > 0;
}

std::optional<std::string> read_string_attribute(hid_t object, const std::string& name) {
  if (!has_attribute(object, name)) return std::nullopt;
  Attribute attribute = open_attribute(object, name);
  Datatype file_type(check(H5Aget_type(attribute.get()), object, "", "cannot read attribute type"));
  H5T_class_t type_class = H5Tget_class(file_type.get());
  if (type_class != H5T_STRING) {
    fail("{}: attribute '{}' should be a string, got {}", describe(object), name,
         class_name(type_class));
  }
  require_single(attribute.get(), object, name);
  htri_t variable =
      check(H5Tis_variable_str(file_type.get()), object, "", "cannot read attribute string type");
  if (variable > 0) {
    Datatype memory_type(check(H5Tcopy(H5T_C_S1), object, "", "cannot copy a datatype"));
    check(H5Tset_size(memory_type.get(), H5T_VARIABLE), object, "", "cannot set string size");
    check(H5Tset_cset(memory_type.get(), H5Tget_cset(file_type.get())), object, "",
          "cannot set string character set");
    char* raw = nullptr;
    check(H5Aread(attribute.get(), memory_type.get(), &raw), object, "",
          ("cannot read attribute '" + name + "'").c_str());
    std::unique_ptr<char, FreeHdf5Memory> owned(raw);
    return std::string(raw != nullptr ? raw : "");
  }
  size_t size = H5Tget_size(file_type.get());
  if (size == 0) fail_at(object, "", "cannot read the size of attribute '" + name + "'");
  constexpr size_t kMaxAttributeBytes = size_t{64} << 20;  // robomimic's largest: tens of kB
  if (size > kMaxAttributeBytes) {
    fail("{}: attribute '{}' declares a string of {} bytes (more than {} MiB): the file is corrupt",
         describe(object), name, size, kMaxAttributeBytes >> 20);
  }
  std::string text(size, '\0');
  check(H5Aread(attribute.get(), file_type.get(), text.data()), object, "",
        ("cannot read attribute '" + name + "'").c_str());
  size_t end = text.find('\0');
  if (end != std::string::npos) text.resize(end);
  if (H5Tget_strpad(file_type.get()) == H5T_STR_SPACEPAD) {
    text.erase(text.find_last_not_of(' ') + 1);
  }
  return text;
}

std::optional<double> read_number_attribute(hid_t object, const std::string& name) {
  if (!has_attribute(object, name)) return std::nullopt;
  Attribute attribute = open_attribute(object, name);
  Datatype file_type(check(H5Aget_type(attribute.get()), object, "", "cannot read attribute type"));
  H5T_class_t type_class = H5Tget_class(file_type.get());
  if (type_class != H5T_INTEGER && type_class != H5T_FLOAT) {
    fail("{}: attribute '{}' should be a number, got {}", describe(object), name,
         class_name(type_class));
  }
  require_single(attribute.get(), object, name);
  double value = 0.0;
  check(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, &value), object, "",
        ("cannot read attribute '" + name + "'").c_str());
  return value;
}

namespace {

void write_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const std::string what = "cannot write attribute '" + name + "'";
  Dataspace space(check(H5Screate(H5S_SCALAR), object, "", what.c_str()));
  Attribute attribute(
      check(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            object, "", what.c_str()));
  check(H5Awrite(attribute.get(), memory_type, value), object, "", what.c_str());
}

}  // namespace

void write_string_attribute(hid_t object, const std::string& name, const std::string& value) {
  Datatype type(check(H5Tcopy(H5T_C_S1), object, "", "cannot copy a datatype"));
  check(H5Tset_size(type.get(), H5T_VARIABLE), object, "", "cannot set string size");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), object, "", "cannot set string character set");
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), type.get(), &text);
}

void write_double_attribute(hid_t object, const std::string& name, double value) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void write_int_attribute(hid_t object, const std::string& name, int64_t value) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

}  // namespace trajcat::data::hdf5
