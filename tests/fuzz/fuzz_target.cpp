#include "fuzz_target.hpp"

#include <fstream>

#include "support/process.hpp"

namespace prefmarl::fuzz {

std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  static const std::string dir = testing::ProcessTempDir("fuzz");
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
  return path;
}

}  // namespace prefmarl::fuzz
