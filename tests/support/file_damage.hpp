// Damaging a file the way a failing disk or a careless edit would, for tests of what a loader
// refuses.
#pragma once

#include <cstddef>
#include <string>

namespace prefmarl::testing {

// Writes `patch` over the stored bytes of an array (its `count` float32 values, found in the file
// by their bytes), starting `at` bytes into them; every other byte of the file stays as it was.
// Fails the calling test when the array's bytes are not in the file.
void PatchArrayInFile(const std::string& path, const float* values, std::size_t count, std::size_t at,
                      const std::string& patch);
// Flips 16 bytes in the middle of the array.
void FlipArrayMiddle(const std::string& path, const float* values, std::size_t count);

}  // namespace prefmarl::testing
