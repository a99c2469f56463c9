// The simulated teachers of plugins/teachers on the golden episodes: each teacher's rates are what
// its parameters claim over many seeded queries (within 4 standard deviations of the binomial
// count), skip and equal give no pair, and the Teacher entry points refuse what they promise to.
#include "prefmarl/core/teacher.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/golden.hpp"
#include "usv_domain/episode_builder.hpp"

namespace prefmarl {
namespace {

std::shared_ptr<Teacher> Make(const std::string& name, const std::string& params = "{}",
                              const std::string& criterion = "crossing") {
  auto teacher = LoadedRegistry().Create<Teacher>(name, YAML::Load(params));
  teacher->Attach(LoadedRegistry().Create<Evaluator>(criterion));
  return teacher;
}

// Whether `count` successes of `n` trials agree with probability p: within 4 binomial standard
// deviations (a false alarm about once in 16,000 runs of a test; none here, the seeds are fixed).
::testing::AssertionResult BinomialAgrees(std::size_t count, std::size_t n, double p) {
  const double expected = p * static_cast<double>(n);
  const double tolerance = 4.0 * std::sqrt(static_cast<double>(n) * p * (1.0 - p));
  if (std::abs(static_cast<double>(count) - expected) <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << count << " of " << n << " (" << static_cast<double>(count) / n
                                       << "), expected " << expected << " +- " << tolerance;
}

// Seeds enough for `queries` queries over `episodes`.
uint64_t SeedsFor(std::size_t queries, std::size_t episodes) { return (queries + episodes - 1) / episodes; }

TEST(TeachersTest, TheSevenTeachersAreRegistered) {
  for (const char* name : {"oracle", "mistake", "skip", "equal", "myopic", "mix", "stochastic"}) {
    EXPECT_TRUE(LoadedRegistry().Contains(Teacher::kInterfaceName, name)) << name;
  }
}

TEST(TeachersTest, OracleAnswersAreTheEvaluatorsVerdicts) {
  const auto evaluator = LoadedRegistry().Create<Evaluator>("crossing");
  const auto oracle = Make("oracle");
  for (const EpisodeRecord& episode : testing::GoldenRecords()) {
    const AgentAnswer answer = oracle->LabelEpisode(episode, 3);
    ASSERT_TRUE(answer.answered);
    LabelRecord truth = evaluator->Evaluate(episode);
    truth.source = "teacher:oracle()";
    EXPECT_EQ(ToJsonLine(answer.record), ToJsonLine(truth));
  }
}

TEST(TeachersTest, MistakeFlipsVerdictsAtItsRate) {
  const auto episodes = testing::GoldenRecords();
  const auto evaluator = LoadedRegistry().Create<Evaluator>("crossing");
  const auto mistake = Make("mistake", "{p: 0.1}");
  std::size_t verdicts = 0, flipped = 0;
  const uint64_t seeds = SeedsFor(20000 / 5, episodes.size());
  for (const EpisodeRecord& episode : episodes) {
    const LabelRecord truth = evaluator->Evaluate(episode);
    for (uint64_t seed = 0; seed < seeds; ++seed) {
      const AgentAnswer answer = mistake->LabelEpisode(episode, seed);
      ASSERT_TRUE(answer.answered);
      EXPECT_EQ(answer.record.source, "teacher:mistake(p=0.1)");
      for (std::size_t a = 0; a < truth.agents.size(); ++a) {
        ++verdicts;
        const AgentLabel& label = answer.record.agents[a];
        if (label.verdict == truth.agents[a].verdict) continue;
        ++flipped;
        EXPECT_EQ(label.evidence.back().kind, "noise_flip");
      }
    }
  }
  ASSERT_GE(verdicts, 20000u);
  RecordProperty("flipped", std::to_string(flipped) + " of " + std::to_string(verdicts));
  EXPECT_TRUE(BinomialAgrees(flipped, verdicts, 0.1));
}

TEST(TeachersTest, MistakeSwapsTeamPreferencesAtItsRateAndKeepsTies) {
  const auto episodes = testing::GoldenRecords();
  const auto oracle = Make("oracle", "{}", "in_circle");
  const auto mistake = Make("mistake", "{p: 0.25}", "in_circle");
  std::size_t preferences = 0, swapped = 0;
  for (uint64_t seed = 0; preferences < 20000; ++seed) {
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      for (std::size_t j = i + 1; j < episodes.size(); ++j) {
        const TeamAnswer truth = oracle->CompareTeams(episodes[i], episodes[j], seed);
        const TeamAnswer answer = mistake->CompareTeams(episodes[i], episodes[j], seed);
        ASSERT_EQ(answer.kind, truth.kind);  // a tie stays "about the same"
        if (truth.kind != TeamAnswer::Kind::kPreference) continue;
        ++preferences;
        swapped += answer.record.better != truth.record.better;
      }
    }
  }
  RecordProperty("swapped", std::to_string(swapped) + " of " + std::to_string(preferences));
  EXPECT_TRUE(BinomialAgrees(swapped, preferences, 0.25));
}

TEST(TeachersTest, SkipLeavesItsShareOfQueriesUnansweredAtBothLevels) {
  const auto episodes = testing::GoldenRecords();
  const auto skip = Make("skip", "{q: 0.3}", "in_circle");
  std::size_t queries = 0, skipped = 0;
  for (uint64_t seed = 0; seed < SeedsFor(20000, episodes.size()); ++seed) {
    for (const EpisodeRecord& episode : episodes) {
      const AgentAnswer answer = skip->LabelEpisode(episode, seed);
      ++queries;
      if (answer.answered) continue;
      ++skipped;
      EXPECT_TRUE(answer.record.agents.empty());
      EXPECT_EQ(answer.record.episode, episode.id);
    }
  }
  RecordProperty("agent_skipped", std::to_string(skipped) + " of " + std::to_string(queries));
  EXPECT_TRUE(BinomialAgrees(skipped, queries, 0.3));

  std::size_t pairs = 0, team_skipped = 0;
  for (uint64_t seed = 0; pairs < 20000; ++seed) {
    for (std::size_t i = 0; i + 1 < episodes.size(); ++i) {
      const TeamAnswer answer = skip->CompareTeams(episodes[i], episodes[i + 1], seed);
      ++pairs;
      if (answer.kind != TeamAnswer::Kind::kSkip) continue;
      ++team_skipped;
      EXPECT_EQ(answer.record.better, -1);  // no pair
      EXPECT_EQ(answer.record.worse, -1);
    }
  }
  RecordProperty("team_skipped", std::to_string(team_skipped) + " of " + std::to_string(pairs));
  EXPECT_TRUE(BinomialAgrees(team_skipped, pairs, 0.3));
}

TEST(TeachersTest, EqualSaysAboutTheSameExactlyWithinItsMargin) {
  const auto episodes = testing::GoldenRecords();
  const auto evaluator = LoadedRegistry().Create<Evaluator>("crossing");
  const auto equal = Make("equal", "{margin: 0.2}");
  std::map<int64_t, double> share;
  for (const EpisodeRecord& episode : episodes) share[episode.id] = evaluator->Evaluate(episode).TeamShare();
  std::size_t equal_answers = 0, preferences = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    for (std::size_t j = i + 1; j < episodes.size(); ++j) {
      const double difference = share[episodes[i].id] - share[episodes[j].id];
      const TeamAnswer answer = equal->CompareTeams(episodes[i], episodes[j], 1);
      if (std::abs(difference) <= 0.2 + 1e-9) {
        ++equal_answers;
        EXPECT_EQ(answer.kind, TeamAnswer::Kind::kEqual) << difference;
        EXPECT_EQ(answer.record.better, -1);  // no pair
      } else {
        ++preferences;
        ASSERT_EQ(answer.kind, TeamAnswer::Kind::kPreference) << difference;
        EXPECT_EQ(answer.record.better, difference > 0 ? episodes[i].id : episodes[j].id);
      }
    }
  }
  // The golden episodes give both kinds, so both branches were checked.
  EXPECT_GT(equal_answers, 0u);
  EXPECT_GT(preferences, 0u);
}

TEST(TeachersTest, CompareTeamSharesIsExactAtTheMargin) {
  const auto record = [](int64_t episode, int good, int agents) {
    LabelRecord r;
    r.episode = episode;
    for (int a = 0; a < agents; ++a) r.agents.push_back({a < good ? Verdict::kGood : Verdict::kPoor, {}});
    return r;
  };
  // 3/5 against 2/5: a difference of 0.2 (0.19999999999999996 in doubles) is within 0.2.
  EXPECT_EQ(CompareTeamShares(record(1, 3, 5), record(2, 2, 5), 0.2).kind, TeamAnswer::Kind::kEqual);
  EXPECT_EQ(CompareTeamShares(record(1, 3, 5), record(2, 2, 5), 0.19).kind, TeamAnswer::Kind::kPreference);
  // 1/2 against 2/4 is a tie at any margin; 1/3 against 1/4 is not at margin 0.
  EXPECT_EQ(CompareTeamShares(record(1, 1, 2), record(2, 2, 4)).kind, TeamAnswer::Kind::kEqual);
  const TeamAnswer answer = CompareTeamShares(record(7, 1, 4), record(9, 1, 3));
  ASSERT_EQ(answer.kind, TeamAnswer::Kind::kPreference);
  EXPECT_EQ(answer.record.better, 9);
  EXPECT_EQ(answer.record.worse, 7);
}

TEST(TeachersTest, MixAnnotatorsAnswerAtTheirOwnRates) {
  const auto episodes = testing::GoldenRecords();
  const auto evaluator = LoadedRegistry().Create<Evaluator>("crossing");
  const auto mix = Make("mix", "{error_rates: [0.0, 0.1, 0.3]}");
  const std::vector<double> rates = {0.0, 0.1, 0.3};
  std::vector<LabelRecord> truths;
  for (const EpisodeRecord& episode : episodes) truths.push_back(evaluator->Evaluate(episode));
  std::map<std::string, std::size_t> queries, verdicts, flipped;
  std::size_t total = 0;
  const auto fewest_verdicts = [&] {
    std::size_t fewest = verdicts.size() < rates.size() ? 0 : SIZE_MAX;
    for (const auto& [source, count] : verdicts) fewest = std::min(fewest, count);
    return fewest;
  };
  for (uint64_t seed = 0; fewest_verdicts() < 20000; ++seed) {
    for (std::size_t k = 0; k < episodes.size(); ++k) {
      const AgentAnswer answer = mix->LabelEpisode(episodes[k], seed);
      ++total;
      ++queries[answer.record.source];
      for (std::size_t a = 0; a < truths[k].agents.size(); ++a) {
        ++verdicts[answer.record.source];
        flipped[answer.record.source] += answer.record.agents[a].verdict != truths[k].agents[a].verdict;
      }
    }
  }
  ASSERT_EQ(queries.size(), rates.size());
  for (std::size_t k = 0; k < rates.size(); ++k) {
    const std::string prefix = "teacher:mix(annotator=" + std::to_string(k) + ",p=";
    const auto named = queries.lower_bound(prefix);
    ASSERT_TRUE(named != queries.end() && named->first.rfind(prefix, 0) == 0) << prefix;
    const std::string source = named->first;
    EXPECT_DOUBLE_EQ(std::stod(source.substr(prefix.size())), rates[k]) << source;
    EXPECT_TRUE(BinomialAgrees(queries[source], total, 1.0 / 3.0)) << source << " is drawn";
    RecordProperty("annotator" + std::to_string(k), std::to_string(flipped[source]) + " of " +
                                                         std::to_string(verdicts[source]) + " flipped, drawn for " +
                                                         std::to_string(queries[source]) + " of " + std::to_string(total));
    if (rates[k] == 0.0) {
      EXPECT_EQ(flipped[source], 0u);
    } else {
      EXPECT_TRUE(BinomialAgrees(flipped[source], verdicts[source], rates[k])) << source;
    }
  }
}

TEST(TeachersTest, StochasticJudgesEachAgentGoodWithTheLogisticOfItsMargin) {
  // InCircle margins of 20, 5, 0, -5 and -20 m (pursuers standing 680 ... 720 m from the centre),
  // and a crash (-infinity).
  const std::vector<double> distances = {680.0, 695.0, 700.0, 705.0, 720.0};
  usv::EpisodeBuilder builder(6, 1, 3);
  for (std::size_t p = 0; p < distances.size(); ++p) builder.Place(static_cast<int>(p), 0, 0.0, distances[p]);
  builder.Crash(5, 2);
  const EpisodeRecord& episode = builder.Record();
  const auto stochastic = Make("stochastic", "{beta: 0.1}", "in_circle");
  std::vector<std::size_t> good(6, 0);
  constexpr std::size_t kQueries = 4000;
  for (uint64_t seed = 0; seed < kQueries; ++seed) {
    const AgentAnswer answer = stochastic->LabelEpisode(episode, seed);
    ASSERT_TRUE(answer.answered);
    ASSERT_EQ(answer.record.source, "teacher:stochastic(beta=0.1)");
    for (std::size_t p = 0; p < 6; ++p) {
      const AgentLabel& label = answer.record.agents[p];
      good[p] += label.verdict == Verdict::kGood;
      const bool truly_good = p < 3;
      if ((label.verdict == Verdict::kGood) != truly_good) {
        ASSERT_EQ(label.evidence.back().kind, "noise_flip");
        EXPECT_DOUBLE_EQ(label.evidence.back().value, 700.0 - distances[p]);  // the margin it was drawn on
      }
    }
  }
  for (std::size_t p = 0; p < distances.size(); ++p) {
    const double probability = 1.0 / (1.0 + std::exp(-0.1 * (700.0 - distances[p])));
    EXPECT_TRUE(BinomialAgrees(good[p], kQueries, probability)) << "pursuer " << p;
  }
  EXPECT_EQ(good[5], 0u);  // a crash is never judged good
}

TEST(TeachersTest, StochasticComparesTeamsByTheVerdictsItDraws) {
  // Two episodes of three pursuers: every pursuer of the first 10 m inside, of the second 10 m
  // out; the first's team is preferred when it draws more good verdicts, as often as the
  // binomial counts of sigmoid(+-1) give.
  usv::EpisodeBuilder inside(3, 1, 2), outside(3, 1, 2);
  for (int p = 0; p < 3; ++p) {
    inside.Place(p, 0, 0.0, 690.0);
    outside.Place(p, 0, 0.0, 710.0);
  }
  const EpisodeRecord first = inside.Id(1).Record(), second = outside.Id(2).Record();
  const auto stochastic = Make("stochastic", "{beta: 0.1}", "in_circle");
  const double q = 1.0 / (1.0 + std::exp(-1.0));  // P(good) inside; 1 - q outside
  const auto binomial = [](int k, double p) {
    const double c[] = {1, 3, 3, 1};
    return c[k] * std::pow(p, k) * std::pow(1 - p, 3 - k);
  };
  double first_better = 0;
  for (int a = 0; a <= 3; ++a) {
    for (int b = 0; b < a; ++b) first_better += binomial(a, q) * binomial(b, 1 - q);
  }
  std::size_t preferred_first = 0;
  constexpr std::size_t kQueries = 4000;
  for (uint64_t seed = 0; seed < kQueries; ++seed) {
    const TeamAnswer answer = stochastic->CompareTeams(first, second, seed);
    preferred_first += answer.kind == TeamAnswer::Kind::kPreference && answer.record.better == 1;
    EXPECT_EQ(answer.record.better, stochastic->CompareTeams(second, first, seed).record.better);  // symmetric
  }
  EXPECT_TRUE(BinomialAgrees(preferred_first, kQueries, first_better));
}

TEST(TeachersTest, StochasticRefusesAnEvaluatorWithoutMargins) {
  const auto stochastic = LoadedRegistry().Create<Teacher>("stochastic");
  const auto assignment = LoadedRegistry().Create<Evaluator>("assignment");
  EXPECT_NE(stochastic->Refusal(*assignment).find("evaluator 'assignment' measures no margins"), std::string::npos);
  EXPECT_EQ(stochastic->Refusal(*LoadedRegistry().Create<Evaluator>("crossing")), "");
  try {
    stochastic->Attach(assignment);
    ADD_FAILURE() << "attached to assignment";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("teacher 'stochastic': evaluator 'assignment' measures no margins", 0), 0u)
        << e.what();
  }
  EXPECT_FALSE(stochastic->Attached());
  EXPECT_THROW(LoadedRegistry().Create<Teacher>("stochastic", YAML::Load("{beta: 0}")), ConfigError);
}

TEST(TeachersTest, AnswersAreLabelRecordsTheLabelFileWritersWrite) {
  const auto episodes = testing::GoldenRecords();
  const auto mistake = Make("mistake", "{p: 0.2}");
  std::vector<LabelRecord> records;
  for (const EpisodeRecord& episode : episodes) records.push_back(mistake->LabelEpisode(episode, 5).record);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("prefmarl_teacher_labels_" + std::to_string(getpid()) + ".jsonl")).string();
  WriteLabelFile(path, records);
  const std::vector<LabelRecord> read = ReadLabelFile(path);
  std::filesystem::remove(path);
  ASSERT_EQ(read.size(), records.size());
  for (std::size_t k = 0; k < read.size(); ++k) EXPECT_EQ(ToJsonLine(read[k]), ToJsonLine(records[k]));
  EXPECT_EQ(read.front().source, "teacher:mistake(p=0.2)");
}

TEST(TeachersTest, TheEntryPointsRefuseWhatTheyPromiseTo) {
  const auto episodes = testing::GoldenRecords();
  const auto unattached = LoadedRegistry().Create<Teacher>("oracle");
  EXPECT_FALSE(unattached->Attached());
  try {
    unattached->LabelEpisode(episodes[0], 1);
    ADD_FAILURE() << "an unattached teacher answered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no evaluator attached"), std::string::npos) << e.what();
  }
  EXPECT_THROW(unattached->Attach(nullptr), Error);
  const auto oracle = Make("oracle");
  try {
    oracle->CompareTeams(episodes[0], episodes[0], 1);
    ADD_FAILURE() << "an episode was compared with itself";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("compare episode " + std::to_string(episodes[0].id) + " with itself"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadedRegistry().Create<Teacher>("mistake", YAML::Load("{p: 1.5}")), ConfigError);
  EXPECT_THROW(LoadedRegistry().Create<Teacher>("mix", YAML::Load("{error_rates: []}")), ConfigError);
}

}  // namespace
}  // namespace prefmarl
