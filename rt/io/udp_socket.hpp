// The few socket operations the UDP backend and the rig peer share: an owning
// IPv4 datagram socket, address parsing, and a nanosecond-resolution wait.
//
// poll() takes milliseconds, far too coarse for a 100 us period, so waits go
// through ppoll() with a timespec. Sockets are created non-blocking
// (SOCK_NONBLOCK) and every recv/send also passes MSG_DONTWAIT, so no call on
// the real-time path can block beyond the wait it asked for. Construction
// and binding are configuration: they throw (ConfigError for a bad address,
// std::system_error for the operating system refusing); the I/O calls return
// -1/errno like the system calls they wrap and never throw.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace amb::io {

/// Parses a dotted-quad IPv4 address and a port into a sockaddr_in. Throws
/// ConfigError naming `field` when the address does not parse.
sockaddr_in make_ipv4_address(const std::string& address, std::uint16_t port, const std::string& field);

/// "a.b.c.d:port" of an address, for messages.
std::string to_string(const sockaddr_in& a);

class UdpSocket {
 public:
  UdpSocket() = default;
  /// Creates a non-blocking UDP socket bound to `local` (port 0: the kernel
  /// picks a free port; local_port() tells which). Throws std::system_error.
  explicit UdpSocket(const sockaddr_in& local);
  ~UdpSocket();
  UdpSocket(UdpSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  UdpSocket& operator=(UdpSocket&& o) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Fixes the peer: send() goes there and the kernel discards datagrams
  /// from any other source. Throws std::system_error.
  void connect(const sockaddr_in& peer);

  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] std::uint16_t local_port() const;
  [[nodiscard]] sockaddr_in local_address() const;

  /// recv(MSG_DONTWAIT | MSG_TRUNC): the datagram's full length even when it
  /// was longer than `size` (and was truncated), or -1 with errno.
  long receive(std::uint8_t* buf, std::size_t size, sockaddr_in* from = nullptr) noexcept;
  /// send / sendto with MSG_DONTWAIT | MSG_NOSIGNAL; bytes sent or -1.
  long send(const std::uint8_t* buf, std::size_t size) noexcept;
  long send_to(const std::uint8_t* buf, std::size_t size, const sockaddr_in& to) noexcept;

  /// Waits until the socket is readable or CLOCK_MONOTONIC reaches
  /// `deadline_ns`. True when readable (or an error is pending, which the
  /// next receive() reports), false on timeout. Restarts after signals.
  bool wait_readable(std::int64_t deadline_ns) noexcept;

  /// What receive_until() ended with.
  enum class Received : std::uint8_t {
    kDatagram,  ///< one datagram; `length` is its full length (> size: truncated)
    kTimedOut,  ///< nothing before the deadline
    kRefused,   ///< ECONNREFUSED: an earlier send found nobody listening (the error is consumed)
    kFailed,    ///< any other receive error, left in errno
  };
  /// receive(), waiting with wait_readable() until `deadline_ns` while no
  /// datagram is there: the receive loop the backend and the rig peer share.
  Received receive_until(std::uint8_t* buf, std::size_t size, std::int64_t deadline_ns, long& length,
                         sockaddr_in* from = nullptr) noexcept;

 private:
  int fd_ = -1;
};

}  // namespace amb::io
