#include "prefmarl/core/output_file.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace fs = std::filesystem;

namespace {

constexpr char kHdf5Signature[] = "\x89HDF\r\n\x1a\n";

std::optional<FileKind> DetectHdf5Kind(const std::string& path) {
  try {
    const h5::File file = h5::File::OpenReadOnly(path);
    const h5::Group& root = file.Root();
    if (root.HasAttribute("format")) {
      const std::string format = root.GetStringAttribute("format");
      if (format == kEpisodeFormatName) return FileKind::kEpisodeDataset;
      if (format == "prefmarl.nn.parameters") return FileKind::kModel;
    }
    if (root.HasAttribute("interface")) return FileKind::kModel;
    for (const auto& child : root.Children()) {
      if (root.OpenGroup(child).HasAttribute("interface")) return FileKind::kModel;
    }
  } catch (const FileError&) {
  }
  return std::nullopt;
}

// Every entry under `folder`, its subfolders' too (links to folders are not followed). The other
// ranks of a job write and rename in the folder while one rank walks it: an entry that vanishes
// mid-walk cannot be a link to an input any more, so it is passed over, not an error.
std::vector<fs::path> FilesUnder(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    files.push_back(it->path());
    std::error_code kind;
    if (!it->is_symlink(kind) && it->is_directory(kind)) {
      const std::vector<fs::path> inner = FilesUnder(it->path());
      files.insert(files.end(), inner.begin(), inner.end());
    }
  }
  return files;
}

// `path` made absolute and normal, its symbolic links resolved as far as it exists, without a
// trailing separator: two paths of one file compare equal.
fs::path Resolved(const std::string& path) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) resolved = fs::absolute(path, ec).lexically_normal();
  if (resolved.filename().empty()) resolved = resolved.parent_path();
  return resolved;
}

// Whether `a` and `b` are one file: the same resolved path, or the same inode (a hard link).
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  return Resolved(a) == Resolved(b) || fs::equivalent(a, b, ec);
}

// Whether the resolved `path` is `folder` or lies in it.
bool IsWithin(const fs::path& path, const fs::path& folder) {
  return std::mismatch(folder.begin(), folder.end(), path.begin(), path.end()).first == folder.end();
}

std::string WithArticle(FileKind kind) {
  const bool vowel = kind == FileKind::kEpisodeDataset || kind == FileKind::kSvg;  // "an SVG figure"
  return (vowel ? "an " : "a ") + std::string(ToString(kind));
}

}  // namespace

const char* ToString(FileKind kind) {
  switch (kind) {
    case FileKind::kEpisodeDataset: return "episode dataset";
    case FileKind::kLabelFile: return "label file";
    case FileKind::kModel: return "model";
    case FileKind::kSvg: return "SVG figure";
  }
  return "?";
}

std::optional<FileKind> DetectFileKind(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string head(8, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head == std::string(kHdf5Signature, 8)) return DetectHdf5Kind(path);
  in.clear();
  in.seekg(0);
  std::string line;
  while (std::getline(in, line) && line.find_first_not_of(" \t\r") == std::string::npos) {
  }
  const std::size_t start = line.find_first_not_of(" \t\r\xef\xbb\xbf");
  if (start == std::string::npos) return std::nullopt;
  if (line.compare(start, 5, "<?xml") == 0 || line.compare(start, 4, "<svg") == 0) return FileKind::kSvg;
  const nlohmann::json object = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  // An agent-level record or skip ("episode"), a team-level record ("better") or skip ("episodes").
  if (object.is_object() && (object.contains("episode") || object.contains("better") || object.contains("episodes"))) {
    return FileKind::kLabelFile;
  }
  return std::nullopt;
}

void CheckOutputFile(const std::string& output, FileKind kind, const std::vector<NamedInput>& inputs,
                     const std::string& flag) {
  std::error_code ec;
  if (!fs::exists(output, ec)) return;
  for (const auto& input : inputs) {
    if (!input.path.empty() && SameFile(output, input.path)) {
      throw ConfigError(flag + " " + output + " is the same file as " + input.flag + " " + input.path +
                        "; writing it would replace the input: choose another " + flag);
    }
  }
  if (fs::is_directory(output, ec)) throw ConfigError(flag + " " + output + " is a folder; give a file name");
  if (fs::is_regular_file(output, ec) && fs::file_size(output, ec) == 0) return;
  const std::optional<FileKind> found = DetectFileKind(output);
  if (found != kind) {
    const std::string what = found ? WithArticle(*found) + ", not " + WithArticle(kind) : "not " + WithArticle(kind);
    throw ConfigError(flag + " " + output + " exists and is " + what + "; choose another " + flag +
                      " (or remove the file first)");
  }
  Log().info("{} {}: replacing the existing {}", flag, output, ToString(kind));
}

void CheckOutputFolder(const std::string& folder, const std::vector<NamedInput>& inputs,
                       const std::vector<std::string>& owned, const std::string& flag) {
  const fs::path root = Resolved(folder);
  const std::string advice = ", an input of the command; a folder a command writes never holds its inputs: choose "
                             "another " + flag + " (or move the input out of " + folder + ")";
  std::error_code ec;
  for (const auto& input : inputs) {
    if (input.path.empty() || !fs::exists(input.path, ec)) continue;
    const std::string named = input.flag + " " + input.path;
    if (SameFile(folder, input.path)) {
      throw ConfigError(flag + " " + folder + " is the same file as " + named +
                        "; writing the folder would replace the input: choose another " + flag);
    }
    const fs::path resolved = Resolved(input.path);
    if (IsWithin(resolved, root)) {
      const fs::path inside = resolved.lexically_relative(root);
      if (std::find(owned.begin(), owned.end(), inside.begin()->string()) == owned.end()) {
        throw ConfigError(flag + " " + folder + " holds " + named + advice);
      }
      throw ConfigError(flag + " " + folder + ": writing " + (fs::path(folder) / inside).string() + " would replace " +
                        named + advice);
    }
    // A link to the input under a name the command writes: appending to it (log.txt, metrics.csv)
    // would change the input.
    for (const auto& name : owned) {
      const fs::path path = fs::path(folder) / name;
      const std::vector<fs::path> files = fs::is_directory(path, ec) ? FilesUnder(path) : std::vector<fs::path>{path};
      for (const auto& file : files) {
        if (fs::equivalent(file, input.path, ec)) {
          throw ConfigError(flag + " " + folder + ": writing " + file.string() + " would replace " + named +
                            " (the same file, through a link)" + advice);
        }
      }
    }
  }
}

}  // namespace prefmarl
