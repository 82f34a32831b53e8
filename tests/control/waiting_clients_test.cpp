// WaitingClients (control/waiting_clients.hpp) on loopback: a crowd of idle
// connections beyond max_waiting is turned away oldest first and the client that
// speaks is handed on; silent connections are closed after their timeout, but
// not one that spoke while the server was busy; one that hung up is not handed on.

#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "control/waiting_clients.hpp"

namespace mrnav::control::igtl {
namespace {

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

// What the peer's side of a closed connection reads: true when the server closed it.
bool closed_by_server(const Connection& c, double wait_s) {
  pollfd p{c.native_handle(), POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(wait_s * 1000)) != 1) return false;
  char b;
  return ::recv(c.native_handle(), &b, 1, MSG_DONTWAIT) == 0;
}

std::string peek(const Connection& c) {
  char b[16] = {};
  const auto n = ::recv(c.native_handle(), b, sizeof b, MSG_PEEK | MSG_DONTWAIT);
  return n > 0 ? std::string(b, static_cast<std::size_t>(n)) : "";
}

TEST(WaitingClients, ACrowdOfIdleConnectionsDoesNotLockOutAClientThatSpeaks) {
  WaitingOptions o;
  o.max_waiting = 64;
  o.silent_timeout_s = 30.0;  // longer than the test: only the bound closes the idle ones
  WaitingClients w("127.0.0.1", 0, o);
  std::vector<Connection> idle;
  for (int i = 0; i < 200; ++i) idle.push_back(Connection::connect("127.0.0.1", w.port(), 1.0));
  EXPECT_FALSE(w.next(0.2));  // nobody spoke
  EXPECT_LE(w.waiting(), 64u);
  EXPECT_EQ(w.stats().accepted, 200u);
  EXPECT_EQ(w.stats().turned_away, 136u);
  EXPECT_TRUE(closed_by_server(idle.front(), 1.0)) << "the oldest idle connection is the one turned away";
  Connection real = Connection::connect("127.0.0.1", w.port(), 1.0);
  real.send(bytes("hello"), 1.0);
  const std::optional<Connection> got = w.next(2.0);
  ASSERT_TRUE(got);
  EXPECT_EQ(peek(*got), "hello");  // not consumed: the server's session reads it whole
  EXPECT_EQ(w.stats().handed_on, 1u);
  EXPECT_LE(w.waiting(), 64u);
}

TEST(WaitingClients, SilentOnesAreClosedButNotOneThatSpokeWhileTheServerWasBusy) {
  WaitingOptions o;
  o.silent_timeout_s = 0.3;
  WaitingClients w("127.0.0.1", 0, o);
  Connection silent = Connection::connect("127.0.0.1", w.port(), 1.0);
  EXPECT_FALSE(w.next(0.6));
  EXPECT_EQ(w.stats().closed_silent, 1u);
  EXPECT_TRUE(closed_by_server(silent, 1.0));
  // Taken in, then the server is busy (no next()) past the timeout while this client speaks.
  Connection patient = Connection::connect("127.0.0.1", w.port(), 1.0);
  EXPECT_FALSE(w.next(0.05));
  EXPECT_EQ(w.waiting(), 1u);
  patient.send(bytes("START"), 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::optional<Connection> got = w.next(0.1);
  ASSERT_TRUE(got);
  EXPECT_EQ(peek(*got), "START");
  EXPECT_EQ(w.stats().closed_silent, 1u);
}

TEST(WaitingClients, OneThatHungUpIsNotHandedOn) {
  WaitingClients w("127.0.0.1", 0);
  { Connection gone = Connection::connect("127.0.0.1", w.port(), 1.0); }
  EXPECT_FALSE(w.next(0.3));
  EXPECT_EQ(w.stats().gone, 1u);
  EXPECT_EQ(w.waiting(), 0u);
}

}  // namespace
}  // namespace mrnav::control::igtl
