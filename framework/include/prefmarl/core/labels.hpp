// Label records: the one way labels (from an evaluator, a person, or an imported file) reach the
// rest of the pipeline. One record per episode per criterion; stored as JSON Lines (one object a
// line), schema in docs/formats.md. Reading validates every line and names the file and line.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace prefmarl {

// Schema 1: verdict records. Schema 2 adds comments and skip records. A record is written with
// the lowest schema that holds it, so a file without comments or skips reads in builds that know
// schema 1 only, and one with them is refused there by its schema, not by an unknown key.
inline constexpr int kLabelSchemaVersion = 1;
inline constexpr int kLabelSchemaNewest = 2;

enum class Verdict : int8_t { kGood = 0, kPoor = 1 };
const char* ToString(Verdict verdict);  // "good", "poor"

// One piece of evidence behind a verdict. Fields that do not apply stay unset (-1 / NaN).
struct Evidence {
  std::string kind;  // e.g. "crash", "first_outside", "crossing", "assigned", "engaged_other"
  int32_t step = -1;        // step or state index the evidence refers to
  int32_t other_step = -1;  // second step (a crossing's s)
  int32_t other = -1;       // the other agent involved (global index)
  double x = std::numeric_limits<double>::quiet_NaN();  // a point, m
  double y = std::numeric_limits<double>::quiet_NaN();
  double value = std::numeric_limits<double>::quiet_NaN();  // a measured quantity, e.g. distance
};

struct AgentLabel {
  Verdict verdict = Verdict::kGood;
  std::vector<Evidence> evidence;
};

struct LabelRecord {
  int schema = kLabelSchemaVersion;
  int64_t episode = 0;    // EpisodeRecord::id within its dataset
  std::string criterion;  // e.g. "crossing"
  std::string source;     // evaluator name, "human:<name>", "import" or "teacher:<name>(<params>)"
  // Fingerprint of the episode dataset the labels judge (EpisodeReader::Fingerprint(),
  // episode_io.hpp); empty for records written before datasets had one.
  std::string dataset;
  std::vector<AgentLabel> agents;  // one per learning agent, in index order
  std::string comment;  // a person's note on the label (optional; schema 2)
  int line = 0;  // the line of the label file it was read from, for messages (0: not read from one)
  int GoodCount() const;     // agents labelled good
  double TeamShare() const;  // share of agents labelled good
};

// Whether a set of label records belongs to an episode dataset, by the fingerprint the records
// carry. The paths are only for the message.
struct DatasetMatch {
  enum class Status {
    kMatch,     // every record names this dataset
    kUnknown,   // no record names a dataset (an old label file): usable, with a warning
    kMismatch,  // some record names another dataset: refuse
  };
  Status status = Status::kMatch;
  // For kUnknown and kMismatch: one line naming both files (and, for kMismatch, both fingerprints
  // and the first record that differs).
  std::string message;
};
DatasetMatch MatchLabelsToDataset(std::span<const LabelRecord> labels, const std::string& labels_path,
                                  const std::string& dataset_fingerprint, const std::string& dataset_path);
// MatchLabelsToDataset(), then: kMismatch throws FileError with the message, kUnknown logs it as
// a warning. Call this wherever labels are used with a dataset.
void RequireLabelsMatchDataset(std::span<const LabelRecord> labels, const std::string& labels_path,
                               const std::string& dataset_fingerprint, const std::string& dataset_path);

// A team-level judgement of a person: of two episodes of one dataset, the team of `better` did
// better than the team of `worse` under `criterion` (docs/formats.md, "Team-level records").
// Written by `prefmarl label-server --level team`, one per line like the records above.
struct TeamLabelRecord {
  int schema = kLabelSchemaVersion;
  int64_t better = 0;  // EpisodeRecord::id of the preferred episode
  int64_t worse = 0;   // EpisodeRecord::id of the other one
  std::string criterion;
  std::string source;   // "human:<name>", "teacher:<name>(<params>)", or another tool's name
  std::string dataset;  // fingerprint of the episode dataset, as in LabelRecord
  std::string comment;  // as in LabelRecord
  int line = 0;         // as in LabelRecord
};

// A person's answer that holds no verdict (docs/formats.md, "Skip records"): at agent level "I
// cannot tell" for one episode, at team level "I cannot tell" or "about the same" for two. It
// marks the episode (pair) as answered, so that it is not asked again, and never becomes a
// preference: every reader of labels for training passes it over.
enum class SkipReason : int8_t { kCantTell = 0, kAboutTheSame = 1 };
const char* ToString(SkipReason reason);  // "cant_tell", "about_the_same"

struct SkipRecord {
  int schema = kLabelSchemaNewest;
  // One episode id (agent level) or the two of a pair (team level), as they were shown.
  std::vector<int64_t> episodes;
  SkipReason reason = SkipReason::kCantTell;
  std::string criterion;
  std::string source;
  std::string dataset;
  std::string comment;
  int line = 0;
  bool TeamLevel() const { return episodes.size() == 2; }
};

}  // namespace prefmarl
