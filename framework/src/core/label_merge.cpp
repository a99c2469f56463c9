#include "prefmarl/core/label_merge.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <tuple>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace {

constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

// What one file answered for one unit (a learning agent, or a pair at team level).
constexpr int kNoAnswer = -1;
// Team-level categories, for the pair (lower id, higher id).
constexpr int kLowerBetter = 0, kHigherBetter = 1, kAboutTheSame = 2;
constexpr int kTeamCategories = 3, kAgentCategories = 2;

// An episode (agent level: both ids the episode's) or a pair (team level, ids ascending) under
// one criterion.
using ItemKey = std::tuple<std::string, int64_t, int64_t>;

// What every file answered for one item: `answered[f]` whether file f gave verdicts (a choice,
// or "about the same"), `skipped[f]` whether it said it cannot tell, and `units[u][f]` the
// category file f gave unit u (kNoAnswer when it did not).
struct Item {
  std::vector<bool> answered, skipped;
  std::vector<std::vector<int>> units;
};

std::map<ItemKey, Item> CollectItems(const MergeInput& input) {
  const std::size_t files = input.files.size();
  std::map<ItemKey, Item> items;
  // Units are sized by the first record of the item; records with verdicts are read before
  // skips, which tell nothing of the number of learning agents.
  auto item = [&](const ItemKey& key, std::size_t units) -> Item& {
    Item& it = items[key];
    if (it.answered.empty()) {
      it.answered.assign(files, false);
      it.skipped.assign(files, false);
      it.units.assign(units, std::vector<int>(files, kNoAnswer));
    }
    return it;
  };
  for (std::size_t f = 0; f < files; ++f) {
    for (const LabelRecord& r : input.files[f].records.agent) {
      Item& it = item({r.criterion, r.episode, r.episode}, r.agents.size());
      it.answered[f] = true;
      for (std::size_t i = 0; i < r.agents.size(); ++i) it.units[i][f] = static_cast<int>(r.agents[i].verdict);
    }
    for (const TeamLabelRecord& r : input.files[f].records.team) {
      Item& it = item({r.criterion, std::min(r.better, r.worse), std::max(r.better, r.worse)}, 1);
      it.answered[f] = true;
      it.units[0][f] = r.better < r.worse ? kLowerBetter : kHigherBetter;
    }
  }
  const bool team = input.level == FeedbackLevel::kTeam;
  for (std::size_t f = 0; f < files; ++f) {
    for (const SkipRecord& r : input.files[f].records.skipped) {
      const auto [lower, higher] = std::minmax(r.episodes.front(), r.episodes.back());
      Item& it = item({r.criterion, lower, higher}, team ? 1 : 0);
      if (r.reason == SkipReason::kAboutTheSame) {
        it.answered[f] = true;
        it.units[0][f] = kAboutTheSame;
      } else {
        it.skipped[f] = true;
      }
    }
  }
  return items;
}

std::string Where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

}  // namespace

const char* ToString(MergeRule rule) {
  switch (rule) {
    case MergeRule::kMajority: return "majority";
    case MergeRule::kFirst: return "first";
    case MergeRule::kDrop: return "drop";
  }
  return "?";
}

MergeRule MergeRuleFromString(const std::string& text) {
  for (const MergeRule rule : {MergeRule::kMajority, MergeRule::kFirst, MergeRule::kDrop}) {
    if (text == ToString(rule)) return rule;
  }
  throw ConfigError("--rule '" + text + "' is not one of majority, first, drop");
}

double CohensKappa(std::span<const std::pair<int, int>> pairs, int categories) {
  if (pairs.empty()) return kUndefined;
  std::vector<double> first(categories, 0.0), second(categories, 0.0);
  double agreeing = 0.0;
  for (const auto& [a, b] : pairs) {
    first.at(a) += 1.0;
    second.at(b) += 1.0;
    agreeing += a == b;
  }
  const double n = static_cast<double>(pairs.size());
  double expected = 0.0;
  for (int c = 0; c < categories; ++c) expected += (first[c] / n) * (second[c] / n);
  if (expected >= 1.0) return kUndefined;
  return (agreeing / n - expected) / (1.0 - expected);
}

double FleissKappa(const std::vector<std::vector<int>>& counts) {
  if (counts.empty()) return kUndefined;
  const std::size_t categories = counts.front().size();
  int raters = 0;
  for (const int c : counts.front()) raters += c;
  if (raters < 2) throw ConfigError("Fleiss' kappa needs at least two ratings per unit; unit 0 has " + std::to_string(raters));
  std::vector<double> totals(categories, 0.0);
  double observed = 0.0;
  for (std::size_t u = 0; u < counts.size(); ++u) {
    int n = 0;
    double squares = 0.0;
    for (std::size_t c = 0; c < categories; ++c) {
      n += counts[u][c];
      squares += static_cast<double>(counts[u][c]) * counts[u][c];
      totals[c] += counts[u][c];
    }
    if (n != raters) {
      throw ConfigError("Fleiss' kappa needs the same number of ratings per unit; unit " + std::to_string(u) + " has " +
                        std::to_string(n) + ", unit 0 " + std::to_string(raters));
    }
    observed += (squares - raters) / (static_cast<double>(raters) * (raters - 1));
  }
  const double units = static_cast<double>(counts.size());
  observed /= units;
  double expected = 0.0;
  for (const double total : totals) expected += (total / (units * raters)) * (total / (units * raters));
  if (expected >= 1.0) return kUndefined;
  return (observed - expected) / (1.0 - expected);
}

MergeInput ReadAnnotatorFiles(const std::vector<std::string>& paths, const std::string& dataset,
                              const std::string& dataset_path) {
  if (paths.size() < 2) {
    throw ConfigError("merge-labels needs the label files of at least two annotators; got " + std::to_string(paths.size()));
  }
  MergeInput input;
  input.dataset = dataset;
  std::string dataset_where = dataset_path;  // what named the dataset first, for the message
  // Episode id -> learning agents, with where a file said so.
  std::map<int64_t, std::pair<std::size_t, std::string>> agents_of_episode;
  for (std::size_t f = 0; f < paths.size(); ++f) {
    const std::string& path = paths[f];
    for (std::size_t g = 0; g < f; ++g) {
      std::error_code ec;
      if (paths[g] == path || std::filesystem::equivalent(paths[g], path, ec)) {
        throw ConfigError(path + " is given twice (as " + paths[g] + "); give each annotator's file once");
      }
    }
    AnnotatorFile file{path, "", ReadAnyLabelFile(path)};
    if (f == 0) {
      input.level = file.records.level;
    } else if (file.records.level != input.level) {
      throw FileError(path + " holds " + ToString(file.records.level) + "-level records, " + paths[0] + " " +
                      ToString(input.level) + "-level ones; merge files of one level");
    }
    bool unnamed = false;
    auto check = [&](const std::string& named, const std::string& source, int line) {
      if (file.source.empty()) file.source = source;
      if (named.empty()) {
        unnamed = true;
        return;
      }
      if (input.dataset.empty()) {
        input.dataset = named;
        dataset_where = Where(path, line);
      } else if (named != input.dataset) {
        throw FileError(Where(path, line) + ": the record judges episode dataset " + named + ", but " + dataset_where +
                        (dataset_path.empty() || dataset_where != dataset_path ? " judges dataset " : " is dataset ") +
                        input.dataset + "; merge the labels of one dataset");
      }
    };
    for (const LabelRecord& r : file.records.agent) {
      check(r.dataset, r.source, r.line);
      const auto [it, added] = agents_of_episode.emplace(r.episode, std::make_pair(r.agents.size(), Where(path, r.line)));
      if (!added && it->second.first != r.agents.size()) {
        throw FileError(Where(path, r.line) + ": episode " + std::to_string(r.episode) + " has " +
                        std::to_string(r.agents.size()) + " agents here, " + std::to_string(it->second.first) +
                        " in " + it->second.second + "; the files judge other episodes");
      }
    }
    for (const TeamLabelRecord& r : file.records.team) check(r.dataset, r.source, r.line);
    for (const SkipRecord& r : file.records.skipped) check(r.dataset, r.source, r.line);
    if (unnamed) {
      Log().warn("{}: records that name no episode dataset (written before records carried one); nothing shows they "
                 "belong to the dataset of the others",
                 path);
    }
    input.files.push_back(std::move(file));
  }
  return input;
}

MergeResult MergeAnnotators(const MergeInput& input, MergeRule rule) {
  const bool team = input.level == FeedbackLevel::kTeam;
  const int categories = team ? kTeamCategories : kAgentCategories;
  const std::size_t files = input.files.size();
  MergeResult result;
  result.level = input.level;
  // Per criterion, the units every file answered.
  std::map<std::string, std::vector<std::vector<int>>> complete_units;

  for (const auto& [key, item] : CollectItems(input)) {
    const auto& [criterion, lower, higher] = key;
    CriterionAgreement& agreement = result.agreement[criterion];
    agreement.criterion = criterion;
    ++agreement.items;
    MergeCounts& counts = result.counts[criterion];
    for (const auto& unit : item.units) {
      if (std::all_of(unit.begin(), unit.end(), [](int c) { return c != kNoAnswer; })) complete_units[criterion].push_back(unit);
    }

    std::vector<std::size_t> voters;
    for (std::size_t f = 0; f < files; ++f) {
      if (item.answered[f]) voters.push_back(f);
    }
    if (voters.empty()) {
      ++counts.all_skipped;
      continue;
    }
    bool agreed = true;
    for (const auto& unit : item.units) {
      for (const std::size_t f : voters) agreed = agreed && unit[f] == unit[voters.front()];
    }
    ++(agreed ? counts.agreed : counts.conflicts);
    if (!agreed && rule == MergeRule::kDrop) {
      ++counts.dropped;
      continue;
    }
    // The merged category of every unit.
    std::vector<int> merged;
    bool tie = false;
    for (const auto& unit : item.units) {
      if (rule != MergeRule::kMajority) {
        merged.push_back(unit[voters.front()]);
        continue;
      }
      std::vector<int> votes(categories, 0);
      for (const std::size_t f : voters) ++votes[unit[f]];
      const int most = *std::max_element(votes.begin(), votes.end());
      tie = tie || std::count(votes.begin(), votes.end(), most) > 1;
      merged.push_back(static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin()));
    }
    if (tie) {
      ++counts.dropped;
      continue;
    }
    const std::string source = std::string("merge:") + ToString(rule);
    if (team) {
      if (merged[0] == kAboutTheSame) {
        ++counts.same;
        continue;
      }
      TeamLabelRecord record;
      record.better = merged[0] == kLowerBetter ? lower : higher;
      record.worse = merged[0] == kLowerBetter ? higher : lower;
      record.criterion = criterion;
      record.source = source;
      record.dataset = input.dataset;
      result.team.push_back(std::move(record));
    } else {
      LabelRecord record;
      record.episode = lower;
      record.criterion = criterion;
      record.source = source;
      record.dataset = input.dataset;
      for (const int c : merged) record.agents.push_back({static_cast<Verdict>(c), {}});
      result.agent.push_back(std::move(record));
    }
    ++counts.written;
  }

  for (auto& [criterion, agreement] : result.agreement) {
    const auto& units = complete_units[criterion];
    agreement.units = units.size();
    for (const auto& unit : units) {
      agreement.unanimous += std::all_of(unit.begin(), unit.end(), [&](int c) { return c == unit.front(); });
    }
    if (files == 2) {
      std::vector<std::pair<int, int>> pairs;
      for (const auto& unit : units) pairs.emplace_back(unit[0], unit[1]);
      agreement.kappa = CohensKappa(pairs, categories);
    } else {
      std::vector<std::vector<int>> counts;
      for (const auto& unit : units) {
        std::vector<int> row(categories, 0);
        for (const int c : unit) ++row[c];
        counts.push_back(std::move(row));
      }
      agreement.kappa = FleissKappa(counts);
    }
  }
  return result;
}

std::vector<EvaluatorAgreement> AgreementWithEvaluator(const MergeInput& input, const std::string& evaluator,
                                                       const std::map<int64_t, LabelRecord>& verdicts,
                                                       const std::string& episodes_path) {
  std::vector<EvaluatorAgreement> out;
  for (const AnnotatorFile& file : input.files) {
    std::map<std::string, EvaluatorAgreement> by_criterion;
    auto entry = [&](const std::string& criterion) -> EvaluatorAgreement& {
      EvaluatorAgreement& a = by_criterion[criterion];
      a.annotator = file.path;
      a.criterion = criterion;
      a.evaluator = evaluator;
      return a;
    };
    auto judged = [&](int64_t episode, int line) -> const LabelRecord& {
      const auto it = verdicts.find(episode);
      if (it == verdicts.end()) {
        throw FileError(Where(file.path, line) + ": episode " + std::to_string(episode) + " is not in " + episodes_path);
      }
      return it->second;
    };
    for (const LabelRecord& r : file.records.agent) {
      const LabelRecord& theirs = judged(r.episode, r.line);
      if (theirs.agents.size() != r.agents.size()) {
        throw FileError(Where(file.path, r.line) + ": episode " + std::to_string(r.episode) + " has " +
                        std::to_string(r.agents.size()) + " agents here, " + std::to_string(theirs.agents.size()) +
                        " in " + episodes_path);
      }
      EvaluatorAgreement& a = entry(r.criterion);
      for (std::size_t i = 0; i < r.agents.size(); ++i) {
        ++a.compared;
        a.agreeing += r.agents[i].verdict == theirs.agents[i].verdict;
      }
    }
    for (const TeamLabelRecord& r : file.records.team) {
      EvaluatorAgreement& a = entry(r.criterion);
      ++a.compared;
      a.agreeing += judged(r.better, r.line).TeamShare() > judged(r.worse, r.line).TeamShare();
    }
    for (const SkipRecord& r : file.records.skipped) {
      if (r.reason != SkipReason::kAboutTheSame) continue;  // "can't tell" is no answer to compare
      EvaluatorAgreement& a = entry(r.criterion);
      ++a.compared;
      a.agreeing += judged(r.episodes[0], r.line).TeamShare() == judged(r.episodes[1], r.line).TeamShare();
    }
    for (auto& [criterion, agreement] : by_criterion) out.push_back(std::move(agreement));
  }
  return out;
}

}  // namespace prefmarl
