// A thin RAII layer over the HDF5 C library, shared by every file prefmarl writes in HDF5
// (episode datasets, network parameters, checkpoints). Every failure throws FileError naming the
// file and the object; HDF5's own error stack printing is switched off.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "prefmarl/core/temporary_file.hpp"

namespace prefmarl::h5 {

using hid = int64_t;  // hid_t

// Element types stored in files.
enum class Type { kFloat32, kFloat64, kInt8, kUInt8, kInt32, kInt64, kUInt64 };
template <typename T> constexpr Type TypeOf();
template <> constexpr Type TypeOf<float>() { return Type::kFloat32; }
template <> constexpr Type TypeOf<double>() { return Type::kFloat64; }
template <> constexpr Type TypeOf<int8_t>() { return Type::kInt8; }
template <> constexpr Type TypeOf<uint8_t>() { return Type::kUInt8; }
template <> constexpr Type TypeOf<int32_t>() { return Type::kInt32; }
template <> constexpr Type TypeOf<int64_t>() { return Type::kInt64; }
template <> constexpr Type TypeOf<uint64_t>() { return Type::kUInt64; }

// An open HDF5 object id, closed on destruction.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid id) : id_(id) {}
  Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();
  // Closes the object now; false when HDF5 reports a failure (a write it held back, such as a
  // dataset's cached chunk, failed: a full disk). The destructor closes without telling.
  bool Close();
  hid id() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid id_ = -1;
};

// A group (or the file's root group) through which datasets and attributes are read and written.
class Group {
 public:
  Group(Handle handle, std::string file, std::string path)
      : handle_(std::move(handle)), file_(std::move(file)), path_(std::move(path)) {}
  const std::string& Path() const { return path_; }
  const std::string& FileName() const { return file_; }
  hid id() const { return handle_.id(); }

  bool Has(const std::string& name) const;
  Group CreateGroup(const std::string& name);
  Group OpenGroup(const std::string& name) const;
  std::vector<std::string> Children() const;

  // Fixed-size dataset of `shape` (row-major). Compressed (shuffle + deflate) when chunked.
  template <typename T>
  void Write(const std::string& name, const std::vector<uint64_t>& shape, const T* data) {
    WriteRaw(name, shape, TypeOf<T>(), data);
  }
  // Reads a whole dataset; `shape` receives its dimensions.
  template <typename T>
  std::vector<T> Read(const std::string& name, std::vector<uint64_t>* shape = nullptr) const {
    std::vector<uint64_t> dims = Shape(name);
    const uint64_t count = CheckedElementCount(name, dims, sizeof(T));
    std::vector<T> out(count);
    ReadRaw(name, TypeOf<T>(), out.data(), count);
    if (shape) *shape = dims;
    return out;
  }
  std::vector<uint64_t> Shape(const std::string& name) const;
  // The number of elements of dataset `name` of dimensions `dims`, refused (FileError naming the
  // dataset) when they claim more bytes of `element_size` than its stored bytes can hold: the
  // dimensions are read from the file, and a corrupt header must not become a huge allocation.
  uint64_t CheckedElementCount(const std::string& name, const std::vector<uint64_t>& dims, uint64_t element_size) const;

  // A float32 array of a model file (network parameters, optimizer state) with its checksum: the
  // dataset's attribute `fnv1a64`, 16 hex digits of the 64-bit FNV-1a hash of its raw bytes
  // (docs/formats.md, "Checksums").
  void WriteChecked(const std::string& name, const std::vector<uint64_t>& shape, const float* data);
  // Reads it back, refusing (FileError naming the file and the dataset) a non-finite value or
  // bytes that do not match the checksum. A dataset without a checksum (a file written before they
  // were stored) is checked for non-finite values only, with a warning logged once per file.
  std::vector<float> ReadChecked(const std::string& name, std::vector<uint64_t>* shape = nullptr) const;
  // Reads rows [first, first + count) along the first dimension (the whole trailing extent).
  // Throws FileError naming the dataset when the rows are not all there.
  template <typename T>
  std::vector<T> ReadRows(const std::string& name, uint64_t first, uint64_t count) const {
    const std::vector<uint64_t> dims = Shape(name);
    const uint64_t row_size = dims.empty() ? 1 : CheckedElementCount(name, dims, sizeof(T)) / std::max<uint64_t>(dims[0], 1);
    // Rows past the end are refused by ReadRowsRaw before anything is read into `out`.
    std::vector<T> out(std::min(count, dims.empty() ? 0 : dims[0]) * row_size);
    ReadRowsRaw(name, TypeOf<T>(), first, count, out.data());
    return out;
  }

  // Extendible dataset whose first dimension grows: created with `inner` trailing dimensions and
  // `chunk_rows` rows per chunk (compressed), then Append() adds rows.
  void CreateExtendible(const std::string& name, Type type, const std::vector<uint64_t>& inner,
                        uint64_t chunk_rows, int deflate_level = 4);
  template <typename T>
  void Append(const std::string& name, const T* rows, uint64_t num_rows) {
    AppendRaw(name, TypeOf<T>(), rows, num_rows);
  }

  // Attributes on this group.
  void SetAttribute(const std::string& name, const std::string& value);
  void SetAttribute(const std::string& name, int64_t value);
  void SetAttribute(const std::string& name, double value);
  bool HasAttribute(const std::string& name) const;
  std::string GetStringAttribute(const std::string& name) const;
  int64_t GetIntAttribute(const std::string& name) const;
  double GetDoubleAttribute(const std::string& name) const;

  // "file.h5:/group/name", for messages.
  std::string Where(const std::string& name = "") const;

 private:
  void WriteRaw(const std::string& name, const std::vector<uint64_t>& shape, Type type, const void* data);
  void ReadRaw(const std::string& name, Type type, void* data, uint64_t count) const;
  void ReadRowsRaw(const std::string& name, Type type, uint64_t first, uint64_t count, void* data) const;
  void AppendRaw(const std::string& name, Type type, const void* rows, uint64_t num_rows);

  // An open dataset of this group, kept open for the group's lifetime so that HDF5's chunk cache
  // (per open dataset) serves consecutive ReadRows() calls without decompressing a chunk again.
  hid OpenDataset(const std::string& name) const;

  Handle handle_;
  std::string file_;
  std::string path_;
  mutable std::map<std::string, Handle> open_datasets_;
};

// An open HDF5 file. Create() writes to `path` + ".tmp" until Commit() closes it (every object
// of the file with it), syncs it and renames it into place, so an interrupted writer never leaves
// a half-written file under the final name (temporary_file.hpp).
class File {
 public:
  static File Create(const std::string& path);
  // Throws FileError naming the file when it is missing, unreadable or not HDF5.
  static File OpenReadOnly(const std::string& path);
  File(File&&) noexcept = default;
  ~File();

  Group& Root() { return root_; }
  const Group& Root() const { return root_; }
  void Flush();
  // Flushes and closes the file, also while groups or datasets of it are still open (they become
  // invalid), then moves the temporary into place (files from Create() only).
  void Commit();

 private:
  File(Group root, std::optional<TemporaryFile> temporary)
      : root_(std::move(root)), temporary_(std::move(temporary)) {}
  void Close();
  Group root_;
  std::optional<TemporaryFile> temporary_;  // files from Create() until committed
};

}  // namespace prefmarl::h5
