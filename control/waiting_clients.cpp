#include "control/waiting_clients.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <vector>

namespace mrnav::control::igtl {
namespace {

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
}

bool has_bytes(const Connection& c) {
  char byte;
  return ::recv(c.native_handle(), &byte, 1, MSG_PEEK | MSG_DONTWAIT) > 0;
}

}  // namespace

WaitingClients::WaitingClients(const std::string& host, int port, WaitingOptions options)
    : listener_(host, port), options_(options) {}

void WaitingClients::take_in_backlog() {
  // Bounded per call: a flood cannot keep next() from looking at who has spoken.
  for (std::size_t i = 0; i < 4 * options_.max_waiting + 16; ++i) {
    std::optional<Connection> c = listener_.accept(0.0);
    if (!c) return;
    ++stats_.accepted;
    if (waiting_.size() >= options_.max_waiting) {  // the oldest silent one makes room (or the oldest)
      const auto silent = std::find_if(waiting_.begin(), waiting_.end(), [](const Waiting& w) { return !has_bytes(w.link); });
      waiting_.erase(silent != waiting_.end() ? silent : waiting_.begin());
      ++stats_.turned_away;
    }
    waiting_.push_back({std::move(*c), Clock::now()});
  }
}

void WaitingClients::close_silent(Clock::time_point now) {
  // Silent means no byte waiting: one that spoke while the server was busy with another client
  // is kept, however long ago it arrived.
  const auto limit = seconds(options_.silent_timeout_s);
  const auto silent = [&](const Waiting& w) {
    if (now - w.since < limit || has_bytes(w.link)) return false;
    ++stats_.closed_silent;
    return true;
  };
  waiting_.erase(std::remove_if(waiting_.begin(), waiting_.end(), silent), waiting_.end());
}

std::optional<Connection> WaitingClients::next(double timeout_s) {
  const Clock::time_point deadline = Clock::now() + seconds(std::max(0.0, timeout_s));
  std::vector<pollfd> fds;
  for (;;) {
    take_in_backlog();
    close_silent(Clock::now());
    fds.assign(1, pollfd{listener_.native_handle(), POLLIN, 0});
    for (const Waiting& w : waiting_) fds.push_back({w.link.native_handle(), POLLIN, 0});
    // Wake for the deadline, or when the oldest waiting client's silence runs out.
    Clock::time_point wake = deadline;
    if (!waiting_.empty())
      wake = std::min(wake, waiting_.front().since + seconds(options_.silent_timeout_s));
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(wake - Clock::now()).count();
    const int ready = ::poll(fds.data(), fds.size(), static_cast<int>(std::clamp<long long>(ms, 0, 1 << 30)));
    if (ready > 0) {
      // The first (longest-waiting) client that spoke; those before it that hung up are closed.
      for (std::size_t i = 0; i < waiting_.size();) {
        if (!(fds[i + 1].revents & (POLLIN | POLLHUP | POLLERR))) {
          ++i;
          continue;
        }
        const bool spoke = has_bytes(waiting_[i].link);
        Connection link = std::move(waiting_[i].link);
        waiting_.erase(waiting_.begin() + static_cast<std::ptrdiff_t>(i));
        fds.erase(fds.begin() + static_cast<std::ptrdiff_t>(i + 1));
        if (spoke) {
          ++stats_.handed_on;
          return link;
        }
        ++stats_.gone;
      }
    }
    if (Clock::now() >= deadline) return std::nullopt;
  }
}

}  // namespace mrnav::control::igtl
