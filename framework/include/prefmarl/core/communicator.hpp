// Communicator: the ranks of one job (the processes `mpirun -n K` or Slurm's `srun` started) as
// the framework and its plugins see them, with no MPI type in sight.
//
// Use it for data-parallel training (sum gradients over ranks, check that parameters agree) and
// for spreading independent runs over ranks. A single process is a job of one rank: every
// collective below is then the identity, so code written against a Communicator runs unchanged,
// with the same results, without MPI. The MPI implementation exists only in a build with MPI
// (PREFMARL_WITH_MPI); a build without it refuses to run as one of several ranks.
//
// Collectives (AllreduceSum, AllreduceMin, Broadcast, Barrier) must be called by every rank of the
// job in the same order with the same sizes; they block until every rank has called. Calls come
// from one thread (the one that created the world). A Communicator is not copyable and is owned by
// whoever made it; WorldCommunicator() lives until the process exits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace prefmarl {

class Communicator {
 public:
  Communicator() = default;
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;
  virtual ~Communicator();

  // This process's rank in [0, Size()); rank 0 is the one that writes files and reports.
  virtual int Rank() const = 0;
  virtual int Size() const = 0;

  // Element-wise sum over the ranks, in place: afterwards every rank holds the same sums.
  virtual void AllreduceSum(std::span<float> values) = 0;
  virtual void AllreduceSum(std::span<double> values) = 0;
  virtual void AllreduceSum(std::span<int64_t> values) = 0;
  // The smallest `value` of any rank, on every rank.
  virtual int64_t AllreduceMin(int64_t value) = 0;
  // Copies `root`'s bytes into every other rank's `data` (same size on every rank).
  virtual void Broadcast(std::span<std::byte> data, int root) = 0;
  virtual void Barrier() = 0;

  // Point to point: `message` to rank `to` (!= Rank()), tagged `tag` >= 0; returns once the
  // bytes are on their way. Receive() blocks for the next message from `from` with `tag`.
  virtual void Send(int to, int tag, std::string_view message) = 0;
  virtual std::string Receive(int from, int tag) = 0;

  // Ends every rank of the job with `exit_code` (a rank that failed must not leave the others
  // waiting in a collective forever). Alone, exits this process.
  [[noreturn]] virtual void Abort(int exit_code) = 0;
};

// A job of one rank: every collective is the identity, Send/Receive throw (there is no peer).
class SingleProcess final : public Communicator {
 public:
  int Rank() const override { return 0; }
  int Size() const override { return 1; }
  void AllreduceSum(std::span<float>) override {}
  void AllreduceSum(std::span<double>) override {}
  void AllreduceSum(std::span<int64_t>) override {}
  int64_t AllreduceMin(int64_t value) override { return value; }
  void Broadcast(std::span<std::byte>, int) override {}
  void Barrier() override {}
  void Send(int to, int tag, std::string_view message) override;
  std::string Receive(int from, int tag) override;
  [[noreturn]] void Abort(int exit_code) override;
};

// The job this process belongs to. The first call sets it up: under a launcher (mpirun, srun:
// OMPI_COMM_WORLD_SIZE or PMI_SIZE in the environment) in a build with MPI, MPI's world (MPI is
// initialised then and finalised at exit); otherwise a SingleProcess. A build without MPI started
// as one of K > 1 ranks throws ConfigError saying so, rather than run K copies of the same job.
Communicator& WorldCommunicator();

// A process-wide single-process communicator, for callers given none (null = this process alone).
Communicator& ThisProcessOnly();

// The seed of rank `rank`'s share of a job seeded with `seed`: rank 0 keeps `seed`, so a job of
// one rank runs exactly as a single process; rank r > 0 gets its own derived stream.
uint64_t RankSeed(uint64_t seed, int rank);

// [first, first + count) of `total` items dealt to `rank` of `size` ranks in contiguous shares
// that differ by at most one; rank 0 of 1 gets them all.
struct RankShare {
  int64_t first = 0, count = 0;
};
RankShare ShareOf(int64_t total, int rank, int size);

}  // namespace prefmarl
