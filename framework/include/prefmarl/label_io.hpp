// Label records on disk: JSON Lines, one record (one episode, one criterion) a line, schema
// version kLabelSchemaVersion (docs/formats.md, "Label records"). The writer is atomic; the reader
// and the importer validate every line and name the file and line of the first problem
// (FileError), so a bad file is refused as a whole and nothing is half-read.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/labels.hpp"

namespace prefmarl {

// "good" / "poor"; throws FileError(`where` + the value + the valid ones) otherwise.
Verdict VerdictFromString(const std::string& text, const std::string& where);

// One record as one line of JSON (no newline). Unset evidence fields (-1, NaN) are left out.
std::string ToJsonLine(const LabelRecord& record);
// Parses and validates one line; `where` ("labels.jsonl:7") prefixes every message. A key given
// twice in one object is refused, and so is a team-level record, named as one.
LabelRecord ParseLabelLine(const std::string& line, const std::string& where);

// Writes the records to `path` (temporary file, then rename).
void WriteLabelFile(const std::string& path, std::span<const LabelRecord> records);
// Reads every record of `path`; empty lines are skipped. Refuses the file on the first invalid
// line, and on two records for the same episode and criterion (naming both lines).
std::vector<LabelRecord> ReadLabelFile(const std::string& path);

// Labels from outside (a person, a spreadsheet, another tool), checked against the dataset they
// are meant for. Each line of `path` is either a label record (as above) or one agent's verdict:
//   {"episode": 12, "pursuer": 3, "verdict": "poor", "evidence": [...]}   (evidence optional)
// Optional "criterion" in a line must equal `criterion`; optional "dataset" (a dataset
// fingerprint) must be the same in every line that has one, and is returned in every record
// (empty when no line names one) for the caller to check with MatchLabelsToDataset(); label
// records that name none (an old label file) are imported with a warning. Refused, with file and line: an episode
// id that is not a key of `pursuers_by_episode`, a pursuer index outside [0, P), an unknown
// verdict, two different verdicts for one agent, and an episode with some pursuers unlabelled.
// Returns one record per labelled episode (ascending id), criterion `criterion`, source `source`
// ("import" or "human:<name>"), or with `source` empty the source of the label record that gave
// the episode, and "import" for an episode of verdict lines.
std::vector<LabelRecord> ImportLabels(const std::string& path, const std::map<int64_t, int>& pursuers_by_episode,
                                      const std::string& criterion, const std::string& source = "");

// Team-level records (labels.hpp), JSON Lines like the agent-level ones:
//   {"schema":1,"criterion":"in_circle","source":"human:ana","dataset":"<fingerprint>","better":4,"worse":5}
// ("dataset" optional, as in label records).
std::string ToJsonLine(const TeamLabelRecord& record);
// Parses and validates one line (better != worse, both >= 0); `where` prefixes every message. An
// agent-level record is refused, named as one.
TeamLabelRecord ParseTeamLabelLine(const std::string& line, const std::string& where);
// Reads every record of `path` (empty lines skipped). Refuses the file on the first invalid line
// and on two records of the same two episodes and criterion (naming both lines).
std::vector<TeamLabelRecord> ReadTeamLabelFile(const std::string& path);
// Writes the records to `path` (temporary file, then rename), as WriteLabelFile() does.
void WriteTeamLabelFile(const std::string& path, std::span<const TeamLabelRecord> records);

// The records of a label file of either kind: agent-level label records (a verdict per pursuer)
// or team-level records (which of two episodes did better); a file holds one kind.
struct LabelFileRecords {
  std::vector<LabelRecord> agent;
  std::vector<TeamLabelRecord> team;
};
// Reads `path` with ReadLabelFile() or ReadTeamLabelFile(), as its first record is an agent-level
// or a team-level one (it has "better" and "worse"). A record of the other kind is refused
// naming the file, both lines and both kinds.
LabelFileRecords ReadAnyLabelFile(const std::string& path);

}  // namespace prefmarl
