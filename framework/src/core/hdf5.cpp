#include "prefmarl/core/hdf5.hpp"

#include <hdf5.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl::h5 {
namespace {

// No library shutdown at exit. A close that fails (its last writes failed on a full disk) leaves
// the id in HDF5's tables with its object partly freed, and the shutdown's close callbacks would
// crash on it after the error was reported (exit 139 instead of 1). Every file prefmarl writes is
// closed (committed or dropped) before main returns, so there is nothing left to flush at exit.
// Before main, so that it comes before the library's first use.
[[maybe_unused]] const bool kNoShutdownAtExit = H5dont_atexit() >= 0;

// HDF5 prints its error stack to stderr by default; we report errors ourselves.
void SilenceHdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

hid_t NativeType(Type type) {
  switch (type) {
    case Type::kFloat32: return H5T_NATIVE_FLOAT;
    case Type::kFloat64: return H5T_NATIVE_DOUBLE;
    case Type::kInt8: return H5T_NATIVE_INT8;
    case Type::kUInt8: return H5T_NATIVE_UINT8;
    case Type::kInt32: return H5T_NATIVE_INT32;
    case Type::kInt64: return H5T_NATIVE_INT64;
    case Type::kUInt64: return H5T_NATIVE_UINT64;
  }
  return H5T_NATIVE_FLOAT;
}

hid_t Check(hid_t id, const std::string& what) {
  if (id < 0) throw FileError(what);
  return id;
}

void CheckStatus(herr_t status, const std::string& what) {
  if (status < 0) throw FileError(what);
}

}  // namespace

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    this->~Handle();
    id_ = other.id_;
    other.id_ = -1;
  }
  return *this;
}

Handle::~Handle() { Close(); }

bool Handle::Close() {
  if (id_ < 0) return true;
  herr_t status = 0;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: status = H5Fclose(id_); break;
    case H5I_GROUP: status = H5Gclose(id_); break;
    case H5I_DATASET: status = H5Dclose(id_); break;
    case H5I_DATASPACE: status = H5Sclose(id_); break;
    case H5I_DATATYPE: status = H5Tclose(id_); break;
    case H5I_ATTR: status = H5Aclose(id_); break;
    case H5I_GENPROP_LST: status = H5Pclose(id_); break;
    default: break;
  }
  // Not closed again after a failure: HDF5 keeps such an id, its object partly torn down.
  id_ = -1;
  return status >= 0;
}

std::string Group::Where(const std::string& name) const {
  std::string path = path_;
  if (!name.empty()) path += (path == "/" ? "" : "/") + name;
  return file_ + ":" + path;
}

bool Group::Has(const std::string& name) const {
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

Group Group::CreateGroup(const std::string& name) {
  Handle g(Check(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 Where(name) + ": cannot create group"));
  return Group(std::move(g), file_, Where(name).substr(file_.size() + 1));
}

Group Group::OpenGroup(const std::string& name) const {
  if (!Has(name)) throw FileError(Where(name) + ": missing group '" + name + "'");
  Handle g(Check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open group"));
  return Group(std::move(g), file_, Where(name).substr(file_.size() + 1));
}

std::vector<std::string> Group::Children() const {
  std::vector<std::string> names;
  H5G_info_t info;
  CheckStatus(H5Gget_info(id(), &info), Where() + ": cannot list group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t size = H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(size), '\0');
    H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), size + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

void Group::WriteRaw(const std::string& name, const std::vector<uint64_t>& shape, Type type, const void* data) {
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Handle space(Check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                     Where(name) + ": bad shape"));
  Handle dset(Check(H5Dcreate2(id(), name.c_str(), NativeType(type), space.id(), H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT),
                    Where(name) + ": cannot create dataset"));
  uint64_t count = 1;
  for (auto d : shape) count *= d;
  if (count > 0) {
    CheckStatus(H5Dwrite(dset.id(), NativeType(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                Where(name) + ": write failed");
  }
}

std::vector<uint64_t> Group::Shape(const std::string& name) const {
  if (!Has(name)) throw FileError(Where(name) + ": missing dataset '" + name + "'");
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  Handle space(Check(H5Dget_space(dset.id()), Where(name) + ": no dataspace"));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  return std::vector<uint64_t>(dims.begin(), dims.end());
}

uint64_t Group::CheckedElementCount(const std::string& name, const std::vector<uint64_t>& dims,
                                    uint64_t element_size) const {
  uint64_t count = 1, bytes = element_size;
  bool overflow = false;
  for (const uint64_t d : dims) {
    overflow |= __builtin_mul_overflow(count, d, &count);
    overflow |= __builtin_mul_overflow(bytes, d, &bytes);
  }
  // Deflate packs at most 1032 bytes into one, so no dataset holds more than that many times its
  // stored bytes (plus a chunk's slack); uncompressed ones hold exactly their stored bytes.
  constexpr uint64_t kMaxDeflateRatio = 1032, kSlack = uint64_t{1} << 20;
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  const uint64_t stored = H5Dget_storage_size(dset.id());
  if (overflow || bytes > stored * kMaxDeflateRatio + kSlack) {
    std::string shape;
    for (const uint64_t d : dims) shape += (shape.empty() ? "" : " x ") + std::to_string(d);
    throw FileError(Where(name) + ": its dimensions (" + shape + ") claim more data than its " + std::to_string(stored) +
                    " stored bytes can hold (corrupt file?)");
  }
  return count;
}

void Group::ReadRaw(const std::string& name, Type type, void* data, uint64_t count) const {
  if (!Has(name)) throw FileError(Where(name) + ": missing dataset '" + name + "'");
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  if (count == 0) return;
  CheckStatus(H5Dread(dset.id(), NativeType(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
              Where(name) + ": read failed (truncated or corrupt file?)");
}

void Group::ReadRowsRaw(const std::string& name, Type type, uint64_t first, uint64_t count, void* data) const {
  const std::vector<uint64_t> dims = Shape(name);
  if (dims.empty() || first + count > dims[0]) {
    throw FileError(Where(name) + ": rows [" + std::to_string(first) + ", " + std::to_string(first + count) +
                    ") requested, the dataset has " + std::to_string(dims.empty() ? 0 : dims[0]) +
                    " (truncated file?)");
  }
  if (count == 0) return;
  const hid_t dset = OpenDataset(name);
  Handle file_space(Check(H5Dget_space(dset), Where(name) + ": no dataspace"));
  std::vector<hsize_t> start(dims.size(), 0), extent(dims.begin(), dims.end());
  start[0] = first;
  extent[0] = count;
  CheckStatus(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr),
              Where(name) + ": selection");
  Handle memory_space(Check(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr),
                            Where(name) + ": memory space"));
  CheckStatus(H5Dread(dset, NativeType(type), memory_space.id(), file_space.id(), H5P_DEFAULT, data),
              Where(name) + ": read failed (truncated or corrupt file?)");
}

hid Group::OpenDataset(const std::string& name) const {
  auto it = open_datasets_.find(name);
  if (it != open_datasets_.end()) return it->second.id();
  // A chunk cache large enough for the biggest chunk of an episode dataset (observations).
  Handle access(Check(H5Pcreate(H5P_DATASET_ACCESS), "HDF5 property list"));
  H5Pset_chunk_cache(access.id(), 1031, 32u << 20, 1.0);
  Handle dset(Check(H5Dopen2(id(), name.c_str(), access.id()), Where(name) + ": cannot open dataset"));
  const hid_t result = dset.id();
  open_datasets_.emplace(name, std::move(dset));
  return result;
}

void Group::CreateExtendible(const std::string& name, Type type, const std::vector<uint64_t>& inner,
                             uint64_t chunk_rows, int deflate_level) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{std::max<uint64_t>(1, chunk_rows)};
  for (auto d : inner) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(std::max<uint64_t>(1, d));
  }
  Handle space(Check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()),
                     Where(name) + ": bad shape"));
  Handle props(Check(H5Pcreate(H5P_DATASET_CREATE), "HDF5 property list"));
  CheckStatus(H5Pset_chunk(props.id(), static_cast<int>(chunk.size()), chunk.data()), Where(name) + ": chunking");
  if (deflate_level > 0) {
    H5Pset_shuffle(props.id());
    H5Pset_deflate(props.id(), static_cast<unsigned>(deflate_level));
  }
  Handle dset(Check(H5Dcreate2(id(), name.c_str(), NativeType(type), space.id(), H5P_DEFAULT, props.id(),
                               H5P_DEFAULT),
                    Where(name) + ": cannot create dataset"));
}

void Group::AppendRaw(const std::string& name, Type type, const void* rows, uint64_t num_rows) {
  if (num_rows == 0) return;
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  Handle space(Check(H5Dget_space(dset.id()), Where(name) + ": no dataspace"));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  std::vector<hsize_t> new_dims = dims, start(dims.size(), 0), count = dims;
  new_dims[0] += num_rows;
  start[0] = dims[0];
  count[0] = num_rows;
  CheckStatus(H5Dset_extent(dset.id(), new_dims.data()), Where(name) + ": cannot extend");
  Handle file_space(Check(H5Dget_space(dset.id()), Where(name) + ": no dataspace"));
  CheckStatus(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
              Where(name) + ": selection");
  Handle memory_space(Check(H5Screate_simple(rank, count.data(), nullptr), Where(name) + ": memory space"));
  CheckStatus(H5Dwrite(dset.id(), NativeType(type), memory_space.id(), file_space.id(), H5P_DEFAULT, rows),
              Where(name) + ": append failed");
  // Closing writes the rows out of the dataset's chunk cache: a writer learns of a full disk at
  // the rows that did not fit, not when the whole file is closed.
  if (!dset.Close()) throw FileError(Where(name) + ": cannot write the rows (disk full?)");
}

namespace {
Handle CreateAttribute(hid_t owner, const std::string& name, hid_t type, const std::string& where) {
  if (H5Aexists(owner, name.c_str()) > 0) H5Adelete(owner, name.c_str());
  Handle space(Check(H5Screate(H5S_SCALAR), where + ": attribute space"));
  return Handle(Check(H5Acreate2(owner, name.c_str(), type, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                      where + ": cannot create attribute '" + name + "'"));
}

// A string attribute of a group or a dataset; `where` names the owner in messages.
void WriteStringAttribute(hid_t owner, const std::string& name, const std::string& value, const std::string& where) {
  // Variable-length UTF-8 strings: h5py reads them as str.
  Handle type(Check(H5Tcopy(H5T_C_S1), "HDF5 string type"));
  H5Tset_size(type.id(), H5T_VARIABLE);
  H5Tset_cset(type.id(), H5T_CSET_UTF8);
  Handle attr = CreateAttribute(owner, name, type.id(), where);
  const char* text = value.c_str();
  CheckStatus(H5Awrite(attr.id(), type.id(), &text), where + ": cannot write attribute '" + name + "'");
}

std::string ReadStringAttribute(hid_t owner, const std::string& name, const std::string& where) {
  if (H5Aexists(owner, name.c_str()) <= 0) throw FileError(where + ": missing attribute '" + name + "'");
  Handle attr(Check(H5Aopen(owner, name.c_str(), H5P_DEFAULT), where + ": cannot open attribute '" + name + "'"));
  Handle stored(Check(H5Aget_type(attr.id()), where + ": attribute type"));
  if (H5Tget_class(stored.id()) != H5T_STRING) {
    throw FileError(where + ": attribute '" + name + "' is not a string");
  }
  Handle type(Check(H5Tcopy(H5T_C_S1), "HDF5 string type"));
  if (H5Tis_variable_str(stored.id()) > 0) {
    H5Tset_size(type.id(), H5T_VARIABLE);
    H5Tset_cset(type.id(), H5Tget_cset(stored.id()));
    char* text = nullptr;
    CheckStatus(H5Aread(attr.id(), type.id(), &text), where + ": cannot read attribute '" + name + "'");
    std::string value = text ? text : "";
    Handle space(H5Aget_space(attr.id()));
    H5Dvlen_reclaim(type.id(), space.id(), H5P_DEFAULT, &text);
    return value;
  }
  const std::size_t size = H5Tget_size(stored.id());
  std::string value(size, '\0');
  H5Tset_size(type.id(), size);
  CheckStatus(H5Aread(attr.id(), type.id(), value.data()), where + ": cannot read attribute '" + name + "'");
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

constexpr const char* kChecksumAttribute = "fnv1a64";

std::string ChecksumOf(const float* data, uint64_t count) {
  // The bytes as stored: HDF5's native float32 on a little-endian machine.
  static_assert(std::endian::native == std::endian::little, "checksums are defined over little-endian bytes");
  Fnv1a64 hash;
  hash.Mix(data, count * sizeof(float));
  return hash.Hex();
}

// Files already warned about, so that a file without checksums is reported once, not per array.
void WarnWithoutChecksum(const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> warned;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!warned.insert(file).second) return;
  Log().warn("{}: its arrays carry no checksums (written before prefmarl stored them), so only non-finite values "
             "are refused; docs/formats.md, 'Checksums', says how to add them",
             file);
}

}  // namespace

void Group::SetAttribute(const std::string& name, const std::string& value) {
  WriteStringAttribute(id(), name, value, Where());
}

void Group::SetAttribute(const std::string& name, int64_t value) {
  Handle attr = CreateAttribute(id(), name, H5T_NATIVE_INT64, Where());
  CheckStatus(H5Awrite(attr.id(), H5T_NATIVE_INT64, &value), Where() + ": cannot write attribute '" + name + "'");
}

void Group::SetAttribute(const std::string& name, double value) {
  Handle attr = CreateAttribute(id(), name, H5T_NATIVE_DOUBLE, Where());
  CheckStatus(H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, &value), Where() + ": cannot write attribute '" + name + "'");
}

bool Group::HasAttribute(const std::string& name) const { return H5Aexists(id(), name.c_str()) > 0; }

std::string Group::GetStringAttribute(const std::string& name) const {
  return ReadStringAttribute(id(), name, Where());
}

int64_t Group::GetIntAttribute(const std::string& name) const {
  if (!HasAttribute(name)) throw FileError(Where() + ": missing attribute '" + name + "'");
  Handle attr(Check(H5Aopen(id(), name.c_str(), H5P_DEFAULT), Where() + ": cannot open attribute '" + name + "'"));
  int64_t value = 0;
  CheckStatus(H5Aread(attr.id(), H5T_NATIVE_INT64, &value), Where() + ": cannot read attribute '" + name + "'");
  return value;
}

double Group::GetDoubleAttribute(const std::string& name) const {
  if (!HasAttribute(name)) throw FileError(Where() + ": missing attribute '" + name + "'");
  Handle attr(Check(H5Aopen(id(), name.c_str(), H5P_DEFAULT), Where() + ": cannot open attribute '" + name + "'"));
  double value = 0;
  CheckStatus(H5Aread(attr.id(), H5T_NATIVE_DOUBLE, &value), Where() + ": cannot read attribute '" + name + "'");
  return value;
}

void Group::WriteChecked(const std::string& name, const std::vector<uint64_t>& shape, const float* data) {
  Write(name, shape, data);
  uint64_t count = 1;
  for (auto d : shape) count *= d;
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  WriteStringAttribute(dset.id(), kChecksumAttribute, ChecksumOf(data, count), Where(name));
}

std::vector<float> Group::ReadChecked(const std::string& name, std::vector<uint64_t>* shape) const {
  std::vector<uint64_t> dims;
  std::vector<float> values = Read<float>(name, &dims);
  Handle dset(Check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), Where(name) + ": cannot open dataset"));
  if (H5Aexists(dset.id(), kChecksumAttribute) > 0) {
    const std::string stored = ReadStringAttribute(dset.id(), kChecksumAttribute, Where(name));
    const std::string computed = ChecksumOf(values.data(), values.size());
    if (stored != computed) {
      throw FileError(Where(name) + ": the array does not match its checksum (fnv1a64 " + stored + " stored, " +
                      computed + " computed); the file is corrupt or was changed");
    }
  } else {
    WarnWithoutChecksum(file_);
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isfinite(values[i])) continue;
    const uint64_t cols = dims.size() == 2 && dims[1] > 0 ? dims[1] : 1;
    throw FileError(Where(name) + ": element [" + std::to_string(i / cols) + ", " + std::to_string(i % cols) + "] is " +
                    (std::isnan(values[i]) ? "nan" : "infinite") + "; a model's arrays must hold finite values");
  }
  if (shape) *shape = dims;
  return values;
}

File File::Create(const std::string& path) {
  SilenceHdf5();
  TemporaryFile temporary(path);
  // Closing the file closes every object still open in it, so that Commit() never renames a
  // file whose last writes are still waiting for a group or dataset handle to close.
  Handle access(Check(H5Pcreate(H5P_FILE_ACCESS), "HDF5 property list"));
  H5Pset_fclose_degree(access.id(), H5F_CLOSE_STRONG);
  Handle file(H5Fcreate(temporary.Temporary().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.id()));
  if (!file.valid()) throw FileError(path + ": cannot create the file (is the folder there and writable?)");
  return File(Group(std::move(file), path, "/"), std::move(temporary));
}

File File::OpenReadOnly(const std::string& path) {
  SilenceHdf5();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path + ": no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw FileError(path + ": not an HDF5 file (or truncated)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw FileError(path + ": cannot open as HDF5 (truncated or corrupt?)");
  return File(Group(std::move(file), path, "/"), std::nullopt);
}

void File::Flush() {
  if (root_.id() >= 0) H5Fflush(root_.id(), H5F_SCOPE_GLOBAL);
}

void File::Close() {
  Group closed(Handle(), root_.FileName(), "/");
  std::swap(root_, closed);
  Group to_close = std::move(closed);
}

void File::Commit() {
  if (!temporary_) return;
  const std::string path = temporary_->Path();
  if (H5Fflush(root_.id(), H5F_SCOPE_GLOBAL) < 0) throw FileError(path + ": cannot write the file (disk full?)");
  Close();
  temporary_->Commit();
  temporary_.reset();
}

File::~File() {
  // Never committed (an error or an interruption): the TemporaryFile drops the partial file once
  // HDF5 has closed it.
  if (temporary_) Close();
}

}  // namespace prefmarl::h5
