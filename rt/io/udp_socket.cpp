#include "rt/io/udp_socket.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "rt/core/error.hpp"
#include "rt/loop/clock.hpp"

namespace amb::io {
namespace {

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::system_error(errno, std::generic_category(), what);
}

}  // namespace

sockaddr_in make_ipv4_address(const std::string& address, std::uint16_t port, const std::string& field) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1)
    throw ConfigError(field, "'" + address + "' is not an IPv4 address (dotted quad, e.g. 127.0.0.1)");
  return a;
}

std::string to_string(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

UdpSocket::UdpSocket(const sockaddr_in& local) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw_errno("socket(AF_INET, SOCK_DGRAM)");
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::system_error(e, std::generic_category(), "bind(" + to_string(local) + ")");
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket& UdpSocket::operator=(UdpSocket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void UdpSocket::connect(const sockaddr_in& peer) {
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0)
    throw_errno("connect(" + to_string(peer) + ")");
}

sockaddr_in UdpSocket::local_address() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) throw_errno("getsockname");
  return a;
}

std::uint16_t UdpSocket::local_port() const { return ntohs(local_address().sin_port); }

long UdpSocket::receive(std::uint8_t* buf, std::size_t size, sockaddr_in* from) noexcept {
  for (;;) {
    socklen_t len = sizeof(sockaddr_in);
    const ssize_t n = ::recvfrom(fd_, buf, size, MSG_DONTWAIT | MSG_TRUNC, reinterpret_cast<sockaddr*>(from),
                                 from != nullptr ? &len : nullptr);
    if (n < 0 && errno == EINTR) continue;
    return static_cast<long>(n);
  }
}

long UdpSocket::send(const std::uint8_t* buf, std::size_t size) noexcept {
  for (;;) {
    const ssize_t n = ::send(fd_, buf, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    return static_cast<long>(n);
  }
}

long UdpSocket::send_to(const std::uint8_t* buf, std::size_t size, const sockaddr_in& to) noexcept {
  for (;;) {
    const ssize_t n = ::sendto(fd_, buf, size, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to),
                               sizeof to);
    if (n < 0 && errno == EINTR) continue;
    return static_cast<long>(n);
  }
}

UdpSocket::Received UdpSocket::receive_until(std::uint8_t* buf, std::size_t size, std::int64_t deadline_ns,
                                             long& length, sockaddr_in* from) noexcept {
  for (;;) {
    length = receive(buf, size, from);
    if (length >= 0) return Received::kDatagram;
    if (errno == ECONNREFUSED) return Received::kRefused;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return Received::kFailed;
    if (!wait_readable(deadline_ns)) return Received::kTimedOut;
  }
}

bool UdpSocket::wait_readable(std::int64_t deadline_ns) noexcept {
  for (;;) {
    const std::int64_t left = deadline_ns - loop::monotonic_now_ns();
    if (left <= 0) return false;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(left / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(left % 1'000'000'000);
    pollfd p{};
    p.fd = fd_;
    p.events = POLLIN;
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return true;
    if (r < 0 && errno != EINTR) return true;  // let receive() surface the error
  }
}

}  // namespace amb::io
