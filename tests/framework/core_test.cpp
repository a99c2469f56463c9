// Random streams, the thread pool, configuration overrides and atomic writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/parallel.hpp"
#include "prefmarl/core/random.hpp"
#include "prefmarl/core/temporary_file.hpp"

namespace prefmarl {
namespace {

TEST(Random, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const uint64_t va = a.Next();
    EXPECT_EQ(va, b.Next());
    EXPECT_NE(va, c.Next());
  }
}

TEST(Random, DerivedSeedsAreDistinctPerStream) {
  std::set<uint64_t> seen;
  for (uint64_t stream = 0; stream < 10000; ++stream) seen.insert(DeriveSeed(7, stream));
  EXPECT_EQ(seen.size(), 10000u);
  EXPECT_NE(DeriveSeed(7, 0), DeriveSeed(8, 0));
}

TEST(Random, UniformAndBelowStayInRangeWithTheRightMean) {
  Rng rng(1);
  double sum = 0.0;
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 30000; ++i) {
    const double u = rng.Uniform(2.0, 4.0);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 4.0);
    sum += u;
    ++counts[rng.Below(3)];
  }
  EXPECT_NEAR(sum / 30000, 3.0, 0.02);
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(ThreadPool, CoversTheRangeExactlyOnceInContiguousChunks) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (int64_t n : {1, 2, 5, 250}) {
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(n));
      std::atomic<int> chunks{0};
      pool.ParallelFor(n, [&](int64_t begin, int64_t end) {
        ++chunks;
        for (int64_t i = begin; i < end; ++i) ++hits[static_cast<std::size_t>(i)];
      });
      for (auto& h : hits) EXPECT_EQ(h.load(), 1);
      EXPECT_LE(chunks.load(), threads);
    }
  }
}

TEST(ThreadPool, ReusableForManyRounds) {
  ThreadPool pool(2);
  std::atomic<int64_t> total{0};
  for (int round = 0; round < 1000; ++round) {
    pool.ParallelFor(10, [&](int64_t b, int64_t e) { total += e - b; });
  }
  EXPECT_EQ(total.load(), 10000);
}

TEST(ThreadPool, AnExceptionInAChunkReachesTheCaller) {
  ThreadPool pool(2);
  for (int64_t failing : {0, 9}) {  // the caller's chunk, a worker's chunk
    EXPECT_THROW(pool.ParallelFor(10,
                                  [&](int64_t b, int64_t e) {
                                    if (b <= failing && failing < e) throw std::runtime_error("chunk failed");
                                  }),
                 std::runtime_error);
  }
  std::atomic<int64_t> total{0};
  pool.ParallelFor(10, [&](int64_t b, int64_t e) { total += e - b; });  // still usable
  EXPECT_EQ(total.load(), 10);
}

TEST(ThreadPool, WakesWorkersThatWentToSleepBetweenRounds) {
  // Pauses far longer than the pool's spin make the workers sleep in the kernel before each round.
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    std::atomic<int64_t> total{0};
    for (int round = 0; round < 20; ++round) {
      if (round % 2) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      pool.ParallelFor(9, [&](int64_t b, int64_t e) { total += e - b; });
      ASSERT_EQ(total.load(), 9 * (round + 1));
    }
  }
}

TEST(ThreadCount, TheDefaultIsTheProcesssShareOfItsCoresAndAnExplicitCountWins) {
  EXPECT_EQ(ResolveThreadCount(0, {2, 2}), 1);  // two ranks on two cores: one thread each
  EXPECT_EQ(ResolveThreadCount(0, {2, 1}), 2);
  EXPECT_EQ(ResolveThreadCount(0, {16, 3}), 5);
  EXPECT_EQ(ResolveThreadCount(0, {1, 4}), 1);  // never none
  EXPECT_EQ(ResolveThreadCount(-1, {8, 2}), 4);
  EXPECT_EQ(ResolveThreadCount(2, {2, 2}), 2);  // an explicit setting wins
  EXPECT_EQ(ResolveThreadCount(3, {1, 1}), 3);
}

// The cores come from the affinity mask and the ranks from Open MPI's local size.
TEST(ThreadCount, ReadsTheAffinityMaskAndTheLocalRanks) {
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof(saved), &saved), 0);
  std::thread([&] {
    cpu_set_t one;
    CPU_ZERO(&one);
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (!CPU_ISSET(cpu, &saved)) continue;
      CPU_SET(cpu, &one);
      break;
    }
    ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
    EXPECT_EQ(ThisProcessCores().in_affinity_mask, 1);
    EXPECT_EQ(ResolveThreadCount(0), 1);
  }).join();
  EXPECT_EQ(ThisProcessCores().in_affinity_mask, CPU_COUNT(&saved));
  const char* previous = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const std::string kept = previous ? previous : "";
  setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "2", 1);
  EXPECT_EQ(ThisProcessCores().local_ranks, 2);
  EXPECT_EQ(ResolveThreadCount(0), std::max(1, CPU_COUNT(&saved) / 2));
  EXPECT_EQ(ResolveThreadCount(3), 3);
  setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "two", 1);
  EXPECT_EQ(ThisProcessCores().local_ranks, 1);
  if (previous) {
    setenv("OMPI_COMM_WORLD_LOCAL_SIZE", kept.c_str(), 1);
  } else {
    unsetenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  }
}

TEST(EnvironmentBatch, ReadsTheBatchOfAConfigAndRefusesWhatIsNoWholeNumber) {
  const EnvironmentBatch defaults{16, 1};
  const EnvironmentBatch given = EnvironmentBatch::FromYaml(YAML::Load("{num_envs: 3, attack_range: 5}"), defaults, "c.yaml");
  EXPECT_EQ(given.num_envs, 3);
  EXPECT_EQ(given.num_threads, 1);
  EXPECT_EQ(EnvironmentBatch::FromYaml(YAML::Node(), defaults, "c.yaml").num_envs, 16);
  const auto message = [&](const std::string& yaml) {
    try {
      EnvironmentBatch::FromYaml(YAML::Load(yaml), defaults, "c.yaml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("{num_envs: abc}"), "c.yaml: num_envs is 'abc'; expected a whole number >= 1");
  EXPECT_EQ(message("{num_envs: 0}"), "c.yaml: num_envs is '0'; expected a whole number >= 1");
  EXPECT_EQ(message("{num_threads: -1}"), "c.yaml: num_threads is '-1'; expected a whole number >= 0");
  EXPECT_EQ(EnvironmentBatch::FromYaml(YAML::Load("{num_threads: 0}"), defaults, "c.yaml").num_threads, 0);
  EXPECT_EQ(message("{num_envs: [1, 2]}"), "c.yaml: num_envs is not a single value; expected a whole number >= 1");
  std::string error;
  EXPECT_TRUE((EnvironmentBatch{2, 0}).IsValid(&error));
  EXPECT_FALSE((EnvironmentBatch{2, -1}).IsValid(&error));
  EXPECT_EQ(error, "num_threads -1 must be >= 0 (0 = the process's share of its cores)");
}

// The smallest environment: it only declares its spec, to see what InitBatch accepts.
class DeclaringEnvironment final : public Environment {
 public:
  explicit DeclaringEnvironment(std::vector<std::string> event_kinds) {
    EnvironmentSpec spec{1, 1, 1, 1, 2, 10, std::move(event_kinds), {}, {}};
    InitBatch(spec);
  }
  AgentStates State(int) const override { return {}; }

 protected:
  void DoResetEnv(int, uint64_t) override {}
  void DoResetFromState(int, const AgentStates&) override {}
  void DoStep(std::span<const int32_t>, int, int) override {}
  Outcome DoOutcome(int) const override { return Outcome::kTimeout; }
  void DoBeginRecord(int, EpisodeRecord&) const override {}
};

TEST(EnvironmentBatch, EventKindsMustBeDistinctSnakeCaseNamesThatAnInt8Numbers) {
  const auto message = [](std::vector<std::string> kinds) {
    try {
      const DeclaringEnvironment env(std::move(kinds));
      return std::string("accepted ") + std::to_string(env.Spec().event_kinds.size());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(message({"caught", "left_square_2"}), "accepted 2");
  EXPECT_EQ(message({}), "accepted 0");
  EXPECT_EQ(message({"caught", "Left square"}),
            "environment: event kind 'Left square' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
  EXPECT_EQ(message({"caught", "caught"}),
            "environment: event kind 'caught' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
  EXPECT_EQ(message({""}), "environment: event kind '' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
  std::vector<std::string> many;
  for (int k = 0; k < 128; ++k) many.push_back("kind_" + std::to_string(k));
  EXPECT_EQ(message(many), "environment: 128 event kinds declared; at most 127");
  many.pop_back();
  EXPECT_EQ(message(many), "accepted 127");
}

// State fields and pair flags follow the same rules and may not take the names of the arrays
// every record has.
TEST(EnvironmentBatch, StateFieldsAndPairFlagsAreDistinctSnakeCaseNamesOfTheirOwn) {
  const auto message = [](std::vector<StateFieldSpec> fields, std::vector<std::string> flags) {
    EnvironmentSpec spec{1, 1, 1, 1, 2, 10, {}, std::move(fields), std::move(flags)};
    try {
      ValidateDeclaration(spec, "environment 'g'");
      return std::string("accepted");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(message({{"speed", FieldType::kReal}, {"hits", FieldType::kCount}}, {"in_range"}), "accepted");
  EXPECT_EQ(message({{"x", FieldType::kReal}}, {}),
            "environment 'g': state field 'x' is one every record has already (x, y, alive)");
  EXPECT_EQ(message({{"speed", FieldType::kReal}, {"speed", FieldType::kCount}}, {}),
            "environment 'g': state field 'speed' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
  EXPECT_EQ(message({}, {"reward"}),
            "environment 'g': pair flag 'reward' is named as a per-step array every record has (observation, action, reward)");
  EXPECT_EQ(message({}, {"In range"}),
            "environment 'g': pair flag 'In range' is empty, repeated or not snake_case (lower-case letters, digits and '_')");
}

TEST(EnvironmentBatch, TheDefaultEnvironmentIsTheOnlyOneRegistered) {
  Registry registry;
  const auto message = [&] {
    try {
      return DefaultEnvironment(registry, "--env");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(message(), "no environment is registered (load a plugin that has one)");
  for (const char* name : {"sea", "lake"}) {
    ComponentInfo info;
    info.interface_name = Environment::kInterfaceName;
    info.name = name;
    info.source = "<test>";
    registry.Add(std::move(info));
    if (std::string(name) == "sea") {
      EXPECT_EQ(message(), "sea");
    }
  }
  EXPECT_EQ(message(), "--env is required: several environments are registered (lake, sea)");
}

TEST(Config, OverridesSetNestedKeysAndParseValuesAsYaml) {
  YAML::Node config = YAML::Load("ippo: {actor_lr: 0.1}\nseed: 1\n");
  ApplyOverrides(config, {"ippo.actor_lr=3e-4", "seed=7", "env.usv.attack_range=100", "tags=[a, b]"});
  EXPECT_DOUBLE_EQ(config["ippo"]["actor_lr"].as<double>(), 3e-4);
  EXPECT_EQ(config["seed"].as<int>(), 7);
  EXPECT_EQ(config["env"]["usv"]["attack_range"].as<int>(), 100);
  EXPECT_EQ(config["tags"].size(), 2u);
}

TEST(Config, OverrideThroughAScalarIsRefused) {
  YAML::Node config = YAML::Load("seed: 1\n");
  EXPECT_THROW(ApplyOverrides(config, {"seed.x=2"}), ConfigError);
  EXPECT_THROW(ApplyOverrides(config, {"=2"}), ConfigError);
  EXPECT_THROW(ApplyOverrides(config, {"a..b=2"}), ConfigError);
}

TEST(Config, AtomicWriteReplacesWholeFileAndLeavesNoTemporary) {
  const std::string dir = std::string(PREFMARL_BINARY_DIR) + "/tests/framework/atomic";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/out.txt";
  WriteFileAtomically(path, "first\n");
  WriteFileAtomically(path, "second\n");
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "second\n");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_THROW(WriteFileAtomically(dir + "/missing_folder/x.txt", "x"), FileError);
}

// Ctrl-C or SIGTERM while a file is being written: the signal still ends the process, and the
// temporary is gone (the child stands for a `prefmarl rollout` that is interrupted).
TEST(TemporaryFile, ASignalRemovesTheTemporaryAndStillEndsTheProcess) {
  const std::string dir = std::string(PREFMARL_BINARY_DIR) + "/tests/framework/signal";
  std::filesystem::create_directories(dir);
  for (const int signal_number : {SIGINT, SIGTERM}) {
    const std::string path = dir + "/out_" + std::to_string(signal_number) + ".h5";
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      TemporaryFile file(path);
      std::ofstream(file.Temporary()) << "partial";
      std::raise(signal_number);
      ::_exit(0);  // not reached
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal_number) << status;
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
    EXPECT_FALSE(std::filesystem::exists(path));
  }
}

TEST(TemporaryFile, CommitMovesTheFileIntoPlaceAndDroppingItRemovesIt) {
  const std::string dir = std::string(PREFMARL_BINARY_DIR) + "/tests/framework/temporary";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    TemporaryFile kept(dir + "/kept.txt");
    std::ofstream(kept.Temporary()) << "whole";
    kept.Commit();
    TemporaryFile dropped(dir + "/dropped.txt");
    std::ofstream(dropped.Temporary()) << "part";
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/kept.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/kept.txt.tmp"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/dropped.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/dropped.txt.tmp"));
}

// A run killed at any moment leaves a log that ends on a whole line: each line is in the file
// as soon as it is logged.
TEST(Logging, EveryLineIsInTheLogFileWhenItIsLogged) {
  const std::string path = std::string(PREFMARL_BINARY_DIR) + "/tests/framework/log_flush.txt";
  std::filesystem::remove(path);
  AddLogFile(path);
  Log().warn("first line of the flush test");
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("first line of the flush test\n"), std::string::npos) << text;
}

}  // namespace
}  // namespace prefmarl
