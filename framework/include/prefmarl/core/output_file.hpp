// Guards for the files a command writes: an output must not be one of the command's own inputs,
// and must not replace a file of another kind (an episode dataset with labels, a policy with
// episodes); a folder a command writes (a run, a reproduction, a sweep) must not hold any of its
// inputs. Commands call CheckOutputFile() / CheckOutputFolder() before they read or write anything.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace prefmarl {

enum class FileKind {
  kEpisodeDataset,  // HDF5, root attribute format = prefmarl.episodes
  kLabelFile,       // JSON Lines whose first object has an "episode", "better" or "episodes" key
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

// Refuses (ConfigError) writing into the folder `folder` (given with `flag`) when it holds one of
// `inputs`: a folder a command writes is made fresh or resumed, never shared with the command's
// inputs. `owned` are the names (files and subfolders) the command writes in it. Refused: an
// input that is the folder, one whose path lies in the folder, and one that is the same file
// (through a hard or symbolic link) as a file under an owned name. The message names the input
// and the file that would be written over it (the folder when the input is under a name the
// command does not write). Inputs that do not exist are skipped (their readers report them).
void CheckOutputFolder(const std::string& folder, const std::vector<NamedInput>& inputs,
                       const std::vector<std::string>& owned, const std::string& flag = "--out");

}  // namespace prefmarl
