// The `udp` I/O backend: the loop exchanges one sensor frame and one current
// frame per tick with an external rig controller (DSP/FPGA) over UDP.
//
// Why lockstep and daemon-driven. The loop owns the clock (DESIGN.md §1: only
// the clock and the backend change between simulation and rig). Each tick the
// backend waits a bounded time for the rig's sample of that tick, and after
// the controller ran it sends the currents of that tick, which the rig answers
// with the sample of the next tick (protocol in udp_protocol.hpp). So the rig
// needs no clock synchronisation, the exchange costs one datagram each way per
// tick, and a tick never waits longer than `receive_timeout_ns`.
//
// Why strict. Every anomaly makes read_sensors() return kIoError, which the
// loop turns into a latched sensor fault (safe state, DESIGN.md §3):
//  - timeout:    sensor frame k did not arrive within receive_timeout_ns of
//                the start of read_sensors(t_k) (dead peer, lost or very late
//                packet);
//  - lost:       counted when a frame is accepted while earlier requested
//                frames never arrived (one per read that timed out since the
//                previous accepted frame). A lost frame that shows up later
//                is also counted as reordered: counters are events, as in
//                RTP's receiver reports. Not an error of its own: the
//                read that missed the frame already reported its timeout;
//  - reordered:  a valid frame older than the one awaited (late, duplicated
//                or swapped), except frames of ticks the loop itself skipped;
//  - out_of_step: a valid frame from the future (seq > k) or whose
//                tick_time_ns is not seq * period: the rig and the loop
//                disagree about the tick, its samples cannot be trusted;
//  - bad_crc / malformed: CRC mismatch; wrong size, magic, version or type;
//  - receive / send errors from the socket.
// We chose "trip on the first anomaly" over "tolerate N consecutive losses"
// because the rig link is a dedicated point-to-point Ethernet segment on
// which a single loss already means something is wrong (cable, switch, a
// DSP that missed its deadline), and a tolerant policy would have to invent a
// sample for the controller. A tolerance can be added here later without
// touching the loop; the counters already distinguish the causes.
// If the frame of tick k did arrive but an anomaly was seen while waiting for
// it, `out` still receives the frame and the status is kIoError.
//
// Skipped ticks. After an overrun the loop skips ticks; the backend notices
// that tick k does not follow the last current frame it sent and sends a
// hello asking the rig to sample at t_k. The rig's frame for the tick after
// the last write (already in flight) is discarded and counted as `stale`,
// which is not an error.
//
// Real-time properties: read_sensors()/write_currents() are noexcept, never
// allocate, lock or log; the only blocking call is ppoll() bounded by the
// timeout. Buffers are members. The socket is connect()ed to the peer, so the
// kernel drops datagrams from any other source.
//
// Threads: read_sensors()/write_currents() on the loop thread only;
// counters() from any thread (relaxed atomics, single writer).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "rt/io/relaxed_counters.hpp"
#include "rt/io/udp_protocol.hpp"
#include "rt/io/udp_socket.hpp"
#include "rt/loop/io_backend.hpp"

namespace amb::io {

struct UdpBackendConfig {
  std::string local_address = "127.0.0.1";  ///< bind address (loopback by default)
  std::uint16_t local_port = 0;              ///< 0: any free port (see UdpBackend::local_port())
  std::string peer_address = "127.0.0.1";    ///< the rig controller
  std::uint16_t peer_port = 0;               ///< required, 1..65535
  std::int64_t period_ns = 100'000;          ///< must equal LoopConfig::period_ns: seq = t / period
  std::int64_t receive_timeout_ns = 200'000; ///< per read_sensors(), measured from its start
};

/// Snapshot of the counters. Every field counts events since construction.
struct UdpCounters {
  std::uint64_t packets_ok = 0;       ///< sensor frames accepted for their tick
  std::uint64_t lost = 0;             ///< awaited frames that never arrived before a newer one
  std::uint64_t reordered = 0;        ///< valid frames older than the awaited one
  std::uint64_t out_of_step = 0;      ///< frames ahead of the tick, or with an inconsistent tick time
  std::uint64_t bad_crc = 0;          ///< CRC mismatch
  std::uint64_t malformed = 0;        ///< wrong size, magic, version or message type
  std::uint64_t timeouts = 0;         ///< reads that ended without their frame
  std::uint64_t stale = 0;            ///< frames of ticks the loop skipped (not an error)
  std::uint64_t hellos_sent = 0;      ///< resynchronisations (first tick, after skips or failed sends)
  std::uint64_t currents_sent = 0;    ///< current frames sent
  std::uint64_t send_errors = 0;      ///< failed or short sends
  std::uint64_t receive_errors = 0;   ///< recv errors other than "no data" (incl. ECONNREFUSED)
  std::uint64_t read_errors = 0;      ///< read_sensors() calls that returned an error

  static constexpr std::array kFields{&UdpCounters::packets_ok,    &UdpCounters::lost,
                                      &UdpCounters::reordered,     &UdpCounters::out_of_step,
                                      &UdpCounters::bad_crc,       &UdpCounters::malformed,
                                      &UdpCounters::timeouts,      &UdpCounters::stale,
                                      &UdpCounters::hellos_sent,   &UdpCounters::currents_sent,
                                      &UdpCounters::send_errors,   &UdpCounters::receive_errors,
                                      &UdpCounters::read_errors};
};

class UdpBackend final : public loop::IoBackend {
 public:
  /// Validates the configuration (ConfigError naming the field), creates the
  /// socket, binds and connects it (std::system_error).
  explicit UdpBackend(const UdpBackendConfig& config);

  /// Waits for sensor frame k = round(t_s / period) (see the header comment
  /// for what counts as an error). kIoError also for t_s negative or not finite.
  loop::StepStatus read_sensors(double t_s, loop::SensorFrame& out) noexcept override;
  /// Sends current frame k = round(t_s / period); kIoError if the send fails.
  loop::StepStatus write_currents(double t_s, const loop::CurrentFrame& in) noexcept override;

  [[nodiscard]] UdpCounters counters() const noexcept { return c_.snapshot(); }
  [[nodiscard]] std::uint16_t local_port() const { return socket_.local_port(); }
  [[nodiscard]] const UdpBackendConfig& config() const noexcept { return config_; }

 private:
  void bump(std::uint64_t UdpCounters::*counter, std::uint64_t by = 1) noexcept { c_.bump(counter, by); }
  /// Tick index and tick time in ns of t_s; false when t_s is unusable.
  bool tick_of(double t_s, std::uint64_t& k, std::int64_t& t_ns) const noexcept;

  UdpBackendConfig config_;
  UdpSocket socket_;
  RelaxedCounters<UdpCounters> c_;

  // loop-thread state
  bool have_written_ = false;
  std::uint64_t last_written_seq_ = 0;
  bool has_stale_ = false;       ///< a frame answering our last write is superseded by a hello
  std::uint64_t stale_seq_ = 0;  ///< ... and this is its seq
  std::uint64_t missed_since_accept_ = 0;
  udp::Message rx_message_{};
  alignas(8) std::uint8_t rx_buffer_[udp::kMaxPacketSize + 64] = {};
  udp::HelloPacket hello_packet_{};
  udp::CurrentPacket current_packet_{};
};

}  // namespace amb::io
