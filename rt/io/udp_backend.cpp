#include "rt/io/udp_backend.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "rt/loop/clock.hpp"

namespace amb::io {

using loop::StepStatus;

namespace {

UdpSocket make_socket(const UdpBackendConfig& c) {
  if (c.peer_port == 0) throw ConfigError("/peer_port", "the rig controller's UDP port is required (1..65535)");
  if (c.period_ns <= 0) throw ConfigError("/period_ns", "must be positive (the loop period)");
  if (c.receive_timeout_ns <= 0 || c.receive_timeout_ns > 10'000'000'000)
    throw ConfigError("/receive_timeout_ns", "must be in (0, 10 s]");
  const sockaddr_in local = make_ipv4_address(c.local_address, c.local_port, "/local_address");
  const sockaddr_in peer = make_ipv4_address(c.peer_address, c.peer_port, "/peer_address");
  UdpSocket s(local);
  s.connect(peer);
  return s;
}

}  // namespace

UdpBackend::UdpBackend(const UdpBackendConfig& config) : config_(config), socket_(make_socket(config)) {}

bool UdpBackend::tick_of(double t_s, std::uint64_t& k, std::int64_t& t_ns) const noexcept {
  // 9e9 s keeps t in ns inside int64; negative times have no tick.
  if (!std::isfinite(t_s) || t_s < 0.0 || t_s > 9.0e9) return false;
  const std::int64_t t_in_ns = std::llround(t_s * 1e9);
  const std::int64_t p = config_.period_ns;
  const std::int64_t kk = (t_in_ns + p / 2) / p;
  k = static_cast<std::uint64_t>(kk);
  t_ns = kk * p;
  return true;
}

StepStatus UdpBackend::read_sensors(double t_s, loop::SensorFrame& out) noexcept {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  if (!tick_of(t_s, k, t_ns)) {
    bump(&UdpCounters::read_errors);
    return StepStatus::kIoError;
  }

  // The rig sends frame k unasked only in answer to current frame k-1.
  // Otherwise ask for it; the answer to our last current frame (if any) is
  // then superseded.
  if (!(have_written_ && last_written_seq_ + 1 == k)) {
    has_stale_ = have_written_;
    stale_seq_ = last_written_seq_ + 1;
    udp::encode_hello(k, t_ns, config_.period_ns, hello_packet_);
    if (socket_.send(hello_packet_.data(), hello_packet_.size()) != static_cast<long>(hello_packet_.size())) {
      bump(&UdpCounters::send_errors);
      bump(&UdpCounters::read_errors);
      return StepStatus::kIoError;
    }
    bump(&UdpCounters::hellos_sent);
  }

  bool anomaly = false, got = false, timed_out = false;
  const std::int64_t deadline_ns = loop::monotonic_now_ns() + config_.receive_timeout_ns;
  while (!got) {
    long n = 0;
    const UdpSocket::Received r = socket_.receive_until(rx_buffer_, sizeof rx_buffer_, deadline_ns, n);
    if (r == UdpSocket::Received::kTimedOut) {
      timed_out = true;
      break;
    }
    if (r != UdpSocket::Received::kDatagram) {
      bump(&UdpCounters::receive_errors);
      anomaly = true;
      if (r == UdpSocket::Received::kRefused) continue;  // ICMP port unreachable: the peer is not there (yet); keep waiting
      break;                                             // anything else: the socket is unusable
    }
    // A truncated datagram (larger than any message) is kWrongSize: malformed.
    const udp::DecodeStatus d = udp::decode_received(rx_buffer_, static_cast<std::size_t>(n), rx_message_);
    if (d != udp::DecodeStatus::kOk) {
      bump(d == udp::DecodeStatus::kBadCrc ? &UdpCounters::bad_crc : &UdpCounters::malformed);
      anomaly = true;
      continue;
    }
    if (rx_message_.header.type != udp::MessageType::kSensorFrame) {
      bump(&UdpCounters::malformed);  // the rig only ever sends sensor frames
      anomaly = true;
      continue;
    }
    const std::uint64_t seq = rx_message_.header.seq;
    if (seq == k) {
      if (rx_message_.header.tick_time_ns != t_ns) {
        bump(&UdpCounters::out_of_step);
        anomaly = true;
        continue;
      }
      out = rx_message_.sensor;
      got = true;
    } else if (has_stale_ && seq == stale_seq_) {
      has_stale_ = false;
      bump(&UdpCounters::stale);
    } else if (seq < k) {
      bump(&UdpCounters::reordered);
      anomaly = true;
    } else {
      bump(&UdpCounters::out_of_step);
      anomaly = true;
    }
  }

  if (got) {
    bump(&UdpCounters::packets_ok);
    // The reads that timed out since the last accepted frame asked for frames
    // that did not come before this newer one: lost. Their error was already
    // reported (as timeouts), so this is bookkeeping, not a new error.
    if (missed_since_accept_ > 0) bump(&UdpCounters::lost, missed_since_accept_);
    missed_since_accept_ = 0;
  } else {
    if (timed_out) bump(&UdpCounters::timeouts);
    ++missed_since_accept_;
    anomaly = true;
  }
  if (anomaly) {
    bump(&UdpCounters::read_errors);
    return StepStatus::kIoError;
  }
  return StepStatus::kOk;
}

StepStatus UdpBackend::write_currents(double t_s, const loop::CurrentFrame& in) noexcept {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;
  if (!tick_of(t_s, k, t_ns)) {
    bump(&UdpCounters::send_errors);
    return StepStatus::kIoError;
  }
  udp::encode_current(k, t_ns, in, current_packet_);
  if (socket_.send(current_packet_.data(), current_packet_.size()) != static_cast<long>(current_packet_.size())) {
    bump(&UdpCounters::send_errors);
    have_written_ = false;  // the rig did not get it: the next read resynchronises
    return StepStatus::kIoError;
  }
  bump(&UdpCounters::currents_sent);
  have_written_ = true;
  last_written_seq_ = k;
  return StepStatus::kOk;
}

}  // namespace amb::io
