// `prefmarl rollout` and `prefmarl render` as a user runs them.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "prefmarl/core/episode_io.hpp"
#include "support/process.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;


std::string TempPath(const std::string& name) {
  const fs::path dir = fs::path(PREFMARL_BINARY_DIR) / "test_tmp" / "usv_cli";
  fs::create_directories(dir);
  return (dir / name).string();
}

TEST(RolloutCommand, WritesTheSameEpisodesWhateverTheBatchAndThreads) {
  const std::string a = TempPath("a.h5"), b = TempPath("b.h5");
  const CommandResult one = RunCli("rollout --policy heuristic --episodes 5 --seed 3 --num-envs 1 --out " + a);
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_NE(one.output.find("rollout: 5/5 episodes"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("wrote 5 episodes to " + a), std::string::npos) << one.output;
  const CommandResult many = RunCli("rollout --policy heuristic --episodes 5 --seed 3 --num-envs 4 --threads 2 --out " + b);
  ASSERT_EQ(many.exit_code, 0) << many.output;
  const EpisodeReader ra(a), rb(b);
  ASSERT_EQ(ra.NumEpisodes(), 5);
  ASSERT_EQ(rb.NumEpisodes(), 5);
  for (int k = 0; k < 5; ++k) {
    const EpisodeRecord x = ra.Read(k), y = rb.Read(k);
    EXPECT_EQ(x.id, k);
    EXPECT_EQ(y.id, k);
    EXPECT_EQ(x.x, y.x);
    EXPECT_EQ(x.action, y.action);
    EXPECT_EQ(x.observation, y.observation);
  }
}

// The batch and the threads change how fast episodes are played, not what they hold: copies of one
// collection share a fingerprint, so labels made on one are accepted on the other.
TEST(RolloutCommand, CopiesMadeWithOtherBatchesAndThreadsShareAFingerprintAndLabels) {
  const std::string base = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
  const std::string one = TempPath("copy_one.h5"), two = TempPath("copy_two.h5"), labels = TempPath("copy_one.jsonl");
  ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 6 --seed 9 --num-envs 1 --threads 1 --out " + one).exit_code,
            0);
  ASSERT_EQ(RunCli("rollout --policy " + base + " --episodes 6 --seed 9 --num-envs 4 --threads 2 --out " + two).exit_code,
            0);
  const EpisodeReader a(one), b(two);
  ASSERT_EQ(a.NumEpisodes(), 6);
  ASSERT_EQ(b.NumEpisodes(), 6);
  for (int k = 0; k < 6; ++k) {  // sampled actions: bit for bit the same episodes
    const EpisodeRecord x = a.Read(k), y = b.Read(k);
    EXPECT_EQ(x.x, y.x);
    EXPECT_EQ(x.field_values[usv::kTheta], y.field_values[usv::kTheta]);
    EXPECT_EQ(x.action, y.action);
    EXPECT_EQ(x.reward, y.reward);
    EXPECT_EQ(x.outcome, y.outcome);
  }
  EXPECT_NE(a.Header().params_yaml, b.Header().params_yaml);  // the batch is still recorded
  EXPECT_EQ(a.Fingerprint(), b.Fingerprint());
  ASSERT_EQ(RunCli("label --episodes " + one + " --evaluator in_circle --out " + labels).exit_code, 0);
  const CommandResult imported = RunCli("import-labels --episodes " + two + " --in " + labels +
                                        " --criterion in_circle --out " + TempPath("copy_two.jsonl"));
  EXPECT_EQ(imported.exit_code, 0) << imported.output;
}

TEST(RolloutCommand, AppliesEnvironmentOverrides) {
  const std::string path = TempPath("short.h5");
  const CommandResult run = RunCli("rollout --policy random --episodes 2 --seed 1 --set max_steps=4 --out " + path);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const EpisodeReader reader(path);
  EXPECT_LE(reader.Lengths()[0], 4);
  EXPECT_NE(reader.Header().params_yaml.find("max_steps: 4"), std::string::npos);
}

TEST(RolloutCommand, TheConfigSetsTheBatchUnlessAFlagDoes) {
  const std::string config = TempPath("batch.yaml");
  std::ofstream(config) << "num_envs: 3\nnum_threads: 2\n";
  const std::string from_config = TempPath("batch_config.h5"), from_flag = TempPath("batch_flag.h5");
  ASSERT_EQ(RunCli("rollout --policy random --episodes 6 --seed 1 --env-config " + config + " --out " + from_config)
                .exit_code,
            0);
  ASSERT_EQ(RunCli("rollout --policy random --episodes 6 --seed 1 --env-config " + config +
                   " --num-envs 5 --threads 1 --out " + from_flag)
                .exit_code,
            0);
  const std::string config_params = EpisodeReader(from_config).Header().params_yaml;
  const std::string flag_params = EpisodeReader(from_flag).Header().params_yaml;
  EXPECT_NE(config_params.find("num_envs: 3"), std::string::npos) << config_params;
  EXPECT_NE(config_params.find("num_threads: 2"), std::string::npos) << config_params;
  EXPECT_NE(flag_params.find("num_envs: 5"), std::string::npos) << flag_params;
  EXPECT_NE(flag_params.find("num_threads: 1"), std::string::npos) << flag_params;
}

TEST(RolloutCommand, BadInputGivesOneClearLine) {
  const std::string path = TempPath("never.h5");
  const CommandResult policy = RunCli("rollout --policy runs/ckpt.h5 --episodes 2 --seed 1 --out " + path);
  EXPECT_EQ(policy.exit_code, 1);
  EXPECT_NE(policy.output.find("'runs/ckpt.h5' is neither a registered policy"), std::string::npos) << policy.output;
  EXPECT_NE(policy.output.find("heuristic"), std::string::npos);
  const CommandResult key = RunCli("rollout --policy random --episodes 2 --seed 1 --set attack_range=-1 --out " + path);
  EXPECT_EQ(key.exit_code, 1);
  EXPECT_NE(key.output.find("attack_range"), std::string::npos) << key.output;
  const CommandResult zero = RunCli("rollout --policy random --episodes 0 --seed 1 --out " + path);
  EXPECT_EQ(zero.exit_code, 1);
  EXPECT_NE(zero.output.find("--episodes"), std::string::npos) << zero.output;
  EXPECT_FALSE(fs::exists(path));
}

// A full disk (here a file size limit): the first rows that do not fit end the rollout with one
// line naming the file, exit 1 (not a crash in HDF5's shutdown at exit, 139), and no file left.
TEST(RolloutCommand, AWriteThatFailsEndsTheRolloutAtOnceWithOneLine) {
  const std::string path = TempPath("full.h5");
  fs::remove(path);
  const CommandResult r =
      RunCliWithFileSizeLimit("rollout --policy heuristic --episodes 3000 --seed 1 --num-envs 16 --out " + path, 256);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: " + path + ":/"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cannot write the rows (disk full?)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("3000/3000 episodes"), std::string::npos) << "played every episode first:\n" << r.output;
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(RenderCommand, DrawsAnEpisodeAndRefusesABadIndex) {
  const std::string episodes = TempPath("render.h5"), svg = TempPath("render.svg");
  ASSERT_EQ(RunCli("rollout --policy heuristic --episodes 2 --seed 5 --out " + episodes).exit_code, 0);
  const CommandResult ok = RunCli("render --episodes " + episodes + " --index 1 --animate --out " + svg);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  std::ifstream in(svg);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("<animate"), std::string::npos);
  EXPECT_NE(text.str().find("episode 1:"), std::string::npos);
  const CommandResult bad = RunCli("render --episodes " + episodes + " --index 2 --out " + svg);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("the file has 2 episodes"), std::string::npos) << bad.output;
  const CommandResult missing = RunCli("render --episodes " + TempPath("nothing.h5") + " --out " + svg);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nothing.h5: no such file"), std::string::npos) << missing.output;
}

TEST(RenderCommand, DrawsTheCircleTheInCircleVerdictsUsed) {
  const std::string episodes = TempPath("render_circle.h5"), svg = TempPath("render_circle.svg");
  ASSERT_EQ(RunCli("rollout --policy heuristic --episodes 1 --seed 5 --out " + episodes).exit_code, 0);
  const CommandResult r = RunCli("render --episodes " + episodes +
                                 " --evaluator in_circle --set in_circle.circle_radius=850 --out " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(svg);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("class=\"in-circle\" cx=\"0\" cy=\"0\" r=\"850\""), std::string::npos);
}

}  // namespace
}  // namespace prefmarl::testing
