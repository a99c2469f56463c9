// Several annotators' label files of one dataset merged into one (`prefmarl merge-labels`), with
// how far the annotators agree: Cohen's kappa for two, Fleiss' kappa for more, per criterion, and
// each annotator's agreement with an evaluator (docs/labelling.md, "Several annotators").
//
//   MergeInput input = ReadAnnotatorFiles({"ana.jsonl", "bo.jsonl"}, "");
//   const MergeResult merged = MergeAnnotators(input, MergeRule::kMajority);
//
// A skip ("can't tell") is no vote under any rule and never becomes a verdict; "about the same"
// (team level) is an answer the annotators can agree on, but gives no preference, so no record.
#pragma once

#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/labels.hpp"

namespace prefmarl {

// How one merged answer is chosen when the annotators who answered an episode (pair) differ.
enum class MergeRule {
  kMajority,  // per agent (team level: per pair) the answer most of them gave; a tie drops the item
  kFirst,     // the answer of the first file (command-line order) that answered it
  kDrop,      // only items on which they all agree are kept
};
const char* ToString(MergeRule rule);                   // "majority", "first", "drop"
MergeRule MergeRuleFromString(const std::string& text);  // throws ConfigError naming the valid ones

// Cohen's kappa of two raters: `pairs[u]` holds the categories (0..categories-1) the two gave
// unit u. (p_o - p_e) / (1 - p_e), p_o the share of units they agree on, p_e = sum over c of the
// product of their shares of c. NaN when undefined: no units, or p_e = 1 (both put everything in
// one category).
double CohensKappa(std::span<const std::pair<int, int>> pairs, int categories);
// Fleiss' kappa: `counts[u][c]` raters put unit u in category c; every unit has the same number
// n >= 2 of ratings (else ConfigError). (P - P_e) / (1 - P_e), P the mean over units of
// (sum_c n_uc^2 - n) / (n (n - 1)), P_e = sum over c of (the share of all ratings in c)^2. NaN
// when undefined, as above.
double FleissKappa(const std::vector<std::vector<int>>& counts);

// The label files of the annotators, one file each, checked to be of one level and one dataset.
struct AnnotatorFile {
  std::string path;
  std::string source;  // the source of its records, "human:ana" ("" when it has none)
  LabelFileRecords records;
};
struct MergeInput {
  FeedbackLevel level = FeedbackLevel::kAgent;
  std::string dataset;  // the fingerprint the records name ("" when none names one)
  std::vector<AnnotatorFile> files;
};
// Reads `paths` (at least two, no file twice). Refused with FileError naming file and line: a
// file of the other level than the first, a record of another dataset than `dataset` (the
// episode file's fingerprint, or "" to take the first record's), a record of an episode with
// another number of learning agents than another file gives it. Files whose records name no dataset are
// read with a warning.
MergeInput ReadAnnotatorFiles(const std::vector<std::string>& paths, const std::string& dataset,
                              const std::string& dataset_path);

// Agreement of the annotators on one criterion, over the units every one of them answered: a
// learning agent of an episode all gave verdicts (agent level; categories good, poor), or a pair all
// chose on (team level; categories first better, second better, about the same).
struct CriterionAgreement {
  std::string criterion;
  std::size_t items = 0;     // episodes (pairs) answered by at least one annotator
  std::size_t units = 0;     // the units every annotator answered
  std::size_t unanimous = 0; // of them, those all gave the same answer
  double kappa = 0.0;        // Cohen's (two annotators) or Fleiss' (more); NaN when undefined
};

// How the rule met the answers of one criterion.
struct MergeCounts {
  std::size_t written = 0;     // records in the merged file
  std::size_t agreed = 0;      // items all who answered agreed on (one answer counts as agreed)
  std::size_t conflicts = 0;   // items on which they differed
  std::size_t dropped = 0;     // conflicts the rule left out (a tie, or any conflict under drop)
  std::size_t all_skipped = 0; // items every annotator who saw them skipped
  std::size_t same = 0;        // team level: items whose merged answer is "about the same"
};

struct MergeResult {
  FeedbackLevel level = FeedbackLevel::kAgent;
  std::vector<LabelRecord> agent;    // agent level: one record per merged episode and criterion
  std::vector<TeamLabelRecord> team; // team level: one per merged pair and criterion
  std::map<std::string, CriterionAgreement> agreement;  // by criterion
  std::map<std::string, MergeCounts> counts;            // by criterion
};
// Merges by `rule`. Records get source "merge:<rule>", the dataset of the input, empty evidence
// and no comment, ordered by criterion and episode (pair).
MergeResult MergeAnnotators(const MergeInput& input, MergeRule rule);

// An annotator's agreement with an evaluator on one criterion: learning agents (agent level) or pairs
// (team level: the evaluator prefers the higher team share, equal shares are "about the same")
// the annotator answered, and how many of them the evaluator answers alike.
struct EvaluatorAgreement {
  std::string annotator;  // the file's path
  std::string criterion;  // of the annotator's records
  std::string evaluator;
  std::size_t compared = 0;
  std::size_t agreeing = 0;
};
// `verdicts`: the evaluator's record of every episode, by episode id. A record of an episode it
// lacks is refused (FileError naming the file and line).
std::vector<EvaluatorAgreement> AgreementWithEvaluator(const MergeInput& input, const std::string& evaluator,
                                                       const std::map<int64_t, LabelRecord>& verdicts,
                                                       const std::string& episodes_path);

}  // namespace prefmarl
