#pragma once
/// Private to trajcat_data: RAII owners for HDF5 C handles (hid_t) and the few typed reads and
/// writes the robomimic reader and writer need. Every failed HDF5 call becomes a trajcat::Error
/// naming the file and the object path, with HDF5's innermost message appended; HDF5's own
/// error-stack printing is switched off the first time a file is opened or created.

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace trajcat::data::hdf5 {

/// trajcat's lock around every use of libhdf5: held by the writer, by in-process reads and by
/// the parent across fork() for isolated reads, so no thread is inside libhdf5 (holding its
/// global mutex) at the moment a reader process is forked.
std::unique_lock<std::mutex> library_lock();

/// Switches off HDF5's automatic error printing (idempotent).
void silence_errors();

/// Owns one hid_t and releases it with `Close` on destruction. Move-only.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(other.release()) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.release();
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  hid_t release() {
    hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }
  /// Closes the handle now, ignoring failure (destructor path).
  void reset() {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }
  /// Closes the handle now and returns HDF5's status (negative on failure).
  herr_t close() {
    herr_t rc = id_ >= 0 ? Close(id_) : 0;
    id_ = H5I_INVALID_HID;
    return rc;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using PropertyList = Handle<H5Pclose>;
using Object = Handle<H5Oclose>;

/// "'<file>' <object path>[/<child>]" for error messages, e.g. "'a.hdf5' /data/demo_0/actions".
std::string describe(hid_t location, const std::string& child = "");

/// Opens an existing file read-only. Throws trajcat::Error when it is missing, not HDF5,
/// truncated or corrupt.
File open_file(const std::string& path);
/// Creates (truncates) a file for writing, in the HDF5 1.8 format (checksummed metadata).
File create_file(const std::string& path);
/// Closes a file written through create_file, flushing it; throws trajcat::Error on failure.
void close_file(File& file, const std::string& path);

enum class ObjectKind { kMissing, kGroup, kDataset, kOther };
/// What `name` (a direct child of `location`) is; kMissing when there is no such link.
ObjectKind object_kind(hid_t location, const std::string& name);
/// Names of the direct children of a group (or of the file root).
std::vector<std::string> child_names(hid_t group);

Group open_group(hid_t location, const std::string& name);
Group create_group(hid_t location, const std::string& name);
Dataset open_dataset(hid_t location, const std::string& name);

/// Dimensions of a dataset ({} for a scalar).
std::vector<int64_t> dataset_shape(hid_t dataset);
/// True when the dataset holds integers or floating-point numbers.
bool is_numeric(hid_t dataset);
/// Reads a whole integer or floating-point dataset converted to float32 (row-major).
std::vector<float> read_floats(hid_t dataset);
/// True when the dataset holds unsigned 8-bit integers (camera images).
bool is_uint8(hid_t dataset);
/// Reads a whole integer dataset converted to uint8 (row-major).
std::vector<uint8_t> read_bytes(hid_t dataset);
/// Writes a uint8 dataset of the given shape, chunked one row of the first dimension per chunk
/// (a frame) and gzip-compressed where the HDF5 library has the filter, as robomimic stores
/// images.
void write_compressed_bytes(hid_t location, const std::string& name,
                            const std::vector<int64_t>& shape, const uint8_t* values);
/// Reads a whole integer or floating-point dataset converted to float64 (row-major), e.g.
/// timestamps, which float32 cannot hold at millisecond resolution over long logs.
std::vector<double> read_doubles(hid_t dataset);
/// Writes a float64 dataset of the given shape (row-major values, product(shape) of them).
void write_doubles(hid_t location, const std::string& name, const std::vector<int64_t>& shape,
                   const double* values);
/// Writes a float32 dataset of the given shape (row-major values, product(shape) of them).
void write_floats(hid_t location, const std::string& name, const std::vector<int64_t>& shape,
                  const float* values);

bool has_attribute(hid_t object, const std::string& name);
/// A string attribute (variable-length or fixed-size, one element); nullopt when absent.
/// Throws when it exists but is not a string.
std::optional<std::string> read_string_attribute(hid_t object, const std::string& name);
/// A numeric attribute (integer or float, one element) as double; nullopt when absent.
std::optional<double> read_number_attribute(hid_t object, const std::string& name);
/// Writes a scalar variable-length UTF-8 string attribute.
void write_string_attribute(hid_t object, const std::string& name, const std::string& value);
void write_double_attribute(hid_t object, const std::string& name, double value);
void write_int_attribute(hid_t object, const std::string& name, int64_t value);

}  // namespace trajcat::data::hdf5
