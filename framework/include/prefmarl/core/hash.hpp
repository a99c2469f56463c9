// 64-bit FNV-1a: a small, stable hash of bytes (the same on every platform and run), for
// fingerprints of datasets and of a run's input files, checksums of model arrays and keys of
// pipeline stages; it finds corruption and replaced files, it is not for security.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace prefmarl {

class Fnv1a64 {
 public:
  void Mix(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ULL;
    }
  }
  void Mix(std::string_view text) { Mix(text.data(), text.size()); }
  uint64_t Value() const { return hash_; }
  // 16 lower-case hex digits.
  std::string Hex() const;

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

// 16 hex digits of the FNV-1a hash of a file's bytes: what a run records of each file it reads, so
// that a resume notices a file replaced under the same name. Throws FileError naming the file
// when it cannot be read.
std::string FileFingerprint(const std::string& path);

}  // namespace prefmarl
