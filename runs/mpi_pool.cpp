#include "runs/mpi_pool.hpp"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>

#include "core/error.hpp"

namespace mrnav::runs {
namespace {

constexpr int kAsk = 1;     // worker -> rank 0: the job it finished (-1: none yet)
constexpr int kAssign = 2;  // rank 0 -> worker: its next job (-1: stop)

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw Error(ErrorCode::kUnavailable, std::string("MPI: ") + what + " failed");
}

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

MpiWorld::MpiWorld() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) throw Error(ErrorCode::kUnavailable, "MPI: the library does not allow threads (MPI_THREAD_FUNNELED)");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiWorld::~MpiWorld() { MPI_Finalize(); }

int MpiWorld::broadcast(int value) const {
  check(MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return value;
}

std::vector<std::size_t> MpiWorld::broadcast(const std::vector<std::size_t>& values) const {
  std::uint64_t n = values.size();
  check(MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  std::vector<std::uint64_t> data(values.begin(), values.end());
  data.resize(n);
  if (n > 0) check(MPI_Bcast(data.data(), static_cast<int>(n), MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return {data.begin(), data.end()};
}

void MpiWorld::sum_to_root(std::vector<std::complex<double>>& values) const {
  // As pairs of doubles: a complex sum is the sum of its parts, and MPI_DOUBLE is in every MPI.
  const int count = static_cast<int>(2 * values.size());
  auto* data = reinterpret_cast<double*>(values.data());
  if (rank_ == 0)
    check(MPI_Reduce(MPI_IN_PLACE, data, count, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD), "MPI_Reduce");
  else
    check(MPI_Reduce(data, nullptr, count, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD), "MPI_Reduce");
}

PoolReport run_mpi_pool(const MpiWorld& world, const std::vector<std::size_t>& jobs, const std::function<void(std::size_t)>& job,
                        const std::function<void(std::size_t, std::size_t)>& progress) {
  PoolReport report;
  if (world.rank() != 0) {  // ask, run, ask again with what was done
    std::int64_t finished = -1;
    for (;;) {
      std::int64_t next = -1;
      check(MPI_Send(&finished, 1, MPI_INT64_T, 0, kAsk, MPI_COMM_WORLD), "MPI_Send");
      check(MPI_Recv(&next, 1, MPI_INT64_T, 0, kAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      if (next < 0) break;
      job(jobs[static_cast<std::size_t>(next)]);
      finished = next;
    }
    return report;
  }

  // Rank 0: one counter for the ranks and for its own worker thread.
  std::mutex m;
  std::size_t next = 0;
  const auto claim = [&]() -> std::int64_t {
    std::lock_guard<std::mutex> lock(m);
    return next < jobs.size() ? static_cast<std::int64_t>(next++) : -1;
  };
  std::atomic<std::size_t> done{0};
  std::vector<std::string> lost;
  std::atomic<bool> own_finished{false};
  std::thread own([&] {
    for (std::int64_t i = claim(); i >= 0; i = claim()) {
      try {
        job(jobs[static_cast<std::size_t>(i)]);
        ++done;
      } catch (const std::exception&) {
        std::lock_guard<std::mutex> lock(m);
        lost.push_back("rank 0: job " + std::to_string(jobs[static_cast<std::size_t>(i)]) + " ended in an internal error");
      }
    }
    own_finished = true;
  });

  int stopped = 0;
  std::size_t shown = static_cast<std::size_t>(-1);
  try {
    while (stopped < world.size() - 1 || !own_finished) {
      int waiting = 0;
      MPI_Status status;
      check(MPI_Iprobe(MPI_ANY_SOURCE, kAsk, MPI_COMM_WORLD, &waiting, &status), "MPI_Iprobe");
      if (waiting) {
        std::int64_t finished = -1;
        check(MPI_Recv(&finished, 1, MPI_INT64_T, status.MPI_SOURCE, kAsk, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
        if (finished >= 0) ++done;
        const std::int64_t assigned = claim();
        check(MPI_Send(&assigned, 1, MPI_INT64_T, status.MPI_SOURCE, kAssign, MPI_COMM_WORLD), "MPI_Send");
        if (assigned < 0) ++stopped;
        continue;
      }
      if (done != shown) progress(done, jobs.size()), shown = done;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  } catch (...) {
    own.join();
    throw;
  }
  own.join();
  report.done = done;
  report.lost = lost;
  progress(report.done, jobs.size());
  return report;
}

}  // namespace mrnav::runs
