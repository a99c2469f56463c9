#include "prefmarl/core/temporary_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

// The temporaries a signal handler removes. Fixed storage, because a handler may only call
// async-signal-safe functions (unlink) and read memory that is already there.
constexpr int kSignalSlots = 64;
constexpr std::size_t kMaxPath = 4096;
struct SignalSlot {
  std::atomic<bool> used{false};
  char path[kMaxPath];
};
std::array<SignalSlot, kSignalSlots> g_slots;

extern "C" void RemoveTemporariesAndDie(int signal_number) {
  for (auto& slot : g_slots) {
    if (slot.used.load(std::memory_order_acquire)) ::unlink(slot.path);
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

// Installs the handler for SIGINT and SIGTERM once, where nobody else handles them.
void InstallHandler() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int signal_number : {SIGINT, SIGTERM}) {
      struct sigaction current {};
      if (sigaction(signal_number, nullptr, &current) != 0 || current.sa_handler != SIG_DFL) continue;
      struct sigaction action {};
      action.sa_handler = RemoveTemporariesAndDie;
      sigemptyset(&action.sa_mask);
      sigaction(signal_number, &action, nullptr);
    }
  });
}

int Register(const std::string& temporary) {
  if (temporary.size() >= kMaxPath) return -1;
  InstallHandler();
  static std::mutex mutex;  // writers only; the handler reads `used` alone
  std::lock_guard<std::mutex> lock(mutex);
  for (int i = 0; i < kSignalSlots; ++i) {
    if (g_slots[i].used.load(std::memory_order_relaxed)) continue;
    std::memcpy(g_slots[i].path, temporary.c_str(), temporary.size() + 1);
    g_slots[i].used.store(true, std::memory_order_release);
    return i;
  }
  return -1;  // more temporaries at once than slots: these are not removed on a signal
}

void Unregister(int slot) {
  if (slot >= 0) g_slots[slot].used.store(false, std::memory_order_release);
}

// fsync of `path` (a file or a folder); false when it cannot be opened or synced.
bool Sync(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  return synced;
}

}  // namespace

TemporaryFile::TemporaryFile(std::string path, const std::string& suffix)
    : path_(std::move(path)), temporary_(path_ + suffix), signal_slot_(Register(temporary_)) {}

TemporaryFile::TemporaryFile(TemporaryFile&& other) noexcept
    : path_(std::move(other.path_)),
      temporary_(std::move(other.temporary_)),
      signal_slot_(other.signal_slot_),
      done_(other.done_) {
  other.signal_slot_ = -1;
  other.done_ = true;
}

TemporaryFile::~TemporaryFile() {
  if (done_) return;
  std::remove(temporary_.c_str());
  Unregister(signal_slot_);
}

void TemporaryFile::Commit() {
  if (done_) return;
  if (!Sync(temporary_, O_RDONLY)) {
    throw FileError(path_ + ": cannot sync the finished file " + temporary_ + " to disk: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(temporary_, path_, ec);
  if (ec) throw FileError(path_ + ": cannot move the finished file into place: " + ec.message());
  done_ = true;
  Unregister(signal_slot_);
  // The rename itself reaches the disk with the folder's entry.
  const std::filesystem::path folder = std::filesystem::path(path_).parent_path();
  Sync(folder.empty() ? "." : folder.string(), O_RDONLY | O_DIRECTORY);
}

}  // namespace prefmarl
