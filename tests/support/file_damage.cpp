#include "support/file_damage.hpp"

#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

namespace prefmarl::testing {

void PatchArrayInFile(const std::string& path, const float* values, std::size_t count, std::size_t at,
                      const std::string& patch) {
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t offset = bytes.find(std::string(reinterpret_cast<const char*>(values), count * sizeof(float)));
  ASSERT_NE(offset, std::string::npos) << "the array's bytes are not in " << path;
  ASSERT_LE(at + patch.size(), count * sizeof(float));
  bytes.replace(offset + at, patch.size(), patch);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

void FlipArrayMiddle(const std::string& path, const float* values, std::size_t count) {
  const std::size_t middle = count * sizeof(float) / 2 - 8;
  std::string flipped(reinterpret_cast<const char*>(values) + middle, 16);
  for (char& byte : flipped) byte = static_cast<char>(~byte);
  PatchArrayInFile(path, values, count, middle, flipped);
}

}  // namespace prefmarl::testing
