#include "runs/process_pool.hpp"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "core/error.hpp"

namespace mrnav::runs {
namespace {

constexpr std::size_t kNoJob = static_cast<std::size_t>(-1);

// Shared between the parent and its forked workers (an anonymous shared mapping): lock-free
// atomics are address-free, so they work across processes.
struct PoolState {
  std::atomic<std::size_t> next{0};  // the next job's position in the list
  std::atomic<std::size_t> done{0};
};

[[noreturn]] void worker_loop(PoolState& state, std::atomic<std::size_t>* current, const std::vector<std::size_t>& jobs,
                              const std::function<void(std::size_t)>& job) {
  int status = 0;
  for (;;) {
    const std::size_t i = state.next.fetch_add(1);
    if (i >= jobs.size()) break;
    current->store(jobs[i]);
    try {
      job(jobs[i]);
    } catch (...) {  // the job records its own failures; anything else ends this worker, the job lost
      status = 1;
      break;
    }
    current->store(kNoJob);
    state.done.fetch_add(1);
  }
  std::fflush(nullptr);
  _exit(status);  // not exit(): the parent's atexit handlers and static objects are the parent's
}

}  // namespace

PoolReport run_process_pool(const std::vector<std::size_t>& jobs, int workers, const std::function<void(std::size_t)>& job,
                            const std::function<void(std::size_t, std::size_t)>& progress) {
  PoolReport report;
  if (jobs.empty()) return report;
  workers = std::clamp(workers, 1, static_cast<int>(std::min<std::size_t>(jobs.size(), 256)));
  if (workers == 1) {
    for (std::size_t j : jobs) {
      try {
        job(j);
        ++report.done;
      } catch (const std::exception&) {
        report.lost.push_back("job " + std::to_string(j) + " ended in an internal error");
      }
      progress(report.done, jobs.size());
    }
    return report;
  }

  const std::size_t bytes = sizeof(PoolState) + sizeof(std::atomic<std::size_t>) * static_cast<std::size_t>(workers);
  void* shared = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shared == MAP_FAILED) throw Error(ErrorCode::kUnavailable, std::string("worker pool: mmap failed: ") + std::strerror(errno));
  auto* state = new (shared) PoolState;
  auto* current = reinterpret_cast<std::atomic<std::size_t>*>(static_cast<char*>(shared) + sizeof(PoolState));
  for (int w = 0; w < workers; ++w) new (&current[w]) std::atomic<std::size_t>(kNoJob);

  std::vector<pid_t> pids;
  std::fflush(nullptr);  // what is buffered now would be written once per worker
  for (int w = 0; w < workers; ++w) {
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) break;  // fewer workers than asked: the ones started take every job
    if (pid == 0) {
      // A worker ends with the sweep that started it (killed, it would go on writing runs).
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(1);
      worker_loop(*state, &current[w], jobs, job);
    }
    pids.push_back(pid);
  }
  if (pids.empty()) {
    munmap(shared, bytes);
    throw Error(ErrorCode::kUnavailable, std::string("worker pool: fork failed: ") + std::strerror(errno));
  }

  std::size_t running = pids.size(), shown = kNoJob;
  while (running > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      --running;
      const auto w = static_cast<std::size_t>(std::find(pids.begin(), pids.end(), pid) - pids.begin());
      const std::size_t held = w < pids.size() ? current[w].load() : kNoJob;
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      if (!clean || held != kNoJob) {
        const std::string how = WIFSIGNALED(status) ? "ended by signal " + std::to_string(WTERMSIG(status))
                                                    : "exited with status " + std::to_string(WEXITSTATUS(status));
        report.lost.push_back("worker " + std::to_string(w + 1) + " (pid " + std::to_string(pid) + ") " + how +
                              (held != kNoJob ? " during job " + std::to_string(held) : ""));
      }
      continue;
    }
    if (pid < 0 && errno != EINTR) break;
    const std::size_t done = state->done.load();
    if (done != shown) progress(done, jobs.size()), shown = done;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  report.done = state->done.load();
  progress(report.done, jobs.size());
  munmap(shared, bytes);
  return report;
}

}  // namespace mrnav::runs
