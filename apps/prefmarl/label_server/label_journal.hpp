// A JSON Lines file that grows one line at a time and loses nothing acknowledged: Append()
// returns only when the line is written and synced to disk (fsync of the file, and of its folder
// when the file was new), so a server killed right after answering still has the line.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace prefmarl::cli {

class LabelJournal {
 public:
  // Opens `path` for appending, creating it (empty) when it does not exist, and takes its lock
  // (`path`.lock, holding the pid) for the journal's life: one writer per file. Throws FileError
  // naming the file and the system's reason when it cannot be opened or created, and
  // ConfigError naming the process that holds the lock.
  explicit LabelJournal(std::string path);
  ~LabelJournal();
  LabelJournal(const LabelJournal&) = delete;
  LabelJournal& operator=(const LabelJournal&) = delete;

  // Appends `line` (no newline in it) and a newline; throws FileError naming the file on failure.
  void Append(const std::string& line);
  // Replaces the file by a copy without its last non-empty line (temporary file, synced, renamed,
  // folder synced). Throws FileError when there is no line to remove.
  void RemoveLast();

  // A last line without its newline: a write cut short (power loss, full disk), never
  // acknowledged, or a complete line of a file written by hand. The caller looks at it and the
  // lines before it and either cuts it off (Drop) or ends it with its newline (Keep); Append()
  // refuses while neither was done.
  const std::string& UnfinishedLine() const { return unfinished_line_; }
  // The file's lines before the unfinished one (each without its newline).
  const std::vector<std::string>& FinishedLines() const { return finished_lines_; }
  void DropUnfinishedLine();
  void KeepUnfinishedLine();

  const std::string& Path() const { return path_; }

 private:
  void OpenForAppend();
  std::string path_;
  std::vector<std::string> finished_lines_;
  std::string unfinished_line_;
  int fd_ = -1;
  std::shared_ptr<const int> lock_;
};

}  // namespace prefmarl::cli
