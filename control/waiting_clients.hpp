#pragma once
// A listening socket for a server that serves one client at a time (the scanner
// emulator, the DICOM receiver): it keeps accepting while the server waits, and
// hands on only a client that has spoken -- its first bytes are waiting to be
// read. Clients that stay silent for `silent_timeout_s` are closed, and beyond
// `max_waiting` connections the longest-waiting silent one is closed, so a crowd
// of idle connections cannot lock a real client out (issue 25: 200 idle
// connections once held both servers, whose listen backlog was 4, for minutes).
// While the server is busy with a client, new ones queue in the kernel's
// backlog (SOMAXCONN) and are taken in on the next call.

#include <chrono>
#include <cstddef>
#include <deque>
#include <optional>
#include <string>

#include "control/igtl_connection.hpp"

namespace mrnav::control::igtl {

struct WaitingOptions {
  std::size_t max_waiting = 64;   // silent connections kept at once
  double silent_timeout_s = 5.0;  // a real client speaks at once (START, A-ASSOCIATE-RQ)
};

struct WaitingStats {
  std::size_t accepted = 0, handed_on = 0, closed_silent = 0, turned_away = 0, gone = 0;
  std::size_t never_spoke() const { return closed_silent + turned_away; }  // closed by us before a byte came
};

class WaitingClients {
 public:
  // Binds host:port (0: any free port) and listens; throws kUnavailable naming the address.
  WaitingClients(const std::string& host, int port, WaitingOptions options = {});
  int port() const { return listener_.port(); }
  // The longest-waiting client with bytes to read, or none within timeout_s. Accepts meanwhile.
  std::optional<Connection> next(double timeout_s);
  std::size_t waiting() const { return waiting_.size(); }
  const WaitingStats& stats() const { return stats_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Waiting {
    Connection link;
    Clock::time_point since;
  };
  void take_in_backlog();
  void close_silent(Clock::time_point now);

  Listener listener_;
  WaitingOptions options_;
  std::deque<Waiting> waiting_;  // in order of arrival
  WaitingStats stats_;
};

}  // namespace mrnav::control::igtl
