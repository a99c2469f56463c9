// Guards for the files a command writes: an output must not be one of the command's own inputs,
// and must not replace a file of another kind (an episode dataset with labels, a policy with
// episodes). Commands call CheckOutputFile() before they read or write anything.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace prefmarl {

enum class FileKind {
  kEpisodeDataset,  // HDF5, root attribute format = prefmarl.episodes
  kLabelFile,       // JSON Lines whose first object has an "episode" key
  kModel,           // HDF5 checkpoint, policy or network parameters (a component identity or nn format)
  kSvg,             // text starting with <?xml or <svg
};
// "episode dataset", "label file", "model", "SVG figure".
const char* ToString(FileKind kind);

// What the existing file `path` holds, judged from its content; nullopt for none of the kinds
// above (or a file that cannot be read).
std::optional<FileKind> DetectFileKind(const std::string& path);

// A path a command reads, with the flag that gave it (for messages).
struct NamedInput {
  std::string flag;  // "--episodes"
  std::string path;
};

// Refuses (ConfigError) writing a `kind` file to `output` (given with `flag`) when it is the same
// file as one of `inputs` (also through another path, a symbolic or a hard link), or when it exists
// and holds something other than a `kind` file (an empty file counts as any kind). Replacing an
// existing `kind` file is allowed and logged.
void CheckOutputFile(const std::string& output, FileKind kind, const std::vector<NamedInput>& inputs,
                     const std::string& flag = "--out");

}  // namespace prefmarl
