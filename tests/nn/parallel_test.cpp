// nn::ParallelFor / nn::ParallelChunks: chunks on their own threads, nested calls kept on the
// chunk's thread, exceptions carried to the caller without leaving a thread stuck on its own.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "prefmarl/nn/tape.hpp"

namespace prefmarl::nn {
namespace {

// The threads a split of plenty of work runs on.
std::set<std::thread::id> ThreadsOfASplit() {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  ParallelFor(1000, 1e6, [&](int64_t, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    ids.insert(std::this_thread::get_id());
  });
  return ids;
}

TEST(Parallel, NestedCallsInsideAChunkStayOnItsThread) {
  SetNumThreads(2);
  std::mutex mutex;
  std::set<std::thread::id> chunk_threads;
  std::map<int, std::set<std::thread::id>> nested_threads;
  ParallelChunks(2, [&](int chunk) {
    const auto nested = ThreadsOfASplit();
    std::lock_guard<std::mutex> lock(mutex);
    chunk_threads.insert(std::this_thread::get_id());
    nested_threads[chunk] = nested;
  });
  EXPECT_EQ(chunk_threads.size(), 2u);
  for (const auto& [chunk, ids] : nested_threads) EXPECT_EQ(ids.size(), 1u) << "chunk " << chunk;
  EXPECT_EQ(ThreadsOfASplit().size(), 2u);
  SetNumThreads(0);
}

TEST(Parallel, AnExceptionInAChunkReachesTheCallerAndLaterWorkStillSplits) {
  SetNumThreads(2);
  for (int failing : {0, 1}) {  // the caller's chunk, the worker's
    EXPECT_THROW(ParallelChunks(2,
                                [failing](int chunk) {
                                  if (chunk == failing) throw std::runtime_error("chunk failed");
                                }),
                 std::runtime_error);
    EXPECT_EQ(ThreadsOfASplit().size(), 2u);
  }
  SetNumThreads(0);
}

}  // namespace
}  // namespace prefmarl::nn
