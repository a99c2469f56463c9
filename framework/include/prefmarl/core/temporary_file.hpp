// Files written under a temporary name and moved into place only when whole, so that a file under
// its final name is never a part of one: after an error, Ctrl-C, kill -9 or a power cut there is
// the old file or the new one. Every writer of a prefmarl file goes through this (WriteFileAtomically
// in config.hpp for text, h5::File::Create for HDF5).
#pragma once

#include <string>

namespace prefmarl {

// The temporary `path` + `suffix` of a file being written to `path`. The writer writes and closes
// the temporary, then calls Commit(). Destroying an uncommitted TemporaryFile removes the
// temporary; so does SIGINT or SIGTERM while it exists (the signal's default action then ends the
// process as before), so an interrupted command leaves no FILE.tmp behind.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::string path, const std::string& suffix = ".tmp");
  ~TemporaryFile();
  TemporaryFile(TemporaryFile&& other) noexcept;
  TemporaryFile& operator=(TemporaryFile&&) = delete;
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  const std::string& Path() const { return path_; }
  const std::string& Temporary() const { return temporary_; }
  // Syncs the closed temporary to disk, renames it to Path() and syncs the folder, so the rename
  // never reaches the disk before the data. Throws FileError naming the file.
  void Commit();

 private:
  std::string path_;
  std::string temporary_;
  int signal_slot_ = -1;  // its entry in the list removed on SIGINT / SIGTERM (-1: none)
  bool done_ = false;     // committed or moved from
};

}  // namespace prefmarl
