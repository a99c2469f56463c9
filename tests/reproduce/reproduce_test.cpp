// `prefmarl reproduce` end to end on a tiny config: every table and figure in the report; a second
// run skips every finished stage, also in a moved folder; a changed setting re-runs only what depends on it; a killed run
// continues its interrupted training stage from the checkpoint and ends where an uninterrupted
// run ends; bad configs are refused before anything is written.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

std::string Dir() { return ProcessTempDir("reproduce"); }

const std::string kArgs = "--config " + std::string(PREFMARL_REPRODUCE_TEST_DIR) + "/tiny.yaml --set base_policy=" +
                          std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5 --set finetune.config=" +
                          std::string(PREFMARL_SOURCE_DIR) + "/tests/finetune/tiny.yaml";

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The README's main job, configs/reproduce/quick.yaml, with its stage list as it is and only its
// budgets made tiny: every stage runs and the report holds every part.
TEST(Reproduce, TheMainJobsConfigRunsEveryStageOnTinyBudgets) {
  const std::string dir = Dir() + "/quick";
  fs::remove_all(dir);
  const auto run = RunCli(
      "reproduce --config " + std::string(PREFMARL_SOURCE_DIR) + "/configs/reproduce/quick.yaml --set base_policy=" +
      std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5 --set finetune.config=" + std::string(PREFMARL_SOURCE_DIR) +
      "/configs/finetune.yaml --set dataset.episodes=150 --set environment.params.num_envs=10"
      " --set 'reward.training={max_epochs: 1, patience: 1, threads: 1, validation_fraction: 0.3}'"
      " --set 'reward.team_training={max_epochs: 1}'"
      " --set 'reward.params={gnn_gru: {node_hidden: 8, gru_hidden: 8, head_hidden: 8}, lstm: {hidden: 8, head_hidden: 8}}'"
      " --set 'finetune.set=[total_env_steps=8000, checkpoint_interval=4000, algorithm.params.freeze_actor_steps=2000,"
      " algorithm.params.batch_size=2000, algorithm.params.minibatch_size=500, environment.params.num_envs=10,"
      " evaluation.episodes=10]' --set 'sweep.set=[total_env_steps=4000]' --set evaluation.episodes=10"
      " --set correlation.episodes=20 --out " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto ran = StagesRan(dir);
  // dataset, 3 criteria x (gnn_gru and lstm at two levels, gnn_gru under noise 10 %), reference,
  // 3 x 2 fine-tuning seeds, a sweep of 2 criteria x 4 lambdas, correlation.
  EXPECT_EQ(ran.size(), 1u + 15u + 1u + 6u + 8u + 1u);
  for (const auto& [stage, did] : ran) EXPECT_TRUE(did) << stage;
  const std::string report = ReadText(dir + "/report.md");
  for (const char* part : {"## What this run shows", "## Table II", "## Table V", "## Table III", "## Table IV",
                           "## Fig. 5", "## Fig. 4", "## Fine-tuning speed", "| gnn_gru | team |", "| assignment | base |",
                           "assignment 5; the learned reward paid as potential-based shaping"}) {
    EXPECT_NE(report.find(part), std::string::npos) << part << "\n" << report;
  }
}

TEST(Reproduce, EndToEndThenSkippedThenOnlyWhatAChangeAffects) {
  const std::string dir = Dir() + "/full";
  fs::remove_all(dir);
  const auto first = RunCli("reproduce " + kArgs + " --out " + dir);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::string report = ReadText(dir + "/report.md");
  for (const char* part : {"## Table II", "## Table V", "## Table III", "## Table IV", "## Fig. 5", "## Fine-tuning speed",
                           "## Stages", "## Fig. 4", "| lstm | team |", "| crossing | base |", "figures/fig5_in_circle.svg"}) {
    EXPECT_NE(report.find(part), std::string::npos) << part << "\n" << report;
  }
  for (const char* figure : {"fig5_in_circle.svg", "fig4_base.svg", "fig4_in_circle.svg", "fig4_crossing.svg"}) {
    EXPECT_TRUE(fs::exists(dir + "/figures/" + figure)) << figure;
  }
  const auto results = ReadJson(dir + "/results.json");
  EXPECT_EQ(results["table3"].size(), 2u);
  // Beside Table III, every evaluator's satisfaction before and after each fine-tuning.
  EXPECT_NE(report.find("Every criterion's satisfaction (%, greedy actions), base → fine-tuned"), std::string::npos) << report;
  const auto percent = [](double share) {
    char out[32];
    std::snprintf(out, sizeof(out), "%.1f", 100.0 * share);
    return std::string(out);
  };
  for (const auto& row : results["table3"]) {
    ASSERT_GE(row["every_criterion"].size(), 2u) << row.dump();
    const std::string criterion = row["criterion"];
    std::string expected = "| " + criterion + " |";
    for (const auto& e : row["every_criterion"]) {
      expected.append(" ").append(percent(e["base_greedy"].get<double>())).append(" → ");
      expected.append(percent(e["finetuned_greedy"]["mean"].get<double>())).append(" ± ");
      expected.append(percent(e["finetuned_greedy"]["std"].get<double>())).append(" |");
    }
    EXPECT_NE(report.find(expected + "\n"), std::string::npos) << expected << "\n" << report;
  }
  // The first section says in words, per criterion, whether fine-tuning raised greedy satisfaction
  // past the seeds' spread above the base policy and the control, and counts those criteria.
  const std::size_t findings = report.find("## What this run shows\n");
  ASSERT_NE(findings, std::string::npos) << report;
  EXPECT_LT(findings, report.find("## Table II")) << "the findings come first";
  int raised_count = 0;
  for (const auto& row : results["table3"]) {
    const double tuned = row["finetuned"]["preference_greedy"]["mean"], spread = row["finetuned"]["preference_greedy"]["std"];
    const double base = row["base"]["preference_greedy"], continued = row["continued"]["preference_greedy"];
    const bool raised = tuned - spread > std::max(base, continued), lowered = tuned + spread < base;
    raised_count += raised ? 1 : 0;
    const std::string line = "- **" + row["criterion"].get<std::string>() + "**: the agent-level lstm model orders ";
    const std::size_t at = report.find(line);
    ASSERT_NE(at, std::string::npos) << line << "\n" << report;
    const std::string text = report.substr(at, report.find('\n', at) - at);
    const std::string verdict = raised ? ") raised greedy" : lowered ? ") lowered greedy" : ") did not clearly change greedy";
    EXPECT_NE(text.find(verdict), std::string::npos) << text;
    EXPECT_NE(text.find(percent(base) + " → " + percent(tuned) + " %"), std::string::npos) << text;
  }
  EXPECT_NE(report.find("the control on " + std::to_string(raised_count) + " of 2 criteria."), std::string::npos) << report;
  EXPECT_EQ(results["table4"].size(), 2u);
  EXPECT_EQ(results["table4"][0]["n"], 20);
  EXPECT_EQ(results["fig5"].size(), 2u);
  const auto ran = StagesRan(dir);
  // dataset, 2 x (agent, team, noise 10, the fine-tuning model), reference, 4 fine-tuning, 2 sweep,
  // correlation (the base policy is a file).
  EXPECT_EQ(ran.size(), 1u + 8u + 1u + 4u + 2u + 1u);
  for (const auto& [stage, did] : ran) EXPECT_TRUE(did) << stage;
  // The fine-tuning models train with reward.finetune_training, Table II's with reward.training.
  EXPECT_EQ(ReadJson(dir + "/reward/crossing_agent_lstm_noise0_finetune/summary.json")["epochs"], 2);
  EXPECT_EQ(ReadJson(dir + "/reward/crossing_agent_lstm_noise0/summary.json")["epochs"], 1);
  // The team-level models with reward.team_training's keys over reward.training's.
  EXPECT_EQ(ReadJson(dir + "/reward/crossing_team_lstm_noise0/summary.json")["epochs"], 3);
  EXPECT_NE(ReadText(dir + "/finetune/crossing_seed1/config.yaml").find("crossing_agent_lstm_noise0_finetune/reward_model.h5"),
            std::string::npos);
  EXPECT_NE(report.find("trained apart (`reward.finetune_training`)"), std::string::npos);

  const auto second = RunCli("reproduce " + kArgs + " --out " + dir);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  for (const auto& [stage, did] : StagesRan(dir)) EXPECT_FALSE(did) << stage << " ran again";

  // A moved folder is still finished: no stage's key depends on where the folder is.
  const std::string moved = Dir() + "/moved";
  fs::remove_all(moved);
  fs::rename(dir, moved);
  const auto after_move = RunCli("reproduce " + kArgs + " --out " + moved);
  fs::rename(moved, dir);
  ASSERT_EQ(after_move.exit_code, 0) << after_move.output;
  for (const auto& [stage, did] : StagesRan(dir)) EXPECT_FALSE(did) << stage << " ran again after the folder moved";

  // Another lambda: the fine-tuning runs again; the data, the reward models and the sweep do not.
  const auto third = RunCli("reproduce " + kArgs + " --set finetune.lambda=4 --out " + dir);
  ASSERT_EQ(third.exit_code, 0) << third.output;
  for (const auto& [stage, did] : StagesRan(dir)) {
    EXPECT_EQ(did, stage.rfind("finetune/", 0) == 0) << stage;
  }
  // A lambda of its own for one criterion: only that criterion's runs again.
  const auto fourth =
      RunCli("reproduce " + kArgs + " --set finetune.lambda=4 --set finetune.criterion_lambdas=[crossing=1] --out " + dir);
  ASSERT_EQ(fourth.exit_code, 0) << fourth.output;
  for (const auto& [stage, did] : StagesRan(dir)) {
    EXPECT_EQ(did, stage.rfind("finetune/crossing", 0) == 0) << stage;
  }
  EXPECT_NE(ReadText(dir + "/report.md").find("(lambda: in_circle 4, crossing 1;"), std::string::npos);

  // A dataset of their own for the fine-tuning models: it, they and what reads them run again; the
  // tables' dataset and models and the reference do not.
  const std::string own_data = " --set finetune.lambda=4 --set finetune.criterion_lambdas=[crossing=1] "
                               "--set finetune_dataset.episodes=300 --set finetune_dataset.seed=8";
  const auto fifth = RunCli("reproduce " + kArgs + own_data + " --out " + dir);
  ASSERT_EQ(fifth.exit_code, 0) << fifth.output;
  for (const auto& [stage, did] : StagesRan(dir)) {
    const bool reads_finetune_models = stage == "finetune_dataset" || stage.ends_with("_finetune") ||
                                       stage.rfind("finetune/", 0) == 0 || stage.rfind("sweep/", 0) == 0 ||
                                       stage == "correlation";
    EXPECT_EQ(did, reads_finetune_models) << stage;
  }
  const auto own = ReadJson(dir + "/reward/crossing_agent_lstm_noise0_finetune/summary.json")["episodes"];
  EXPECT_EQ(own["train"].get<int>() + own["validation"].get<int>() + own["heldout"].get<int>(), 300);
  const auto table = ReadJson(dir + "/reward/crossing_agent_lstm_noise0/summary.json")["episodes"];
  EXPECT_EQ(table["train"].get<int>() + table["validation"].get<int>() + table["heldout"].get<int>(), 200);
  EXPECT_NE(ReadText(dir + "/report.md").find("on 300 episodes of their own (`finetune_dataset`, seed 8)"),
            std::string::npos);

  // A distilled online model: it and what reads it run; the models it is distilled from do not.
  const auto sixth = RunCli("reproduce " + kArgs + own_data + " --set 'reward.online_params={hidden: 4}' --out " + dir);
  ASSERT_EQ(sixth.exit_code, 0) << sixth.output;
  for (const auto& [stage, did] : StagesRan(dir)) {
    const bool reads_online_models = stage.ends_with("_online") || stage.rfind("finetune/", 0) == 0 ||
                                     stage.rfind("sweep/", 0) == 0 || stage == "correlation";
    EXPECT_EQ(did, reads_online_models) << stage;
  }
  const auto online = ReadJson(dir + "/reward/crossing_agent_lstm_noise0_finetune_online/summary.json");
  EXPECT_EQ(online["distilled_from"].get<std::string>(), dir + "/reward/crossing_agent_lstm_noise0_finetune/reward_model.h5");
  EXPECT_LT(online["parameters"].get<int>(), ReadJson(dir + "/reward/crossing_agent_lstm_noise0_finetune/summary.json")["parameters"].get<int>());
  EXPECT_NE(ReadText(dir + "/finetune/crossing_seed1/config.yaml").find("crossing_agent_lstm_noise0_finetune_online/reward_model.h5"),
            std::string::npos);
  EXPECT_NE(ReadText(dir + "/report.md").find("with `reward.online_params` hidden 4, distilled from each fine-tuning model"),
            std::string::npos);
  EXPECT_EQ(ReadJson(dir + "/results.json")["online_models"].size(), 2u);

  // The learned reward paid as potential: the fine-tuning and sweep runs again, nothing else.
  const auto seventh = RunCli("reproduce " + kArgs + own_data +
                              " --set 'reward.online_params={hidden: 4}' --set finetune.delivery=potential --out " + dir);
  ASSERT_EQ(seventh.exit_code, 0) << seventh.output;
  for (const auto& [stage, did] : StagesRan(dir)) {
    EXPECT_EQ(did, stage.rfind("finetune/", 0) == 0 || stage.rfind("sweep/", 0) == 0) << stage;
  }
  EXPECT_NE(ReadText(dir + "/finetune/crossing_seed1/config.yaml").find("delivery: potential"), std::string::npos);
  EXPECT_NE(ReadText(dir + "/report.md").find("; the learned reward paid as potential-based shaping, discount 0.99;"),
            std::string::npos);
}

TEST(Reproduce, AKilledRunContinuesItsTrainingStageAndEndsAsAnUninterruptedOne) {
  const std::string whole = Dir() + "/whole", cut = Dir() + "/cut";
  fs::remove_all(whole);
  fs::remove_all(cut);
  ASSERT_EQ(RunCli("reproduce " + kArgs + " --out " + whole).exit_code, 0);
  // Kill the second run as soon as the first fine-tuning run has written a checkpoint, and reap
  // it: a killed process releases its run lock only once it has exited, which can take a while
  // (under ASan, unmapping its memory), so the resume must not start before.
  const std::string checkpoints = cut + "/finetune/in_circle_seed1/checkpoints";
  // Built with += alone: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string chains here.
  std::string script;
  for (const std::string& part : {std::string(PREFMARL_CLI), std::string(" reproduce "), kArgs, std::string(" --out "),
                                  cut, std::string(" > /dev/null 2>&1 & run=$!; for i in $(seq 2000); do ls "), checkpoints,
                                  std::string("/*.h5 > /dev/null 2>&1 && break; sleep 0.02; done; kill -9 $run; wait $run; true")}) {
    script += part;
  }
  const auto killed = RunCommand(script);
  ASSERT_EQ(killed.exit_code, 0) << killed.output;
  const auto record = ReadJson(cut + "/stages/finetune.in_circle_seed1.json");
  ASSERT_FALSE(record["done"].get<bool>()) << "the stage finished before the kill";
  const auto resumed = RunCli("reproduce " + kArgs + " --out " + cut);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("stage finetune/in_circle_seed1: continuing"), std::string::npos) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from"), std::string::npos) << resumed.output;
  EXPECT_EQ(PolicyWeights(cut + "/finetune/in_circle_seed1/policy.h5"),
            PolicyWeights(whole + "/finetune/in_circle_seed1/policy.h5"));
  EXPECT_EQ(ReadJson(cut + "/results.json")["table3"], ReadJson(whole + "/results.json")["table3"]);
}

TEST(Reproduce, ABadConfigIsRefusedBeforeAnythingIsWritten) {
  const std::string out = Dir() + "/bad";
  fs::remove_all(out);
  ExpectRefusal("reproduce " + kArgs + " --set reward.models=[nope] --out " + out, "nope", out);
  ExpectRefusal("reproduce " + kArgs + " --set sweep.criteria=[assignment] --out " + out,
                "'sweep.criteria': 'assignment' is not one of 'criteria'", out);
  ExpectRefusal("reproduce " + kArgs + " --set base_policy=/nowhere.h5 --out " + out, "'/nowhere.h5' is not a file", out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune.lambda=-1 --out " + out, "lambda", out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune.criterion_lambdas=[assignment=5] --out " + out,
                "'finetune.criterion_lambdas': 'assignment=5' is not criterion=lambda with one of 'criteria'", out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune.criterion_lambdas=[in_circle=-2] --out " + out,
                "'in_circle=-2' is not criterion=lambda", out);
  // Its bound is finetune.lambda's (LambdaSpec), so a lambda fine-tuning would refuse is refused here.
  ExpectRefusal("reproduce " + kArgs + " --set finetune.criterion_lambdas=[in_circle=2e6] --out " + out,
                "'in_circle=2e6' is not criterion=lambda with one of 'criteria' and a lambda in [0, 1e+06]", out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune.lambda=2e6 --out " + out, "'lambda' must be in [0, 1e+06]", out);
  ExpectRefusal("reproduce " + kArgs + " --set datset.episodes=3 --out " + out, "datset", out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune_dataset.episodes=-5 --out " + out, "finetune_dataset", out);
  ExpectRefusal("reproduce " + kArgs + " --set 'reward.online_training={max_epochs: 3}' --out " + out,
                "'reward.online_training' needs 'reward.online_params'", out);
  ExpectRefusal("reproduce " + kArgs + " --set 'reward.online_params={hiden: 4}' --out " + out, "hiden", out);
  // tiny.yaml without reward.finetune_training: the fine-tuning models are Table II's.
  const std::string tiny = ReadText(std::string(PREFMARL_REPRODUCE_TEST_DIR) + "/tiny.yaml");
  const std::size_t line = tiny.find("  finetune_training:");
  ASSERT_NE(line, std::string::npos);
  const std::string not_apart = Dir() + "/not_apart.yaml";
  std::ofstream(not_apart) << tiny.substr(0, line) << tiny.substr(tiny.find('\n', line) + 1);
  std::string args = kArgs;
  args.replace(0, args.find(" --set"), "--config " + not_apart);
  ExpectRefusal("reproduce " + args + " --set finetune_dataset.episodes=300 --out " + out,
                "'finetune_dataset' needs 'reward.finetune_training'", out);
}

// An error in a --set names the override; one in the file names the file's line.
TEST(Reproduce, AnErrorNamesTheOverrideOrTheLineThatGaveIt) {
  const std::string out = Dir() + "/origin";
  fs::remove_all(out);
  const std::string config = std::string(PREFMARL_REPRODUCE_TEST_DIR) + "/tiny.yaml";
  ExpectRefusal("reproduce " + kArgs + " --set datset.episodes=3 --out " + out,
                config + ": unknown key 'datset' (--set 'datset.episodes=3'; did you mean 'dataset'?); valid keys: "
                         "base_policy, criteria, base_training, environment, dataset, finetune_dataset, reward, "
                         "finetune, sweep, evaluation, correlation",
                out);
  ExpectRefusal("reproduce " + kArgs + " --set finetune_dataset.episodes=-5 --out " + out,
                config + ": 'finetune_dataset': parameter 'episodes' must be >= 0, got -5 (--set "
                         "'finetune_dataset.episodes=-5')",
                out);
  ExpectRefusal("reproduce " + kArgs + " --set reward.training.max_epoch=3 --out " + out,
                config + ": 'reward.training': unknown parameter 'max_epoch' (--set 'reward.training.max_epoch=3'; did "
                         "you mean 'max_epochs'?)",
                out);
  const std::string tiny = ReadText(config);
  const std::string typo = Dir() + "/typo.yaml";
  std::ofstream(typo) << tiny << "datset: {episodes: 3}\n";
  std::string args = kArgs;
  args.replace(0, args.find(" --set"), "--config " + typo);
  ExpectRefusal("reproduce " + args + " --out " + out,
                typo + ": unknown key 'datset' (line " + std::to_string(std::count(tiny.begin(), tiny.end(), '\n') + 1) +
                    "; did you mean 'dataset'?)",
                out);
}

// One job per folder: a second reproduction on a folder whose lock is held (here by this test, as
// a running reproduction holds it) is refused naming the folder and the holder, and writes nothing.
TEST(Reproduce, ASecondJobOnALockedFolderIsRefusedWithTheHoldersPid) {
  const std::string out = Dir() + "/locked";
  fs::remove_all(out);
  const HeldFolderLock lock(out);
  const auto r = RunCli("reproduce " + kArgs + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out + ": the run is in use by process " + lock.Pid()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/config.yaml"));
  EXPECT_FALSE(fs::exists(out + "/stages"));
}

// An --out that cannot be a folder is one line naming it, exit 1 (bad input), not an internal error.
TEST(Reproduce, AnOutThatCannotBeAFolderIsOneLineNamingIt) { ExpectUnusableOutFolderRefused("reproduce " + kArgs, Dir()); }

// The folder's own config.yaml given as --config: the reproduction would write over its input.
TEST(Reproduce, AConfigInsideTheOutFolderIsRefusedAndKept) {
  const std::string out = Dir() + "/own_config";
  fs::remove_all(out);
  fs::create_directories(out);
  const std::string tiny = ReadText(std::string(PREFMARL_REPRODUCE_TEST_DIR) + "/tiny.yaml");
  std::ofstream(out + "/config.yaml") << tiny;
  std::string args = kArgs;
  args.replace(0, args.find(" --set"), "--config " + out + "/config.yaml");
  ExpectRefusal("reproduce " + args + " --out " + out,
                "--out " + out + ": writing " + out + "/config.yaml would replace --config " + out +
                    "/config.yaml, an input of the command",
                out + "/stages");
  EXPECT_EQ(ReadText(out + "/config.yaml"), tiny);
}

}  // namespace
}  // namespace prefmarl::testing
