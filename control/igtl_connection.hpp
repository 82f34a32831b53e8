#pragma once
// One OpenIGTLink TCP connection and a listening socket (POSIX, IPv4/IPv6 via
// getaddrinfo): every wait has a timeout (poll), sends never raise SIGPIPE, and a
// message is read header first, its body only after the header passed the size
// limit -- memory per connection is bounded by Limits::max_body_bytes.
// Faults are mrnav::Error: kUnavailable when the peer is gone (refused, closed,
// also in the middle of a message) or a wait ran out mid-message; kDataLoss /
// kInvalidInput for a bad message. After a bad CRC the message was consumed and
// the connection stays open; after an untrustworthy header it is closed (the
// framing is lost).

#include <optional>
#include <string>
#include <vector>

#include "control/igtl_message.hpp"

namespace mrnav::control::igtl {

class Connection {
 public:
  Connection() = default;
  explicit Connection(int fd) : fd_(fd) {}
  Connection(Connection&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  Connection& operator=(Connection&& o) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection() { close(); }

  static Connection connect(const std::string& host, int port, double timeout_s);
  bool is_open() const { return fd_ >= 0; }
  int native_handle() const { return fd_; }  // for poll(); the connection still owns it
  void close();
  // Hands the socket over (to DCMTK, say): the caller closes it from now on.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

  void send(const std::vector<std::uint8_t>& bytes, double timeout_s);
  // The next message, or none when no byte of one arrived within timeout_s.
  std::optional<Message> receive(double timeout_s, const Limits& limits);

 private:
  bool read_exact(std::uint8_t* data, std::size_t n, double timeout_s, bool first_byte_may_time_out);
  int fd_ = -1;
};

class Listener {
 public:
  // Binds host:port (port 0: any free port) and listens. Throws kUnavailable naming the address.
  Listener(const std::string& host, int port);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  int port() const { return port_; }
  int native_handle() const { return fd_; }
  std::optional<Connection> accept(double timeout_s);

 private:
  int fd_ = -1;
  int port_ = 0;
};

// "igtl://HOST:PORT" -> host, port; throws kInvalidInput naming `where`.
std::pair<std::string, int> parse_igtl_url(const std::string& url, const std::string& where);

}  // namespace mrnav::control::igtl
