#include "prefmarl/core/communicator.hpp"

#include <cstdlib>
#include <memory>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/random.hpp"
#ifdef PREFMARL_WITH_MPI
#include "mpi/mpi_communicator.hpp"
#endif

namespace prefmarl {
namespace {

// Sub-stream of a job's seed for the shares of ranks > 0.
constexpr uint64_t kRankStream = 0x7a4b5eedULL;

// The job size a launcher announced (Open MPI's mpirun, or a PMI launcher such as srun), with the
// variable that said so; 1 and "" when started alone.
std::pair<int, std::string> LaunchedSize() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name); value != nullptr && *value != '\0') {
      return {std::atoi(value), std::string(name) + "=" + value};
    }
  }
  return {1, ""};
}

std::unique_ptr<Communicator> MakeWorld() {
  const auto [size, variable] = LaunchedSize();
#ifdef PREFMARL_WITH_MPI
  if (!variable.empty()) return MakeMpiWorld();
#else
  if (size > 1) {
    throw ConfigError("started as one of " + std::to_string(size) + " processes (" + variable +
                      ") but this prefmarl was built without MPI; rebuild it with Open MPI (libopenmpi-dev, "
                      "-DPREFMARL_WITH_MPI=ON) or run it without mpirun");
  }
#endif
  return std::make_unique<SingleProcess>();
}

}  // namespace

Communicator::~Communicator() = default;

void SingleProcess::Send(int to, int, std::string_view) {
  throw Error("SingleProcess::Send: no rank " + std::to_string(to) + " in a job of one process");
}

std::string SingleProcess::Receive(int from, int) {
  throw Error("SingleProcess::Receive: no rank " + std::to_string(from) + " in a job of one process");
}

void SingleProcess::Abort(int exit_code) { std::exit(exit_code); }

Communicator& WorldCommunicator() {
  static const std::unique_ptr<Communicator> world = MakeWorld();
  return *world;
}

Communicator& ThisProcessOnly() {
  static SingleProcess alone;
  return alone;
}

uint64_t RankSeed(uint64_t seed, int rank) {
  return rank == 0 ? seed : DeriveSeed(DeriveSeed(seed, kRankStream), static_cast<uint64_t>(rank));
}

RankShare ShareOf(int64_t total, int rank, int size) {
  const int64_t first = total * rank / size, end = total * (rank + 1) / size;
  return {first, end - first};
}

}  // namespace prefmarl
