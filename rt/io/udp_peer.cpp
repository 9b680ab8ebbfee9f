#include "rt/io/udp_peer.hpp"

#include <charconv>
#include <cmath>

#include "rt/core/error.hpp"
#include "rt/loop/clock.hpp"

namespace amb::io {

UdpRigPeer::UdpRigPeer(const UdpRigPeerConfig& config, loop::IoBackend& plant)
    : config_(config),
      plant_(plant),
      socket_(make_ipv4_address(config.local_address, config.local_port, "/local_address")),
      period_ns_(config.default_period_ns) {
  if (config.default_period_ns <= 0) throw ConfigError("/default_period_ns", "must be positive");
  if (config.stop_check_interval_ns <= 0) throw ConfigError("/stop_check_interval_ns", "must be positive");
}

UdpRigPeer::~UdpRigPeer() { stop(); }

void UdpRigPeer::start() {
  if (thread_.joinable()) return;
  stop_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { run(stop_); });
}

void UdpRigPeer::stop() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

void UdpRigPeer::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) serve_once(config_.stop_check_interval_ns);
}

bool UdpRigPeer::serve_once(std::int64_t timeout_ns) {
  const std::int64_t deadline = loop::monotonic_now_ns() + timeout_ns;
  for (;;) {
    sockaddr_in from{};
    long n = 0;
    const UdpSocket::Received r = socket_.receive_until(rx_buffer_, sizeof rx_buffer_, deadline, n, &from);
    if (r == UdpSocket::Received::kRefused) continue;  // an earlier reply found nobody listening; the error is now consumed
    if (r != UdpSocket::Received::kDatagram) return false;
    handle(static_cast<std::size_t>(n), from);
    return true;
  }
}

void UdpRigPeer::handle(std::size_t n, const sockaddr_in& from) {
  if (udp::decode_received(rx_buffer_, n, rx_message_) != udp::DecodeStatus::kOk) {
    bump(&UdpRigPeerCounters::bad_packets);
    return;
  }
  const udp::Header& h = rx_message_.header;
  switch (h.type) {
    case udp::MessageType::kHello: {
      bump(&UdpRigPeerCounters::hellos);
      if (rx_message_.period_ns > 0) period_ns_ = rx_message_.period_ns;
      holding_ = false;  // a resync supersedes a held frame
      answer(h.seq, h.tick_time_ns, from);
      return;
    }
    case udp::MessageType::kCurrentFrame: {
      bump(&UdpRigPeerCounters::currents);
      if (control::is_error(plant_.write_currents(static_cast<double>(h.tick_time_ns) / 1e9, rx_message_.current))) {
        bump(&UdpRigPeerCounters::plant_errors);
        return;
      }
      answer(h.seq + 1, h.tick_time_ns + period_ns_, from);
      return;
    }
    case udp::MessageType::kSensorFrame: bump(&UdpRigPeerCounters::bad_packets); return;  // that is our job
  }
}

void UdpRigPeer::answer(std::uint64_t seq, std::int64_t t_ns, const sockaddr_in& to) {
  // Sample even when the frame is then withheld: the plant must see the same
  // calls whatever the network does to the answer.
  if (control::is_error(plant_.read_sensors(static_cast<double>(t_ns) / 1e9, frame_))) {
    bump(&UdpRigPeerCounters::plant_errors);
    return;
  }
  const auto s = static_cast<std::int64_t>(seq);
  const std::int64_t silent_from = silent_from_seq_.load(std::memory_order_relaxed);
  if (silent_.load(std::memory_order_relaxed) || (silent_from != kNone && s >= silent_from) ||
      drop_seq_.load(std::memory_order_relaxed) == s) {
    bump(&UdpRigPeerCounters::dropped);
    return;
  }
  udp::encode_sensor(seq, t_ns, frame_, tx_packet_);
  if (corrupt_seq_.load(std::memory_order_relaxed) == s) {
    tx_packet_[udp::kSensorPacketSize - 1] ^= 0x01;  // last CRC byte
    bump(&UdpRigPeerCounters::corrupted);
  }
  if (swap_seq_.load(std::memory_order_relaxed) == s) {
    held_packet_ = tx_packet_;
    held_seq_ = seq;
    held_to_ = to;
    holding_ = true;
    return;
  }
  send_packet(tx_packet_, to);
  last_sent_seq_.store(s, std::memory_order_relaxed);
  if (holding_ && seq == held_seq_ + 1) {
    send_packet(held_packet_, held_to_);
    holding_ = false;
    bump(&UdpRigPeerCounters::swapped);
  }
}

void UdpRigPeer::send_packet(const udp::SensorPacket& p, const sockaddr_in& to) {
  if (socket_.send_to(p.data(), p.size(), to) != static_cast<long>(p.size())) {
    bump(&UdpRigPeerCounters::send_errors);
    return;
  }
  bump(&UdpRigPeerCounters::sensors_sent);
}

// ---------------------------------------------------------------------------
// Command line.

namespace {

template <class T>
T parse_integer(const std::string& flag, const std::string& text, T lo, T hi) {
  T v{};
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && p == end && (v < lo || v > hi)))
    throw ConfigError(flag, "'" + text + "' is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  if (ec != std::errc() || p != end || text.empty()) throw ConfigError(flag, "'" + text + "' is not an integer");
  return v;
}

double parse_seconds(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || !std::isfinite(v) || v < 0.0)
    throw ConfigError(flag, "'" + text + "' is not a non-negative number of seconds");
  return v;
}

}  // namespace

std::string rig_peer_usage() {
  return "usage: amb_rig_peer [options]\n"
         "Plays the rig controller of the udp backend: answers hello and current frames\n"
         "with sensor frames of a simulated levitated point mass per bearing axis.\n"
         "  --bind ADDR           IPv4 address to listen on (default 127.0.0.1)\n"
         "  --port N              UDP port to listen on, 0 = any free port (default 47000)\n"
         "  --period-ns N         loop period until a hello announces it (default 100000)\n"
         "  --duration-s X        stop after X seconds; 0 = run until SIGINT/SIGTERM (default 0)\n"
         "  --drop N              never send sensor frame N (fault injection)\n"
         "  --swap N              send sensor frame N after frame N+1 (fault injection)\n"
         "  --corrupt-crc N       send sensor frame N with a bad CRC (fault injection)\n"
         "  --silent-from N       send no sensor frame >= N: a dead peer (fault injection)\n"
         "  --quiet               print nothing but errors\n"
         "  --plant NAME          point-mass (default) | paper-rig (the simulated paper rig)\n"
         "  --help                this text\n";
}

RigPeerOptions parse_rig_peer_options(const std::vector<std::string>& args) {
  RigPeerOptions o;
  o.peer.local_port = 47000;
  constexpr std::int64_t kSeqMax = std::int64_t{1} << 62;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw ConfigError(a, "needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--plant") {
      o.plant = value();
      if (o.plant != "point-mass" && o.plant != "paper-rig")
        throw ConfigError(a, "'" + o.plant + "' is not a plant (point-mass, paper-rig)");
    } else if (a == "--bind") {
      o.peer.local_address = value();
      (void)make_ipv4_address(o.peer.local_address, 0, a);  // fail here, with the flag's name
    } else if (a == "--port") {
      o.peer.local_port = parse_integer<std::uint16_t>(a, value(), 0, 65535);
    } else if (a == "--period-ns") {
      o.peer.default_period_ns = parse_integer<std::int64_t>(a, value(), 1, 1'000'000'000);
    } else if (a == "--duration-s") {
      o.duration_s = parse_seconds(a, value());
    } else if (a == "--drop") {
      o.drop_seq = parse_integer<std::int64_t>(a, value(), 0, kSeqMax);
    } else if (a == "--swap") {
      o.swap_seq = parse_integer<std::int64_t>(a, value(), 0, kSeqMax);
    } else if (a == "--corrupt-crc") {
      o.corrupt_seq = parse_integer<std::int64_t>(a, value(), 0, kSeqMax);
    } else if (a == "--silent-from") {
      o.silent_from_seq = parse_integer<std::int64_t>(a, value(), 0, kSeqMax);
    } else {
      throw ConfigError(a, "unknown option (see --help)");
    }
  }
  return o;
}

}  // namespace amb::io
