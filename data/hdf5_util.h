#pragma once

// Thin RAII helpers over the HDF5 C API with errors that name the file and dataset.
// Internal to bbc_data (not installed). The Debian HDF5 build is not thread-safe:
// every call goes through Lock().

#include <hdf5.h>

#include <mutex>
#include <string>
#include <vector>

namespace bbc::h5 {

// Serializes all HDF5 calls in the process. On release it clears the calling thread's HDF5 error stack:
// a failed call leaves records there that hold library objects, and a thread that ends with
// them (a data-loading worker) makes HDF5's shutdown at exit loop ("HDF5: infinite loop
// closing library" after our own error line).
class Lock {
 public:
  Lock();
  ~Lock();
  Lock(const Lock&) = delete;
  Lock& operator=(const Lock&) = delete;

 private:
  std::unique_lock<std::recursive_mutex> lock_;
};

// Owns an hid_t and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle();
  Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
};

// Opens read-only; throws "path: not an HDF5 file (or corrupt)".
Handle OpenFile(const std::string& path);
// Creates (truncates) a file, optionally with a user block of `userblock` bytes (a power of
// two ≥ 512, as MATLAB v7.3 files have).
Handle CreateFile(const std::string& path, hsize_t userblock = 0);

struct DatasetInfo {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t type_size = 0;
  bool is_signed = false;
  // "uint8", "float32", … for messages.
  std::string type_name;
};

bool HasDataset(hid_t file, const std::string& name);
// Throws "path: missing dataset 'name'" when absent.
Handle OpenDataset(hid_t file, const std::string& name, const std::string& path);
DatasetInfo Inspect(hid_t dataset);
// Requires the dataset's type (e.g. "uint8") and rank; throws a message naming path and name.
DatasetInfo Require(hid_t file, const std::string& name, const std::string& path,
                    const std::string& type_name, int rank);

// Reads the hyperslab [start, start + count) of a dataset as `memory_type` into `out`.
void ReadSlab(hid_t file, const std::string& name, const std::string& path,
              const std::vector<hsize_t>& start, const std::vector<hsize_t>& count,
              hid_t memory_type, void* out);
// Reads a whole dataset.
void ReadAll(hid_t file, const std::string& name, const std::string& path, hid_t memory_type,
             void* out);

// Creates a dataset (optionally chunked + deflated) and writes `data` (may be null: then
// only created, for WriteSlab).
void Write(hid_t file, const std::string& name, const std::vector<hsize_t>& dims,
           hid_t file_type, hid_t memory_type, const void* data, bool compress = false);
void WriteSlab(hid_t file, const std::string& name, const std::vector<hsize_t>& start,
               const std::vector<hsize_t>& count, hid_t memory_type, const void* data);

// Fixed-length string attributes on a file or dataset.
void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value);
// Empty string when absent.
std::string ReadStringAttribute(hid_t object, const std::string& name);

}  // namespace bbc::h5
