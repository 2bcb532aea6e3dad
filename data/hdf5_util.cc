#include "data/hdf5_util.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <utility>

#include "common/check.h"

namespace bbc::h5 {
namespace {

// Silences HDF5's own error printing once: we report errors ourselves.
void Init() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

std::string TypeName(H5T_class_t cls, size_t size, bool is_signed) {
  switch (cls) {
    case H5T_INTEGER: return (is_signed ? "int" : "uint") + std::to_string(8 * size);
    case H5T_FLOAT: return "float" + std::to_string(8 * size);
    case H5T_STRING: return "string";
    default: return "type class " + std::to_string(static_cast<int>(cls));
  }
}

// Reads `n` little-endian bytes at `at` (false past the end).
bool ReadLe(std::ifstream& in, uint64_t at, int n, uint64_t* value) {
  unsigned char b[8] = {};
  in.clear();
  in.seekg(static_cast<std::streamoff>(at));
  if (!in.read(reinterpret_cast<char*>(b), n)) return false;
  *value = 0;
  for (int i = n - 1; i >= 0; --i) *value = (*value << 8) | b[i];
  return true;
}

// HDF5 1.10 follows the root group's symbol table (its B-tree and local heap addresses) without
// checking them: a heap address of all ones (HDF5's "undefined") made its metadata accumulator
// copy from a NULL buffer — a segfault in any build (fuzz_nyu_h5; docs/reliability.md, finding
// 17). Every name we read (`rgb`, `depth`, `depths`, …) is looked up in the root group, so its
// addresses are checked first, in files with superblock version 0 or 1 and 8-byte offsets (what
// h5py, MATLAB and HDF5's defaults write): the root entry's scratch pad and the symbol table
// message of the root's version-1 object header (and its continuation chunks) must point inside
// the file. Newer layouts (superblock 2/3: link messages, no local heap) are left to HDF5.
void CheckRootGroup(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // H5Fopen reports it
  in.seekg(0, std::ios::end);
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  static const char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  uint64_t base = 0;
  bool found = false;
  for (uint64_t at = 0; at + 8 <= size && !found; at = at == 0 ? 512 : 2 * at) {
    char sig[8];
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    if (in.read(sig, 8) && std::equal(sig, sig + 8, kSignature)) base = at, found = true;
  }
  uint64_t version = 0, offsets = 0, lengths = 0;
  if (!found || !ReadLe(in, base + 8, 1, &version) || !ReadLe(in, base + 13, 1, &offsets) ||
      !ReadLe(in, base + 14, 1, &lengths) || version > 1 || offsets != 8 || lengths != 8) {
    return;
  }
  const auto inside = [&](uint64_t address, uint64_t bytes) {
    return address < size && base + address <= size && bytes <= size - base - address;
  };
  const auto refuse = [&](const char* what) {
    BBC_THROW() << path << ": the root group's " << what << " points outside the file (corrupt HDF5 metadata)";
  };
  // The root group's symbol table entry follows the four addresses (base, free space, end of
  // file, driver info); superblock version 1 has 4 more bytes before them.
  const uint64_t entry = base + (version == 0 ? 24 : 28) + 4 * 8;
  uint64_t header = 0, cache_type = 0, btree = 0, heap = 0;
  if (!ReadLe(in, entry + 8, 8, &header) || !ReadLe(in, entry + 16, 4, &cache_type)) return;
  if (cache_type == 1 && ReadLe(in, entry + 24, 8, &btree) && ReadLe(in, entry + 32, 8, &heap)) {
    if (!inside(btree, 24)) refuse("cached B-tree address");
    if (!inside(heap, 32)) refuse("cached local heap address");
  }
  if (!inside(header, 16)) refuse("object header address");
  uint64_t header_version = 0, messages = 0, header_size = 0;
  if (!ReadLe(in, base + header, 1, &header_version) || header_version != 1 ||
      !ReadLe(in, base + header + 2, 2, &messages) || !ReadLe(in, base + header + 8, 4, &header_size)) {
    return;
  }
  // Chunks of messages: the first after the 16-byte prefix, then continuation messages' blocks.
  std::vector<std::pair<uint64_t, uint64_t>> chunks = {{header + 16, header_size}};
  for (size_t c = 0; c < chunks.size() && c < 64; ++c) {
    const auto [start, length] = chunks[c];
    if (!inside(start, length)) refuse("object header");
    for (uint64_t at = start; at + 8 <= start + length && messages > 0; --messages) {
      uint64_t type = 0, bytes = 0;
      if (!ReadLe(in, base + at, 2, &type) || !ReadLe(in, base + at + 2, 2, &bytes)) return;
      const uint64_t data = at + 8;
      if (type == 0x10 || type == 0x11) {  // continuation: address, length; symbol table: B-tree, heap
        uint64_t first = 0, second = 0;
        if (!ReadLe(in, base + data, 8, &first) || !ReadLe(in, base + data + 8, 8, &second)) return;
        if (type == 0x10) {
          chunks.emplace_back(first, second);
        } else {
          if (!inside(first, 24)) refuse("symbol table B-tree");
          if (!inside(second, 32)) refuse("symbol table local heap");
        }
      }
      at = data + bytes;
    }
  }
}

}  // namespace

namespace {
std::recursive_mutex& Mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}
}  // namespace

Lock::Lock() : lock_(Mutex()) { Init(); }

Lock::~Lock() { H5Eclear2(H5E_DEFAULT); }

Handle::~Handle() {
  if (id_ < 0) return;
  auto lock = Lock();
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    Handle old(id_);
    id_ = other.id_;
    other.id_ = -1;
  }
  return *this;
}

Handle OpenFile(const std::string& path) {
  auto lock = Lock();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) BBC_THROW() << path << ": cannot open";
    std::fclose(f);
    BBC_THROW() << path << ": not an HDF5 file (or truncated/corrupt)";
  }
  CheckRootGroup(path);
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) BBC_THROW() << path << ": cannot open as HDF5 (truncated or corrupt?)";
  return file;
}

Handle CreateFile(const std::string& path, hsize_t userblock) {
  auto lock = Lock();
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE));
  if (userblock > 0) H5Pset_userblock(fcpl.id(), userblock);
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id(), H5P_DEFAULT));
  if (!file.valid()) BBC_THROW() << path << ": cannot create HDF5 file";
  return file;
}

bool HasDataset(hid_t file, const std::string& name) {
  auto lock = Lock();
  // Walk the path so that a missing intermediate group is not an error.
  size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos) {
    if (H5Lexists(file, name.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name(file, name.c_str(), &info, H5P_DEFAULT) < 0) return false;
  return info.type == H5O_TYPE_DATASET;
}

Handle OpenDataset(hid_t file, const std::string& name, const std::string& path) {
  auto lock = Lock();
  if (!HasDataset(file, name)) BBC_THROW() << path << ": missing dataset '" << name << "'";
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!dataset.valid()) BBC_THROW() << path << ": cannot open dataset '" << name << "'";
  return dataset;
}

DatasetInfo Inspect(hid_t dataset) {
  auto lock = Lock();
  DatasetInfo info;
  Handle space(H5Dget_space(dataset));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  info.dims.resize(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space.id(), info.dims.data(), nullptr);
  Handle type(H5Dget_type(dataset));
  info.type_class = H5Tget_class(type.id());
  info.type_size = H5Tget_size(type.id());
  info.is_signed = info.type_class == H5T_INTEGER && H5Tget_sign(type.id()) == H5T_SGN_2;
  info.type_name = TypeName(info.type_class, info.type_size, info.is_signed);
  return info;
}

DatasetInfo Require(hid_t file, const std::string& name, const std::string& path,
                    const std::string& type_name, int rank) {
  auto lock = Lock();
  const Handle dataset = OpenDataset(file, name, path);
  const DatasetInfo info = Inspect(dataset.id());
  if (info.type_name != type_name) {
    BBC_THROW() << path << ": dataset '" << name << "' is " << info.type_name << ", expected "
                << type_name;
  }
  if (static_cast<int>(info.dims.size()) != rank) {
    BBC_THROW() << path << ": dataset '" << name << "' has rank " << info.dims.size()
                << ", expected " << rank;
  }
  return info;
}

namespace {

// What HDF5 would allocate from the file's own messages before a read is bounded first
// (docs/reliability.md, "Fuzzing"):
// - An element of 1 … 16 bytes: HDF5 sizes its conversion buffers by the element.
// - A chunked dataset is read one whole chunk at a time, so a chunk size from a corrupt layout
//   message is allocated and cleared (fuzz_nyu_mat: 4 GB, 27 s under the sanitizer). No real
//   file has chunks anywhere near kMaxChunkBytes.
// - A dataset whose storage was never allocated would be read as its fill value, for which
//   HDF5 allocates and clears a buffer sized from the fill-value and layout messages — hundreds
//   of MB for a 20 kB file (fuzz_nyu_h5). No real dataset file has an unwritten array.
// - A compact or contiguous dataset must store at least its extent × element bytes: HDF5 1.10
//   copies the extent out of a compact dataset's buffer whatever the buffer's size (a layout
//   message turned from version 3 into 2 read as compact with 0 bytes: a NULL read in
//   H5D__compact_readvv, fuzz_nyu_h5). Virtual datasets (which read other files, named inside
//   this one) are refused: no format we read uses them.
constexpr uint64_t kMaxChunkBytes = uint64_t{256} << 20;

void CheckBeforeRead(hid_t dataset, const std::string& name, const std::string& path) {
  const Handle type(H5Dget_type(dataset));
  const size_t element = type.valid() ? H5Tget_size(type.id()) : 0;
  if (element < 1 || element > 16) {
    BBC_THROW() << path << ": dataset '" << name << "' has elements of " << element << " bytes (corrupt type?)";
  }
  const Handle dcpl(H5Dget_create_plist(dataset));
  const H5D_layout_t layout = dcpl.valid() ? H5Pget_layout(dcpl.id()) : H5D_LAYOUT_ERROR;
  if (layout != H5D_COMPACT && layout != H5D_CONTIGUOUS && layout != H5D_CHUNKED) {
    BBC_THROW() << path << ": dataset '" << name << "' has a " << (layout == H5D_VIRTUAL ? "virtual" : "corrupt")
                << " storage layout (only compact, contiguous and chunked datasets are read)";
  }
  if (layout == H5D_CHUNKED) {
    hsize_t chunk[32];
    const int rank = H5Pget_chunk(dcpl.id(), 32, chunk);
    uint64_t bytes = element;
    for (int i = 0; i < rank && bytes <= kMaxChunkBytes; ++i) bytes = chunk[i] > kMaxChunkBytes ? kMaxChunkBytes + 1 : bytes * chunk[i];
    if (rank < 1 || bytes > kMaxChunkBytes) {
      BBC_THROW() << path << ": dataset '" << name << "' has chunks of more than 256 MB (corrupt layout?)";
    }
  }
  H5D_space_status_t status = H5D_SPACE_STATUS_ERROR;
  if (H5Dget_space_status(dataset, &status) < 0 || status == H5D_SPACE_STATUS_NOT_ALLOCATED ||
      status == H5D_SPACE_STATUS_ERROR) {
    BBC_THROW() << path << ": dataset '" << name << "' has no stored data (truncated or corrupt?)";
  }
  if (layout != H5D_CHUNKED) {  // a chunked dataset stores its chunks compressed: no bound
    const Handle space(H5Dget_space(dataset));
    const hssize_t values = space.valid() ? H5Sget_simple_extent_npoints(space.id()) : -1;
    const hsize_t stored = H5Dget_storage_size(dataset);
    if (values < 0 || stored / element < static_cast<hsize_t>(values)) {
      BBC_THROW() << path << ": dataset '" << name << "' stores " << stored << " bytes for " << values << " values of "
                  << element << " bytes (truncated or corrupt?)";
    }
  }
}

}  // namespace

void ReadSlab(hid_t file, const std::string& name, const std::string& path,
              const std::vector<hsize_t>& start, const std::vector<hsize_t>& count,
              hid_t memory_type, void* out) {
  auto lock = Lock();
  const Handle dataset = OpenDataset(file, name, path);
  Handle space(H5Dget_space(dataset.id()));
  BBC_CHECK_EQ(H5Sget_simple_extent_ndims(space.id()), static_cast<int>(start.size())) << name;
  if (H5Sselect_hyperslab(space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                          nullptr) < 0) {
    BBC_THROW() << path << ": bad selection in dataset '" << name << "'";
  }
  Handle memory(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  CheckBeforeRead(dataset.id(), name, path);
  if (H5Dread(dataset.id(), memory_type, memory.id(), space.id(), H5P_DEFAULT, out) < 0) {
    BBC_THROW() << path << ": cannot read dataset '" << name << "' (truncated or corrupt?)";
  }
}

void ReadAll(hid_t file, const std::string& name, const std::string& path, hid_t memory_type,
             void* out) {
  auto lock = Lock();
  const Handle dataset = OpenDataset(file, name, path);
  CheckBeforeRead(dataset.id(), name, path);
  if (H5Dread(dataset.id(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    BBC_THROW() << path << ": cannot read dataset '" << name << "' (truncated or corrupt?)";
  }
}

void Write(hid_t file, const std::string& name, const std::vector<hsize_t>& dims, hid_t file_type,
           hid_t memory_type, const void* data, bool compress) {
  auto lock = Lock();
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (compress) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;
    H5Pset_chunk(dcpl.id(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(dcpl.id(), 4);
  }
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle dataset(H5Dcreate2(file, name.c_str(), file_type, space.id(), lcpl.id(), dcpl.id(),
                            H5P_DEFAULT));
  if (!dataset.valid()) BBC_THROW() << "cannot create HDF5 dataset '" << name << "'";
  if (data != nullptr &&
      H5Dwrite(dataset.id(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    BBC_THROW() << "cannot write HDF5 dataset '" << name << "'";
  }
}

void WriteSlab(hid_t file, const std::string& name, const std::vector<hsize_t>& start,
               const std::vector<hsize_t>& count, hid_t memory_type, const void* data) {
  auto lock = Lock();
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!dataset.valid()) BBC_THROW() << "cannot open HDF5 dataset '" << name << "'";
  Handle space(H5Dget_space(dataset.id()));
  H5Sselect_hyperslab(space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Handle memory(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  if (H5Dwrite(dataset.id(), memory_type, memory.id(), space.id(), H5P_DEFAULT, data) < 0) {
    BBC_THROW() << "cannot write HDF5 dataset '" << name << "'";
  }
}

void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value) {
  auto lock = Lock();
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.id(), value.size() + 1);
  Handle space(H5Screate(H5S_SCALAR));
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle attribute(H5Acreate2(object, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attribute.valid() || H5Awrite(attribute.id(), type.id(), value.c_str()) < 0) {
    BBC_THROW() << "cannot write HDF5 attribute '" << name << "'";
  }
}

std::string ReadStringAttribute(hid_t object, const std::string& name) {
  auto lock = Lock();
  if (H5Aexists(object, name.c_str()) <= 0) return "";
  Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  Handle type(H5Aget_type(attribute.id()));
  if (H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) > 0) return "";
  std::string value(H5Tget_size(type.id()), '\0');
  Handle memory(H5Tcopy(H5T_C_S1));
  H5Tset_size(memory.id(), value.size());
  if (H5Aread(attribute.id(), memory.id(), value.data()) < 0) return "";
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

}  // namespace bbc::h5
