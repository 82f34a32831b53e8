#pragma once
// Test clients that connect to a server on loopback and never say a word (issue
// 25: a crowd of them once locked real clients out of both servers), and a
// process's resident memory, to show the server does not grow with them.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

namespace mrnav::testing {

class IdleConnections {
 public:
  // Opens n connections to 127.0.0.1:port; those the kernel would not complete are not kept.
  IdleConnections(int port, int n) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    for (int i = 0; i < n; ++i) {
      const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
      if (fd < 0) continue;
      if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) fds_.push_back(fd);
      else ::close(fd);
    }
  }
  ~IdleConnections() {
    for (int fd : fds_) ::close(fd);
  }
  IdleConnections(const IdleConnections&) = delete;
  IdleConnections& operator=(const IdleConnections&) = delete;
  std::size_t size() const { return fds_.size(); }

 private:
  std::vector<int> fds_;
};

// VmRSS of a process in KiB (0 when it is gone).
inline long resident_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long kib = 0;
  while (in >> key)
    if (key == "VmRSS:") return (in >> kib) ? kib : 0;
  return 0;
}

}  // namespace mrnav::testing
