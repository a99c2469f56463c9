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

#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/labels.hpp"

namespace prefmarl {

// "good" / "poor"; throws FileError(`where` + the value + the valid ones) otherwise.
Verdict VerdictFromString(const std::string& text, const std::string& where);

// One record as one line of JSON (no newline). Unset evidence fields (-1, NaN) are left out.
std::string ToJsonLine(const LabelRecord& record);
// Parses and validates one line; `where` ("labels.jsonl:7") prefixes every message. A key given
// twice in one object is refused, and so are a team-level record and a skip record, named as such.
LabelRecord ParseLabelLine(const std::string& line, const std::string& where);

// Writes the records to `path` (temporary file, then rename).
void WriteLabelFile(const std::string& path, std::span<const LabelRecord> records);
// Reads every label record of `path`; empty lines are skipped, and so are skip records (checked,
// then passed over: they hold no verdict). Refuses the file on the first invalid line, and on two
// records (skips included) for the same episode and criterion (naming both lines).
std::vector<LabelRecord> ReadLabelFile(const std::string& path);

// Labels from outside (a person, a spreadsheet, another tool), checked against the dataset they
// are meant for. Each line of `path` is either a label record (as above) or one agent's verdict:
//   {"episode": 12, "agent": 3, "verdict": "poor", "evidence": [...]}   (evidence optional)
// Optional "criterion" in a line must equal `criterion`; optional "dataset" (a dataset
// fingerprint) must be the same in every line that has one, and is returned in every record
// (empty when no line names one) for the caller to check with MatchLabelsToDataset(); skip records
// are passed over (a skipped episode is not imported unless verdict lines label it); label
// records that name none (an old label file) are imported with a warning. Refused, with file and line: an episode
// id that is not a key of `agents_by_episode`, an agent index outside [0, P), an unknown
// verdict, two different verdicts for one agent, and an episode with some agents unlabelled.
// `agent_noun`, when not empty, is a second key for the agent: the word the dataset's environment
// uses for its learning agents (EpisodeStyle::learning_agent, RecordedStyle()), so that a person's
// file may say what the pictures say; a line may not give both.
// Returns one record per labelled episode (ascending id), criterion `criterion`, source `source`
// ("import" or "human:<name>"), or with `source` empty the source of the label record that gave
// the episode, and "import" for an episode of verdict lines.
std::vector<LabelRecord> ImportLabels(const std::string& path, const std::map<int64_t, int>& agents_by_episode,
                                      const std::string& criterion, const std::string& source = "",
                                      const std::string& agent_noun = "");

// Team-level records (labels.hpp), JSON Lines like the agent-level ones:
//   {"schema":1,"criterion":"in_circle","source":"human:ana","dataset":"<fingerprint>","better":4,"worse":5}
// ("dataset" optional, as in label records).
std::string ToJsonLine(const TeamLabelRecord& record);
// Parses and validates one line (better != worse, both >= 0); `where` prefixes every message. An
// agent-level record is refused, named as one.
TeamLabelRecord ParseTeamLabelLine(const std::string& line, const std::string& where);
// Writes the records to `path` (temporary file, then rename), as WriteLabelFile does.
void WriteTeamLabelFile(const std::string& path, std::span<const TeamLabelRecord> records);
// Reads every record of `path` (empty lines and skip records passed over, as ReadLabelFile does).
// Refuses the file on the first invalid line and on two records of the same two episodes and
// criterion (naming both lines).
std::vector<TeamLabelRecord> ReadTeamLabelFile(const std::string& path);

// Skip records (labels.hpp, docs/formats.md "Skip records"), schema 2:
//   {"schema":2,"episode":3,"criterion":"in_circle","source":"human:ana","dataset":"<fp>","skip":"cant_tell"}
//   {"schema":2,"episodes":[4,5],"criterion":"in_circle","source":"human:ana","dataset":"<fp>","skip":"about_the_same"}
// with an optional "comment", as every record may have.
std::string ToJsonLine(const SkipRecord& record);
SkipRecord ParseSkipLine(const std::string& line, const std::string& where);

// The records of a label file of one level: agent-level label records (a verdict per agent) or
// team-level records (which of two episodes did better), and the skip records of that level.
struct LabelFileRecords {
  FeedbackLevel level = FeedbackLevel::kAgent;
  std::vector<LabelRecord> agent;
  std::vector<TeamLabelRecord> team;
  std::vector<SkipRecord> skipped;  // answers without a verdict; never preferences
};
// Reads the records of `path` of `level`; a record of the other level is refused, named as one,
// and so are two answers (skips included) for one episode (pair) and criterion.
LabelFileRecords ReadLabelFile(const std::string& path, FeedbackLevel level);
// ReadLabelFile(path, level) with the level of the first record: team level when it compares two
// episodes ("better" and "worse", or a skip's "episodes"). A record of the other kind is refused
// naming the file, both lines and both kinds.
LabelFileRecords ReadAnyLabelFile(const std::string& path);

}  // namespace prefmarl
