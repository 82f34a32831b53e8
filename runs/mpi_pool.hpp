#pragma once
// The process pool across MPI ranks (`mpirun -np N mrnav sweep ...`): rank 0
// hands jobs out one at a time to the ranks that ask, and works on jobs
// itself in a second thread while it serves them (no rank only schedules).
// Jobs record their own outcome where every rank can write (the sweep's
// output folder, shared between hosts); rank 0 counts them.

#include <complex>
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "runs/process_pool.hpp"

namespace mrnav::runs {

// Whether this process was started by an MPI launcher (Open MPI's mpirun, Hydra's mpiexec,
// Slurm's srun): mrnav initialises MPI only then, and a plain `mrnav` never touches it.
bool launched_by_mpi();

// MPI for the lifetime of the object (MPI_Init_thread, threads funnelled through this one;
// MPI_Finalize). One per process.
class MpiWorld {
 public:
  MpiWorld();
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  // Rank 0's value (its argument) on every rank.
  int broadcast(int value) const;
  std::vector<std::size_t> broadcast(const std::vector<std::size_t>& values) const;
  // The element-wise sum over every rank's `values` (the same size on each), left on rank 0; the
  // other ranks' `values` are unchanged. Called by every rank.
  void sum_to_root(std::vector<std::complex<double>>& values) const;

 private:
  int rank_ = 0, size_ = 1;
};

// Every rank calls it with the same `jobs` (broadcast). `progress` is called on rank 0 only; the
// report is rank 0's (jobs done on every rank, jobs lost on rank 0's thread).
PoolReport run_mpi_pool(const MpiWorld& world, const std::vector<std::size_t>& jobs, const std::function<void(std::size_t)>& job,
                        const std::function<void(std::size_t, std::size_t)>& progress);

}  // namespace mrnav::runs
