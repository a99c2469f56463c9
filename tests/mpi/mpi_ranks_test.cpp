// Run under `mpiexec -n 2`: after a short data-parallel IPPO training every rank holds the same
// weights (compared weight by weight on rank 0, not through the algorithm's own checksum), and
// ranks that start from different weights are stopped by that checksum.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>

#include "prefmarl/core/algorithm.hpp"
#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/process.hpp"
#include "support/run_files.hpp"

namespace prefmarl {
namespace {

// Tiny IPPO (tests/ippo/tiny.yaml's settings) on this rank's share of 4 games, weights from
// `init_seed`, for `env_steps` (0: the initial weights), the ranks compared every `check_interval`
// iterations.
std::shared_ptr<Algorithm> TrainTiny(Communicator& comm, int init_seed, int64_t check_interval,
                                     int64_t env_steps = 3000) {
  Registry& registry = LoadedRegistry();
  const RankShare share = ShareOf(4, comm.Rank(), comm.Size());
  auto env = CreateEnvironment(registry, "usv_pursuit", YAML::Node(YAML::NodeType::Map),
                               {static_cast<int>(share.count), 1});
  YAML::Node params;
  params["batch_size"] = 1000;
  params["minibatch_size"] = 250;
  params["epochs"] = 2;
  params["threads"] = 1;
  params["init_seed"] = init_seed;
  auto algorithm = registry.Create<Algorithm>("ippo", params);
  TrainOptions options;
  options.total_env_steps = env_steps;
  options.seed = 11;
  options.communicator = &comm;
  options.rank_check_interval = check_interval;
  algorithm->Train(*env, options);
  return algorithm;
}

// Every weight of `policy` as bytes: name, then the floats, per parameter in name order.
std::string WeightBytes(const Policy& policy) {
  const std::string path = testing::ProcessTempDir("mpi_ranks") + "/policy.h5";
  {
    auto file = h5::File::Create(path);
    auto group = file.Root().CreateGroup("policy");
    policy.SaveState(group);
    file.Commit();
  }
  std::string bytes;
  for (const auto& [name, values] : testing::PolicyWeights(path)) {
    bytes += name + '\0';
    bytes.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
  }
  return bytes;
}

TEST(MpiRanks, EveryRankEndsWithTheSameWeights) {
  Communicator& comm = WorldCommunicator();
  ASSERT_EQ(comm.Size(), 2) << "run under mpiexec -n 2";
  // The algorithm's own check out of the way: this test compares the weights themselves.
  const auto algorithm = TrainTiny(comm, 0, 1 << 30);
  const std::string mine = WeightBytes(*algorithm->CurrentPolicy());
  if (comm.Rank() == 1) {
    comm.Send(0, 1, mine);
  } else {
    const std::string theirs = comm.Receive(1, 1);
    ASSERT_EQ(mine.size(), theirs.size());
    EXPECT_TRUE(mine == theirs) << "rank 1's weights differ from rank 0's";
  }
  // Training moved the weights: the same weights on both ranks are not just the shared init.
  const auto initial = TrainTiny(ThisProcessOnly(), 0, 1, 0);
  EXPECT_NE(mine, WeightBytes(*initial->CurrentPolicy()));
}

TEST(MpiRanks, RanksWithDifferentWeightsAreStoppedByTheChecksum) {
  Communicator& comm = WorldCommunicator();
  try {
    TrainTiny(comm, comm.Rank(), 1);
    FAIL() << "ranks that started from different weights trained on";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("ranks diverged after iteration 1"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("1 of 2 ranks"));
  }
}

}  // namespace
}  // namespace prefmarl
