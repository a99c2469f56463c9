#include "label_journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/run.hpp"

namespace prefmarl::cli {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw FileError(path + ": " + what + ": " + std::strerror(errno));
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteAll(int fd, const std::string& text, const std::string& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) Fail(path, "write failed");
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) Fail(path, "fsync failed");
}

// A new or renamed directory entry is durable only once its folder is synced.
void SyncFolderOf(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string folder = parent.empty() ? std::string(".") : parent.string();
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) Fail(folder, "cannot open folder to sync it");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) Fail(folder, "fsync of the folder failed");
}

}  // namespace

LabelJournal::LabelJournal(std::string path) : path_(std::move(path)) {
  // Opened first (created when new), so that an output that cannot be written is refused before
  // anything is labelled rather than at the first save.
  OpenForAppend();
  try {
    lock_ = LockFile(path_ + ".lock", path_, "stop the label-server writing it, or give another --out");
    std::istringstream text(ReadAll(path_));
    std::string line;
    while (std::getline(text, line)) {
      if (text.eof()) {
        unfinished_line_ = line;  // getline hit the end before a newline
      } else {
        finished_lines_.push_back(line);
      }
    }
  } catch (...) {
    ::close(fd_);  // no destructor runs for an object whose constructor throws
    throw;
  }
}

void LabelJournal::DropUnfinishedLine() {
  if (unfinished_line_.empty()) return;
  const off_t keep = static_cast<off_t>(std::filesystem::file_size(path_) - unfinished_line_.size());
  if (::ftruncate(fd_, keep) != 0 || ::fsync(fd_) != 0) Fail(path_, "cannot cut off the unfinished last line");
  unfinished_line_.clear();
}

void LabelJournal::KeepUnfinishedLine() {
  if (unfinished_line_.empty()) return;
  WriteAll(fd_, "\n", path_);
  finished_lines_.push_back(unfinished_line_);
  unfinished_line_.clear();
}

LabelJournal::~LabelJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void LabelJournal::OpenForAppend() {
  const bool existed = std::filesystem::exists(path_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail(path_, "cannot open for appending");
  if (::fsync(fd_) != 0) Fail(path_, "fsync failed");
  if (!existed) SyncFolderOf(path_);
}

void LabelJournal::Append(const std::string& line) {
  if (!unfinished_line_.empty()) throw FileError(path_ + ": ends in an unfinished line; nothing is appended after it");
  WriteAll(fd_, line + "\n", path_);
}

void LabelJournal::RemoveLast() {
  std::string text = ReadAll(path_);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\r')) text.pop_back();
  if (text.empty()) throw FileError(path_ + ": holds no record to remove");
  const std::size_t cut = text.rfind('\n');
  text = cut == std::string::npos ? std::string() : text.substr(0, cut + 1);

  const std::string temporary = path_ + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail(temporary, "cannot create");
  try {
    WriteAll(fd, text, temporary);
  } catch (...) {
    ::close(fd);
    std::remove(temporary.c_str());
    throw;
  }
  ::close(fd);
  if (std::rename(temporary.c_str(), path_.c_str()) != 0) {
    const int saved = errno;
    std::remove(temporary.c_str());
    errno = saved;
    Fail(path_, "cannot move the shortened file into place");
  }
  SyncFolderOf(path_);
  ::close(fd_);
  fd_ = -1;
  OpenForAppend();
}

}  // namespace prefmarl::cli
