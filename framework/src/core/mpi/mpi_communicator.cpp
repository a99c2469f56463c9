#include "mpi_communicator.hpp"

#include <chrono>
#include <climits>
#include <cstdlib>
#include <thread>

// The C API only: Open MPI's deprecated C++ bindings would need libmpi_cxx.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

// MPI counts are int: a larger message would be cut, so it is refused.
int Count(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX)) {
    throw Error(std::string("MPI ") + what + ": " + std::to_string(n) + " elements exceed MPI's int count");
  }
  return static_cast<int>(n);
}

void Check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(std::string("MPI ") + what + " failed: " + std::string(text, static_cast<std::size_t>(length)));
}

// Barrier and Receive wait for other ranks' whole runs (a sweep's), so they poll every millisecond
// rather than spin: a spinning rank would take a core from the ranks still working.
constexpr auto kPoll = std::chrono::milliseconds(1);

void WaitFor(MPI_Request& request, const char* what) {
  for (int done = 0;;) {
    Check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), what);
    if (done) return;
    std::this_thread::sleep_for(kPoll);
  }
}

class MpiWorld final : public Communicator {
 public:
  MpiWorld() {
    int provided = 0;
    // Only the creating thread calls MPI (the network kernels' threads never do).
    Check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    // Errors come back as codes, to be thrown as prefmarl errors, instead of ending the job silently.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiWorld() override { MPI_Finalize(); }

  int Rank() const override { return rank_; }
  int Size() const override { return size_; }
  void AllreduceSum(std::span<float> values) override {
    Check(MPI_Allreduce(MPI_IN_PLACE, values.data(), Count(values.size(), "allreduce"), MPI_FLOAT, MPI_SUM,
                        MPI_COMM_WORLD),
          "MPI_Allreduce");
  }
  void AllreduceSum(std::span<double> values) override {
    Check(MPI_Allreduce(MPI_IN_PLACE, values.data(), Count(values.size(), "allreduce"), MPI_DOUBLE, MPI_SUM,
                        MPI_COMM_WORLD),
          "MPI_Allreduce");
  }
  void AllreduceSum(std::span<int64_t> values) override {
    Check(MPI_Allreduce(MPI_IN_PLACE, values.data(), Count(values.size(), "allreduce"), MPI_INT64_T, MPI_SUM,
                        MPI_COMM_WORLD),
          "MPI_Allreduce");
  }
  int64_t AllreduceMin(int64_t value) override {
    Check(MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_INT64_T, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
    return value;
  }
  void Broadcast(std::span<std::byte> data, int root) override {
    Check(MPI_Bcast(data.data(), Count(data.size(), "broadcast"), MPI_BYTE, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
  void Barrier() override {
    MPI_Request request;
    Check(MPI_Ibarrier(MPI_COMM_WORLD, &request), "MPI_Ibarrier");
    WaitFor(request, "MPI_Ibarrier");
  }
  void Send(int to, int tag, std::string_view message) override {
    Check(MPI_Send(message.data(), Count(message.size(), "send"), MPI_BYTE, to, tag, MPI_COMM_WORLD), "MPI_Send");
  }
  std::string Receive(int from, int tag) override {
    MPI_Status status;
    for (int arrived = 0; !arrived;) {
      Check(MPI_Iprobe(from, tag, MPI_COMM_WORLD, &arrived, &status), "MPI_Iprobe");
      if (!arrived) std::this_thread::sleep_for(kPoll);
    }
    int bytes = 0;
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    std::string message(static_cast<std::size_t>(bytes), '\0');
    Check(MPI_Recv(message.data(), bytes, MPI_BYTE, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    return message;
  }
  [[noreturn]] void Abort(int exit_code) override {
    MPI_Abort(MPI_COMM_WORLD, exit_code);
    std::exit(exit_code);  // MPI_Abort does not return; this keeps [[noreturn]] honest if it did
  }

 private:
  int rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<Communicator> MakeMpiWorld() { return std::make_unique<MpiWorld>(); }

}  // namespace prefmarl
