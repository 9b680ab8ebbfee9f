// UdpRigPeer: plays the rig controller of the `udp` backend over UDP, for
// tests (in a thread, on loopback) and for the stand-alone amb_rig_peer tool.
//
// It is the other half of the lockstep exchange of udp_protocol.hpp, with a
// real plant behind it (any IoBackend: PointMassRig in the tool and in the
// tests, the simulated paper rig with --plant paper-rig):
//   hello(k, t_k, period)     -> plant.read_sensors(t_k)            -> sensor frame k
//   current frame(k, t_k, u)  -> plant.write_currents(t_k, u),
//                                plant.read_sensors(t_k + period)   -> sensor frame k+1
// So the plant sees exactly the call sequence the loop would make on it
// directly, and a run over UDP reproduces a direct run bit for bit (tested).
// Replies go to the source address of the datagram being answered.
//
// Fault injection, all keyed by the seq of the sensor frame concerned and
// settable from any thread while the peer runs (atomics):
//   drop N        frame N is never sent (a lost packet);
//   swap N        frame N is held back and sent right after frame N+1;
//   corrupt N     frame N is sent with its CRC inverted in one bit;
//   silent from N no sensor frame >= N is sent (dead peer); set_silent(true)
//                 silences at once.
//
// Threads: start() runs serve loops on an owned thread until stop(). The
// plant belongs to that thread while it runs: read it only after stop().
// counters() and the fault knobs work from any thread. Not real-time code:
// it does not allocate per packet, but it makes no further promises.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "rt/io/relaxed_counters.hpp"
#include "rt/io/udp_protocol.hpp"
#include "rt/io/udp_socket.hpp"
#include "rt/loop/io_backend.hpp"

namespace amb::io {

struct UdpRigPeerConfig {
  std::string local_address = "127.0.0.1";
  std::uint16_t local_port = 0;               ///< 0: any free port (see local_port())
  std::int64_t default_period_ns = 100'000;   ///< used until a hello announces the loop's period
  std::int64_t stop_check_interval_ns = 2'000'000;  ///< how long run() waits before looking at its stop flag
};

struct UdpRigPeerCounters {
  std::uint64_t hellos = 0;           ///< hellos answered
  std::uint64_t currents = 0;         ///< current frames applied
  std::uint64_t bad_packets = 0;      ///< datagrams that failed to decode or were of the wrong type
  std::uint64_t sensors_sent = 0;     ///< sensor frames sent (including corrupted and late ones)
  std::uint64_t send_errors = 0;
  std::uint64_t plant_errors = 0;     ///< plant calls that returned an error (no frame sent)
  std::uint64_t dropped = 0;          ///< frames withheld by "drop" or "silent"
  std::uint64_t swapped = 0;          ///< frames sent late by "swap"
  std::uint64_t corrupted = 0;        ///< frames sent with a bad CRC

  static constexpr std::array kFields{
      &UdpRigPeerCounters::hellos,       &UdpRigPeerCounters::currents,     &UdpRigPeerCounters::bad_packets,
      &UdpRigPeerCounters::sensors_sent, &UdpRigPeerCounters::send_errors,  &UdpRigPeerCounters::plant_errors,
      &UdpRigPeerCounters::dropped,      &UdpRigPeerCounters::swapped,      &UdpRigPeerCounters::corrupted};
};

class UdpRigPeer {
 public:
  static constexpr std::int64_t kNone = -1;

  /// Binds the socket (ConfigError for a bad address, std::system_error when
  /// the port is taken). `plant` must outlive the peer.
  UdpRigPeer(const UdpRigPeerConfig& config, loop::IoBackend& plant);
  ~UdpRigPeer();
  UdpRigPeer(const UdpRigPeer&) = delete;
  UdpRigPeer& operator=(const UdpRigPeer&) = delete;

  [[nodiscard]] std::uint16_t local_port() const { return socket_.local_port(); }

  /// Serves on an owned thread until stop() (or destruction).
  void start();
  void stop();
  /// Serves on the calling thread until `stop` becomes true.
  void run(const std::atomic<bool>& stop);
  /// Handles at most one datagram, waiting up to timeout_ns for it; true if
  /// one was handled.
  bool serve_once(std::int64_t timeout_ns);

  // ---- fault injection (any thread) ----
  void drop_sensor_frame(std::int64_t seq) noexcept { drop_seq_.store(seq, std::memory_order_relaxed); }
  void swap_sensor_frames(std::int64_t seq) noexcept { swap_seq_.store(seq, std::memory_order_relaxed); }
  void corrupt_crc_of(std::int64_t seq) noexcept { corrupt_seq_.store(seq, std::memory_order_relaxed); }
  void go_silent_from(std::int64_t seq) noexcept { silent_from_seq_.store(seq, std::memory_order_relaxed); }
  void set_silent(bool silent) noexcept { silent_.store(silent, std::memory_order_relaxed); }

  [[nodiscard]] UdpRigPeerCounters counters() const noexcept { return c_.snapshot(); }
  /// seq of the last sensor frame handed to the socket (kNone before the first).
  [[nodiscard]] std::int64_t last_sent_seq() const noexcept { return last_sent_seq_.load(std::memory_order_relaxed); }

 private:
  void bump(std::uint64_t UdpRigPeerCounters::*counter) noexcept { c_.bump(counter); }
  void handle(std::size_t n, const sockaddr_in& from);
  void answer(std::uint64_t seq, std::int64_t t_ns, const sockaddr_in& to);
  void send_packet(const udp::SensorPacket& p, const sockaddr_in& to);

  UdpRigPeerConfig config_;
  loop::IoBackend& plant_;
  UdpSocket socket_;
  std::int64_t period_ns_;
  std::thread thread_;
  std::atomic<bool> stop_{false};

  std::atomic<std::int64_t> drop_seq_{kNone}, swap_seq_{kNone}, corrupt_seq_{kNone}, silent_from_seq_{kNone};
  std::atomic<bool> silent_{false};
  std::atomic<std::int64_t> last_sent_seq_{kNone};
  RelaxedCounters<UdpRigPeerCounters> c_;  // bumped on the serve thread only

  // serve-thread state
  std::uint8_t rx_buffer_[udp::kMaxPacketSize + 64] = {};
  udp::Message rx_message_{};
  loop::SensorFrame frame_{};
  udp::SensorPacket tx_packet_{};
  bool holding_ = false;  ///< a swapped frame waits in held_packet_
  std::uint64_t held_seq_ = 0;
  udp::SensorPacket held_packet_{};
  sockaddr_in held_to_{};
};

// ---------------------------------------------------------------------------
// Command line of amb_rig_peer (here so that tests can check the parser).

struct RigPeerOptions {
  UdpRigPeerConfig peer;
  double duration_s = 0.0;  ///< 0: until SIGINT/SIGTERM
  std::int64_t drop_seq = UdpRigPeer::kNone, swap_seq = UdpRigPeer::kNone, corrupt_seq = UdpRigPeer::kNone,
               silent_from_seq = UdpRigPeer::kNone;
  bool quiet = false;
  bool help = false;
  std::string plant = "point-mass";  ///< --plant point-mass | paper-rig (the simulated paper rig)
};

/// Parses argv[1..] (without the program name). Throws ConfigError whose
/// field is the flag ("--port") and whose message says what was wrong.
RigPeerOptions parse_rig_peer_options(const std::vector<std::string>& args);
/// The --help text.
std::string rig_peer_usage();

}  // namespace amb::io
