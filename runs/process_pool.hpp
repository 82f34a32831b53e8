#pragma once
// Independent jobs (a sweep's runs) spread over worker processes on this
// machine: each worker takes the next job when it has finished one (runs
// differ in length), so the jobs end in about the time of the longest share.
// Processes, not threads: a job that crashes takes one worker with it, not
// the sweep, and no job's state (thread pools, FFT plans) is shared.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace mrnav::runs {

struct PoolReport {
  std::size_t done = 0;  // jobs that returned
  // "worker 2 (pid 4711) ended by signal 9 during job 17": jobs lost with a worker that died.
  std::vector<std::string> lost;
};

// Runs `job(j)` for every j in `jobs`, on `workers` processes forked from this one (1: in this
// process, in order). `job` must record its own outcome (a sweep writes the run's folder) and not
// throw; whatever it throws is reported as lost. `progress(done, total)` is called in this process
// as jobs finish. Workers are killed with this process (Linux's PR_SET_PDEATHSIG): a sweep that
// is killed leaves no worker behind to write runs.
PoolReport run_process_pool(const std::vector<std::size_t>& jobs, int workers, const std::function<void(std::size_t)>& job,
                            const std::function<void(std::size_t, std::size_t)>& progress);

}  // namespace mrnav::runs
