// Episode files (episode_io.hpp) changed on disk: the input is written to a file and opened with
// EpisodeReader, and every episode it lists is read. Opening or reading refuses a broken file with
// a FileError; nothing else may happen (a crash, a read past a buffer, an allocation the size of a
// corrupted count).
#include <algorithm>

#include "fuzz_target.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace prefmarl;
  try {
    const EpisodeReader reader(fuzz::WriteInput(data, size, "episodes.h5"));
    for (int64_t i = 0; i < reader.NumEpisodes(); ++i) reader.Read(i);
    reader.Fingerprint();
  } catch (const Error&) {
  }
  return 0;
}
