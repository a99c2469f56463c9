// Label files (label_io.hpp): every line through the agent-level, team-level and skip parsers, and the
// whole input as a file through the readers and the importer. A record that parses is written
// again and read back: the second line must equal the first, or a saved label would change on
// the next read.
#include <map>
#include <sstream>

#include "fuzz_target.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"

namespace prefmarl::fuzz {
namespace {

template <typename Record, typename Parse>
void CheckLine(const std::string& line, const std::string& where, Parse parse) {
  std::string written;
  try {
    written = ToJsonLine(parse(line, where));
  } catch (const Error&) {
    return;
  }
  Require(ToJsonLine(parse(written, where + " (written again)")) == written,
          "a written label line reads back the same");
}

}  // namespace
}  // namespace prefmarl::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace prefmarl;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const std::string where = "labels.jsonl:" + std::to_string(number);
    fuzz::CheckLine<LabelRecord>(line, where, ParseLabelLine);
    fuzz::CheckLine<TeamLabelRecord>(line, where, ParseTeamLabelLine);
    fuzz::CheckLine<SkipRecord>(line, where, ParseSkipLine);
  }
  const std::string path = fuzz::WriteInput(data, size, "labels.jsonl");
  try {
    ReadAnyLabelFile(path);
  } catch (const Error&) {
  }
  // The importer against a dataset of episodes 0..3 with 5 pursuers each, as `import-labels` sees it.
  try {
    ImportLabels(path, {{0, 5}, {1, 5}, {2, 5}, {3, 5}}, "in_circle", "human:fuzz");
  } catch (const Error&) {
  }
  return 0;
}
