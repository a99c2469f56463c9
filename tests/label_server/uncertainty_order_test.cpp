// `label-server --order uncertainty --model M`: the unanswered episodes are served in the order a
// query selector ranks them by the members of a reward-model ensemble (computed here again
// through the public API), skips and labels are never served again, and bad input is refused in
// one line before the label file is created.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

// Before httplib.h: its <resolv.h> defines _res, a parameter name in Eigen's headers.
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/reward/reward_training.hpp"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "label_server.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "running_server.hpp"
#include "support/process.hpp"

namespace prefmarl::cli {
namespace {

using nlohmann::json;
using testing::RunCli;

constexpr int kServed = 12;
const std::string kBase = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";

std::string Dir() { return testing::ProcessTempDir("uncertainty_order"); }

void RunOrFail(const std::string& arguments) {
  const auto r = RunCli(arguments);
  ASSERT_EQ(r.exit_code, 0) << arguments << "\n" << r.output;
}

// The episodes a person labels: heuristic play without observations.
const std::string& Served() {
  static const std::string path = [] {
    const std::string p = Dir() + "/served.h5";
    RunOrFail("rollout --policy heuristic --episodes " + std::to_string(kServed) + " --seed 7 --num-envs 4 --no-observations --out " + p);
    return p;
  }();
  return path;
}

// Sampled base-policy episodes with observations and InCircle labels, that the models are fitted on.
const std::string& FitEpisodes() {
  static const std::string path = [] {
    const std::string p = Dir() + "/fit.h5";
    RunOrFail("rollout --policy " + kBase + " --episodes 120 --seed 5 --num-envs 40 --out " + p);
    RunOrFail("label --episodes " + p + " --evaluator in_circle --out " + Dir() + "/fit.jsonl");
    return p;
  }();
  return path;
}

// reward_model.h5 of `fit-reward --model <model> <flags>` on FitEpisodes().
std::string Fit(const std::string& name, const std::string& model, const std::string& flags) {
  const std::string out = Dir() + "/" + name;
  std::filesystem::remove_all(out);
  RunOrFail("fit-reward --episodes " + FitEpisodes() + " --labels " + Dir() + "/fit.jsonl --model " + model +
      " --seed 3 --set max_epochs=2 " + flags + " --out " + out);
  return out + "/reward_model.h5";
}

const std::string& Ensemble() {
  static const std::string path = Fit("ensemble", "action_mix", "--ensemble 2");
  return path;
}

UncertaintyOrder OrderBy(const std::string& model_path, const std::string& selector) {
  UncertaintyOrder order;
  order.model_path = model_path;
  order.model = RewardModel::Load(model_path, LoadedRegistry());
  order.selector = LoadedRegistry().Create<QuerySelector>(selector);
  order.seed = 1;
  return order;
}

// A selector's input of the served episodes (in file order), from the member rewards of the
// ensemble in `model_path` of a dataset loaded the way fit-reward loads one (every episode
// labelled by in_circle); those in `labelled_ids` are labelled.
SelectionInput ServedPool(const std::string& model_path, const std::vector<int64_t>& labelled_ids) {
  const std::string labels = Dir() + "/served.jsonl";
  std::filesystem::remove(labels);
  RunOrFail("label --episodes " + Served() + " --evaluator in_circle --out " + labels);
  auto model = RewardModel::Load(model_path, LoadedRegistry());
  auto& ensemble = dynamic_cast<RewardEnsemble&>(*model);
  const RewardData data = LoadRewardData(Served(), labels, ReadLabelFile(labels), ensemble);
  const auto rewards = PredictMemberRewards(ensemble, data);
  SelectionInput input;
  input.members = ensemble.Size();
  input.agents = data.inputs.num_learning;
  for (const EncodedEpisode& e : data.episodes) {
    input.episodes.push_back(e.id);
    input.labelled.push_back(std::count(labelled_ids.begin(), labelled_ids.end(), e.id) ? 1 : 0);
  }
  for (int k = 0; k < input.members; ++k) {
    for (std::size_t e = 0; e < data.episodes.size(); ++e) {
      for (const float r : rewards[k][e]) input.rewards.push_back(r);
    }
  }
  return input;
}

// The selector's ranking of the served episodes (file positions).
std::vector<std::size_t> ExpectedRanking(const std::string& selector, const std::vector<int64_t>& labelled_ids,
                                         const std::string& model_path = Ensemble()) {
  const SelectionInput input = ServedPool(model_path, labelled_ids);
  const int remaining = kServed - static_cast<int>(labelled_ids.size());
  std::vector<std::size_t> ranking;
  for (const Query& q : LoadedRegistry().Create<QuerySelector>(selector)->Select(input, remaining, 1)) {
    ranking.push_back(static_cast<std::size_t>(std::find(input.episodes.begin(), input.episodes.end(), q.episode) -
                                               input.episodes.begin()));
  }
  return ranking;
}

// The team-level pairs (episode ids) of the served episodes not in `paired_ids`: the selector's
// proposals among the free episodes, half as many as they are, each kept while both of its
// episodes are free, again until fewer than two are free.
std::vector<std::pair<int64_t, int64_t>> ExpectedPairs(const std::string& selector, std::vector<int64_t> paired_ids) {
  const SelectionInput all = ServedPool(Ensemble(), {});
  const auto paired = [&](int64_t id) { return std::count(paired_ids.begin(), paired_ids.end(), id) > 0; };
  std::vector<std::pair<int64_t, int64_t>> pairs;
  while (true) {
    SelectionInput free;
    free.level = FeedbackLevel::kTeam;
    free.members = all.members;
    free.agents = all.agents;
    for (std::size_t e = 0; e < all.episodes.size(); ++e) {
      if (!paired(all.episodes[e])) free.episodes.push_back(all.episodes[e]);
    }
    if (free.episodes.size() < 2) break;
    free.labelled.assign(free.episodes.size(), 0);
    for (int k = 0; k < all.members; ++k) {
      for (std::size_t e = 0; e < all.episodes.size(); ++e) {
        if (paired(all.episodes[e])) continue;
        for (int i = 0; i < all.agents; ++i) free.rewards.push_back(all.Reward(k, e, i));
      }
    }
    const int batch = static_cast<int>(free.episodes.size() / 2);
    for (const Query& q : LoadedRegistry().Create<QuerySelector>(selector)->Select(free, batch, 1)) {
      if (paired(q.episode) || paired(q.other)) continue;
      pairs.emplace_back(q.episode, q.other);
      paired_ids.push_back(q.episode);
      paired_ids.push_back(q.other);
    }
  }
  return pairs;
}

LabelServerOptions Options(const std::string& out) { return ServerOptions(Served(), Dir() + "/" + out); }

json List(const RunningServer& server) {
  auto client = server.Client();
  const auto list = client.Get("/api/episodes");
  EXPECT_TRUE(list && list->status == 200);
  return list ? json::parse(list->body) : json();
}

json Queue(const RunningServer& server) { return List(server)["queue"]; }

int Post(const RunningServer& server, const json& body) {
  auto client = server.Client();
  const auto r = client.Post("/api/labels", body.dump(), "application/json");
  return r ? r->status : -1;
}

json Verdicts(int64_t episode) {
  json agents = json::array();
  for (int i = 0; i < 5; ++i) agents.push_back({{"agent", i}, {"verdict", i == 2 ? "poor" : "good"}});
  return {{"episode", episode}, {"criterion", "in_circle"}, {"agents", agents}};
}

// The "model" of GET /api/episodes once `done` holds for it, polled until a deadline far beyond
// any refit of the tiny model (a refit that never comes fails the test, never hangs it).
json ModelWhen(const RunningServer& server, const std::function<bool(const json&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  json model = List(server)["model"];
  while (!done(model) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    model = List(server)["model"];
  }
  EXPECT_TRUE(done(model)) << model.dump();
  return model;
}

// Saves verdicts for the first `count` episodes of the queue; returns their ids.
std::vector<int64_t> LabelFromTheQueue(const RunningServer& server, int count) {
  std::vector<int64_t> ids;
  const json list = List(server);
  for (int k = 0; k < count; ++k) {
    ids.push_back(list["episodes"][list["queue"][k].get<std::size_t>()]["id"].get<int64_t>());
    EXPECT_EQ(Post(server, Verdicts(ids.back())), 200);
  }
  return ids;
}

TEST(UncertaintyOrder, TheQueueIsTheSelectorsRankingAndAnsweredEpisodesNeverReturn) {
  const std::vector<std::size_t> expected = ExpectedRanking("disagreement", {});
  ASSERT_EQ(expected.size(), static_cast<std::size_t>(kServed));
  std::vector<std::size_t> file_order(kServed);
  for (int i = 0; i < kServed; ++i) file_order[i] = static_cast<std::size_t>(i);
  ASSERT_NE(expected, file_order) << "the model ranks the episodes in file order: the test would not tell the orders apart";

  const auto options = Options("order.jsonl");
  int64_t first = 0, second = 0;
  {
    RunningServer server(options, nullptr, OrderBy(Ensemble(), "disagreement"));
    EXPECT_NE(server.Summary().find(", served by disagreement on " + Ensemble()), std::string::npos) << server.Summary();
    const json list = List(server);
    EXPECT_EQ(list["queue"], json(expected));
    first = list["episodes"][expected[0]]["id"].get<int64_t>();
    second = list["episodes"][expected[1]]["id"].get<int64_t>();
    ASSERT_EQ(Post(server, {{"episode", first}, {"criterion", "in_circle"}, {"skip", "cant_tell"}}), 200);
    ASSERT_EQ(Post(server, Verdicts(second)), 200);
    EXPECT_EQ(Queue(server), json(std::vector<std::size_t>(expected.begin() + 2, expected.end())));
  }
  // A restart ranks what is left: the skip and the label are not served again.
  RunningServer resumed(options, nullptr, OrderBy(Ensemble(), "disagreement"));
  const json queue = Queue(resumed);
  EXPECT_EQ(queue, json(ExpectedRanking("disagreement", {first, second})));
  EXPECT_EQ(queue.size(), static_cast<std::size_t>(kServed - 2));
  EXPECT_EQ(std::count(queue.begin(), queue.end(), json(expected[0])), 0);
}

TEST(UncertaintyOrder, AnotherSelectorRanksByItsOwnScore) {
  RunningServer server(Options("entropy.jsonl"), nullptr, OrderBy(Ensemble(), "entropy"));
  EXPECT_EQ(Queue(server), json(ExpectedRanking("entropy", {})));
}

// The unanswered pairs of a team-level server (episode ids), in the order it serves them.
std::vector<std::pair<int64_t, int64_t>> ServedPairs(const RunningServer& server) {
  const json list = List(server);
  std::vector<std::pair<int64_t, int64_t>> pairs;
  for (const json& k : list["queue"]) {
    const json& pair = list["pairs"][k.get<std::size_t>()];
    pairs.emplace_back(pair["a"].get<int64_t>(), pair["b"].get<int64_t>());
  }
  return pairs;
}

TEST(UncertaintyOrder, TeamLevelServesTheSelectorsPairsEachEpisodeInOne) {
  const auto expected = ExpectedPairs("disagreement", {});
  ASSERT_EQ(expected.size(), static_cast<std::size_t>(kServed / 2));
  const std::pair<int64_t, int64_t> file_pair = {0, 1};
  ASSERT_EQ(std::count(expected.begin(), expected.end(), file_pair), 0)
      << "the selector pairs episodes 0 and 1, as the file does: the test would not tell the pairs apart";

  auto options = Options("team.jsonl");
  options.level = FeedbackLevel::kTeam;
  const auto first = expected[0];
  {
    RunningServer server(options, nullptr, OrderBy(Ensemble(), "disagreement"));
    EXPECT_EQ(ServedPairs(server), expected);
    // A choice names both episodes of its pair; two of different pairs are refused.
    EXPECT_EQ(Post(server, {{"criterion", "in_circle"}, {"better", expected[1].first}, {"worse", expected[2].first}}), 400);
    ASSERT_EQ(Post(server, {{"criterion", "in_circle"}, {"better", first.second}, {"worse", first.first}}), 200);
    EXPECT_EQ(ServedPairs(server), decltype(expected)(expected.begin() + 1, expected.end()));
  }
  const auto records = ReadLabelFile(options.out, FeedbackLevel::kTeam).team;
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].better, first.second);
  EXPECT_EQ(records[0].worse, first.first);
  // A restart keeps the answered pair and pairs the other episodes again.
  RunningServer resumed(options, nullptr, OrderBy(Ensemble(), "disagreement"));
  EXPECT_EQ(ServedPairs(resumed), ExpectedPairs("disagreement", {first.first, first.second}));
  EXPECT_EQ(List(resumed)["progress"]["labelled"], 1);

  // Records that put one episode in two pairs are refused, naming the line.
  auto overlapping = options;
  overlapping.out = Dir() + "/overlapping.jsonl";
  {
    std::ifstream in(options.out);
    std::string line;
    std::getline(in, line);
    json second = json::parse(line);
    second["worse"] = expected[1].first;
    std::ofstream(overlapping.out) << line << "\n" << second.dump() << "\n";
  }
  try {
    RunningServer refused(overlapping, nullptr, OrderBy(Ensemble(), "disagreement"));
    ADD_FAILURE() << "a label file with one episode in two pairs was accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(overlapping.out + ":2: episodes " + std::to_string(first.second) + " and " +
                                         std::to_string(expected[1].first) + ": an episode of them is in the pair of "
                                         "another record (each episode is in one pair)"),
              std::string::npos)
        << e.what();
  }
}

TEST(UncertaintyOrder, RefitsEveryNLabelsInTheBackgroundAndRanksWhatIsLeftByTheNewModel) {
  const auto options = Options("refit.jsonl");
  const std::string refitted = RefitModelPath(options.out);
  ASSERT_EQ(refitted, Dir() + "/refit.model.h5");
  std::filesystem::remove(refitted);
  UncertaintyOrder order = OrderBy(Ensemble(), "disagreement");
  order.refit_every = 4;
  auto training = std::make_shared<RewardTrainingOptions>();
  training->max_epochs = 1;
  order.refit_training = training;
  RunningServer server(options, nullptr, order);
  EXPECT_NE(server.Summary().find(", served by disagreement on " + Ensemble() + " (generation 0), refitted every 4 labels"),
            std::string::npos)
      << server.Summary();
  EXPECT_EQ(List(server)["model"]["generation"], 0);

  // A skip does not count; four verdicts give 3 training episodes (the fixed 80 %), too few to
  // carve a validation part from: that refit is skipped and --model keeps ranking.
  const int64_t skipped = List(server)["episodes"][List(server)["queue"][0].get<std::size_t>()]["id"].get<int64_t>();
  ASSERT_EQ(Post(server, {{"episode", skipped}, {"criterion", "in_circle"}, {"skip", "cant_tell"}}), 200);
  std::vector<int64_t> answered = {skipped};
  for (const int64_t id : LabelFromTheQueue(server, 4)) answered.push_back(id);
  json model = ModelWhen(server, [](const json& m) { return !m["last_refit"].is_null(); });
  EXPECT_EQ(model["last_refit"]["labels"], 4);
  EXPECT_EQ(model["last_refit"]["outcome"], "skipped") << model.dump();
  EXPECT_EQ(model["generation"], 0);
  EXPECT_FALSE(std::filesystem::exists(refitted));

  // Four more: the fit on all eight is generation 1, written beside the label file, and the
  // queue is what the selector ranks by it.
  for (const int64_t id : LabelFromTheQueue(server, 4)) answered.push_back(id);
  model = ModelWhen(server, [](const json& m) { return m["generation"] == 1 && !m["refitting"].get<bool>(); });
  EXPECT_EQ(model["labels"], 8);
  EXPECT_EQ(model["file"], refitted);
  EXPECT_EQ(model["last_refit"]["outcome"], "fitted");
  ASSERT_TRUE(std::filesystem::exists(refitted));
  const auto loaded = RewardModel::Load(refitted, LoadedRegistry());
  ASSERT_NE(dynamic_cast<RewardEnsemble*>(loaded.get()), nullptr);
  EXPECT_EQ(dynamic_cast<RewardEnsemble&>(*loaded).Size(), 2);
  const json queue = Queue(server);
  EXPECT_EQ(queue.size(), static_cast<std::size_t>(kServed) - answered.size());
  const std::vector<std::size_t> by_refitted = ExpectedRanking("disagreement", answered, refitted);
  ASSERT_NE(by_refitted, ExpectedRanking("disagreement", answered))
      << "the refitted model ranks as --model does: the test would not tell the rankings apart";
  EXPECT_EQ(queue, json(by_refitted));
  EXPECT_NE(server.Summary().find(", served by disagreement on " + refitted + " (generation 1, fitted on 8 labels)"),
            std::string::npos)
      << server.Summary();
}

TEST(UncertaintyOrder, BadInputIsRefusedInOneLineAndNoLabelFileIsMade) {
  const std::string out = Dir() + "/refused.jsonl";
  std::filesystem::remove(out);
  const std::string serve = "label-server --criterion in_circle --port 0 --out " + out + " --episodes ";
  const auto expect = [&](const std::string& arguments, const std::string& message) {
    testing::ExpectRefusal(serve + arguments, message, out);
  };
  expect(Served() + " --order uncertainty",
         "label-server: --order uncertainty needs --model, a reward-model file (.h5) of fit-reward");
  expect(Served() + " --order best --model " + Ensemble(), "label-server: --order 'best' is not one of file, uncertainty");
  expect(Served() + " --model " + Ensemble(), "label-server: --model is read only with --order uncertainty");
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --selector no_such", "'no_such'");
  // --set reaches the selector, which names its parameters.
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --set disagreement.no_such=1", "no_such");
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --level team --refit-every 2",
         "label-server: --refit-every refits at agent level only; a team-level server ranks its pairs once, at start");
  const std::string single = Fit("single", "action_mix", "");
  expect(Served() + " --order uncertainty --model " + single,
         "label-server: --model " + single +
             ": query selector 'disagreement': needs an ensemble of at least 2 members (it measures their "
             "disagreement); it was given 1");
  const std::string lstm = Fit("lstm", "lstm", "--ensemble 2");
  expect(Served() + " --order uncertainty --model " + lstm,
         "label-server: --model " + lstm + " does not fit " + Served() + ": episode 0 has no observations");
  const std::string three = Dir() + "/three.h5";
  RunOrFail("rollout --policy heuristic --episodes 2 --seed 7 --num-envs 2 --no-observations --set num_pursuers=3 --out " + three);
  expect(three + " --order uncertainty --model " + Ensemble(),
         "label-server: --model " + Ensemble() + " does not fit " + three + ": reward model 'action_mix' was made for");
  // --refit-every
  expect(Served() + " --refit-every 3", "label-server: --refit-every is read only with --order uncertainty");
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --refit-every 0",
         "label-server: --refit-every 0 is not a number of labels; expected at least 1");
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --set training.max_epochs=1",
         "--set training.max_epochs=1: expected <evaluator>.<parameter>=<value> naming a component of this command");
  expect(Served() + " --order uncertainty --model " + Ensemble() + " --refit-every 2 --set training.no_such=1",
         "label-server --set training: unknown parameter 'no_such'");
  // The refitted model would be written over --model.
  const std::string beside = RefitModelPath(out);
  std::filesystem::copy_file(Ensemble(), beside, std::filesystem::copy_options::overwrite_existing);
  expect(Served() + " --order uncertainty --model " + beside + " --refit-every 2",
         "label-server: --refit-every writes " + beside + " (beside --out): --out " + beside + " is the same file as --model " +
             beside);
  std::filesystem::remove(beside);
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace prefmarl::cli
