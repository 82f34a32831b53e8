#include "control/igtl_connection.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "core/error.hpp"

namespace mrnav::control::igtl {
namespace {

using Clock = std::chrono::steady_clock;

int remaining_ms(Clock::time_point deadline) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return ms <= 0 ? 0 : static_cast<int>(std::min<long long>(ms, 1 << 30));
}

Clock::time_point deadline_after(double s) {
  return Clock::now() + std::chrono::microseconds(static_cast<long long>(std::max(0.0, s) * 1e6));
}

std::string errno_text() { return std::strerror(errno); }

struct AddrInfo {
  addrinfo* list = nullptr;
  ~AddrInfo() {
    if (list) freeaddrinfo(list);
  }
};

void resolve(const std::string& host, int port, bool passive, AddrInfo& out) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  const std::string service = std::to_string(port);
  if (const int rc = getaddrinfo(host.c_str(), service.c_str(), &hints, &out.list); rc != 0)
    throw Error(ErrorCode::kUnavailable, "igtl: cannot resolve " + host + ": " + gai_strerror(rc));
}

}  // namespace

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void Connection::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Connection Connection::connect(const std::string& host, int port, double timeout_s) {
  AddrInfo ai;
  resolve(host, port, false, ai);
  std::string why = "no address";
  for (addrinfo* a = ai.list; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int flags = fcntl(fd, F_GETFL, 0);
    fcntl(fd, F_SETFL, flags | O_NONBLOCK);
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      rc = ::poll(&p, 1, remaining_ms(deadline_after(timeout_s)));
      if (rc == 1) {
        int err = 0;
        socklen_t len = sizeof err;
        getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        rc = err == 0 ? 0 : -1;
        errno = err;
      } else {
        if (rc == 0) errno = ETIMEDOUT;
        rc = -1;
      }
    }
    if (rc == 0) {
      fcntl(fd, F_SETFL, flags);
      const int one = 1;
      setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // small commands must not wait for Nagle
      return Connection(fd);
    }
    why = errno_text();
    ::close(fd);
  }
  throw Error(ErrorCode::kUnavailable, "igtl: cannot connect to " + host + ":" + std::to_string(port) + ": " + why);
}

void Connection::send(const std::vector<std::uint8_t>& bytes, double timeout_s) {
  if (fd_ < 0) throw Error(ErrorCode::kUnavailable, "igtl: send on a closed connection");
  const auto deadline = deadline_after(timeout_s);
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, remaining_ms(deadline)) != 1) {
      close();
      throw Error(ErrorCode::kUnavailable, "igtl: send timed out");
    }
    const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) {
      const std::string why = errno_text();
      close();
      throw Error(ErrorCode::kUnavailable, "igtl: send failed: " + why);
    }
    sent += static_cast<std::size_t>(n);
  }
}

bool Connection::read_exact(std::uint8_t* data, std::size_t n, double timeout_s, bool first_byte_may_time_out) {
  auto deadline = deadline_after(timeout_s);
  std::size_t got = 0;
  while (got < n) {
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, remaining_ms(deadline));
    if (rc == 0) {
      if (got == 0 && first_byte_may_time_out) return false;
      close();
      throw Error(ErrorCode::kUnavailable, "igtl: the peer stalled in the middle of a message");
    }
    if (rc < 0 && errno == EINTR) continue;
    const ssize_t r = rc < 0 ? -1 : ::recv(fd_, data + got, n - got, 0);
    if (r < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (r <= 0) {
      const bool mid = got > 0 || !first_byte_may_time_out;
      close();
      throw Error(ErrorCode::kUnavailable, mid ? "igtl: the peer closed the connection in the middle of a message"
                                               : "igtl: the peer closed the connection");
    }
    // Once a message has begun, the rest follows promptly: a short wait for the first byte (a
    // server polling its stop flag) does not cut a message arriving across it.
    if (got == 0) deadline = std::max(deadline, deadline_after(5.0));
    got += static_cast<std::size_t>(r);
  }
  return true;
}

std::optional<Message> Connection::receive(double timeout_s, const Limits& limits) {
  if (fd_ < 0) throw Error(ErrorCode::kUnavailable, "igtl: receive on a closed connection");
  std::array<std::uint8_t, kHeaderSize> head{};
  if (!read_exact(head.data(), head.size(), timeout_s, true)) return std::nullopt;
  Header h;
  try {
    h = decode_header(head, limits);
  } catch (const Error&) {
    close();  // the body's length cannot be trusted: the stream cannot be resynchronised
    throw;
  }
  std::vector<std::uint8_t> body(h.body_size);
  // The body follows the header promptly; a peer that stops half way is treated as gone.
  read_exact(body.data(), body.size(), std::max(timeout_s, 5.0), false);
  return decode_body(h, std::move(body));
}

Listener::Listener(const std::string& host, int port) {
  AddrInfo ai;
  resolve(host, port, true, ai);
  std::string why = "no address";
  for (addrinfo* a = ai.list; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) {
      sockaddr_storage addr{};
      socklen_t len = sizeof addr;
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
      port_ = addr.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port)
                                         : ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
      fd_ = fd;
      return;
    }
    why = errno_text();
    ::close(fd);
  }
  throw Error(ErrorCode::kUnavailable, "igtl: cannot listen on " + host + ":" + std::to_string(port) + ": " + why);
}

Listener::~Listener() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Connection> Listener::accept(double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, remaining_ms(deadline_after(timeout_s))) != 1) return std::nullopt;
  const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd < 0) return std::nullopt;
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return Connection(fd);
}

std::pair<std::string, int> parse_igtl_url(const std::string& url, const std::string& where) {
  const std::string scheme = "igtl://";
  auto bad = [&](const std::string& why) -> std::pair<std::string, int> {
    throw Error(ErrorCode::kInvalidInput, where + ": \"" + url + "\": " + why + " (expected igtl://HOST:PORT)");
  };
  if (url.rfind(scheme, 0) != 0) return bad("not an igtl:// address");
  const std::string rest = url.substr(scheme.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return bad("no host or port");
  std::string host = rest.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string port_text = rest.substr(colon + 1);
  if (port_text.empty() || port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos) return bad("bad port");
  const int port = std::stoi(port_text);
  if (port < 1 || port > 65535) return bad("port outside 1..65535");
  return {host, port};
}

}  // namespace mrnav::control::igtl
