// A loopback address that refuses connections for the whole test process.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <string>

namespace grancyl::test {

// Binds a free loopback port and never listens on it: connecting gets "connection refused".
// The socket stays open until the process exits, so neither the kernel (ephemeral ports,
// port 0 servers) nor another test can hand the port out meanwhile; a bind-note-close port
// could be reused by a parallel test's server within milliseconds.
inline std::string closed_port_address() {
  static const std::string address = [] {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      return std::string("127.0.0.1:1");  // port 1: privileged, nothing listens there
    return "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  }();
  return address;
}

}  // namespace grancyl::test
