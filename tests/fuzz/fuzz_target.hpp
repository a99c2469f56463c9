// What the fuzz targets of this folder share. Each target is one LLVMFuzzerTestOneInput: built with
// libFuzzer (PREFMARL_BUILD_FUZZERS, scripts/fuzz.sh) it searches for inputs; built without, it is
// linked with replay_main.cpp and runs the committed corpus as a test of the normal suite.
// A target catches prefmarl::Error, the clear refusal every bad input must get; anything else
// escaping (another exception, a crash, a sanitizer report, a failed Require) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace prefmarl::fuzz {

// Stops the process on a broken invariant, as a sanitizer report would.
inline void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz: invariant broken: %s\n", what);
    std::abort();
  }
}

// Writes the input to `name` in a folder of this process (libFuzzer runs one input at a time) and
// returns the file's path, for readers that take a path.
std::string WriteInput(const uint8_t* data, size_t size, const std::string& name);

}  // namespace prefmarl::fuzz
