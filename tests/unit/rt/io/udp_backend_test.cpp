// UdpBackend against a hand-driven peer socket in the test thread: the test
// queues exactly the datagrams a case needs in the backend's receive buffer
// before calling read_sensors(), so every case is deterministic and needs no
// second thread. Loopback only.
#include "rt/io/udp_backend.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rt/core/error.hpp"
#include "rt/loop/clock.hpp"

namespace amb::io {
namespace {

using loop::StepStatus;
constexpr std::int64_t kPeriodNs = 100'000;
constexpr std::int64_t kShortTimeoutNs = 2'000'000;  // for reads expected to time out

struct RawPeer {
  UdpSocket socket{make_ipv4_address("127.0.0.1", 0, "")};
  sockaddr_in backend{};

  explicit RawPeer(std::uint16_t backend_port) { backend = make_ipv4_address("127.0.0.1", backend_port, ""); }

  void send_raw(const std::uint8_t* p, std::size_t n) {
    ASSERT_EQ(socket.send_to(p, n, backend), static_cast<long>(n));
  }
  void send_sensor(std::uint64_t seq, std::int64_t t_ns, const loop::SensorFrame& f) {
    udp::SensorPacket p{};
    udp::encode_sensor(seq, t_ns, f, p);
    send_raw(p.data(), p.size());
  }
  /// Next datagram from the backend, decoded; false if none within 1 s.
  bool receive(udp::Message& m, std::int64_t timeout_ns = 1'000'000'000) {
    std::uint8_t buf[256];
    if (!socket.wait_readable(loop::monotonic_now_ns() + timeout_ns)) return false;
    const long n = socket.receive(buf, sizeof buf);
    if (n <= 0) return false;
    return udp::decode(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), m) == udp::DecodeStatus::kOk;
  }
  bool nothing_pending() {
    udp::Message m;
    return !receive(m, 5'000'000);
  }
};

loop::SensorFrame frame_for(std::uint64_t k) {
  loop::SensorFrame f;
  for (std::size_t i = 0; i < f.displacement_m.size(); ++i) f.displacement_m[i] = 1e-6 * static_cast<double>(k + i);
  f.monitored_m.fill(std::nan(""));
  f.current_A = {0.1, 0.2, 0.3, 0.4};
  f.speed_rad_s = static_cast<double>(k);
  return f;
}

struct Fixture {
  RawPeer* peer = nullptr;
  std::unique_ptr<RawPeer> peer_storage;
  std::unique_ptr<UdpBackend> backend;

  explicit Fixture(std::int64_t timeout_ns = 1'000'000'000) {
    // The backend needs the peer's port and the peer the backend's: make the
    // peer socket first, then the backend, then point the peer at it.
    UdpBackendConfig c;
    peer_storage = std::make_unique<RawPeer>(1);  // backend address set once the backend exists
    c.peer_port = peer_storage->socket.local_port();
    c.period_ns = kPeriodNs;
    c.receive_timeout_ns = timeout_ns;
    backend = std::make_unique<UdpBackend>(c);
    peer_storage->backend = make_ipv4_address("127.0.0.1", backend->local_port(), "");
    peer = peer_storage.get();
  }

  /// A clean exchange of tick k: frame queued, read, write.
  void exchange(std::uint64_t k) {
    const auto t_ns = static_cast<std::int64_t>(k) * kPeriodNs;
    peer->send_sensor(k, t_ns, frame_for(k));
    loop::SensorFrame out;
    ASSERT_EQ(backend->read_sensors(static_cast<double>(t_ns) / 1e9, out), StepStatus::kOk) << k;
    ASSERT_EQ(out.speed_rad_s, static_cast<double>(k));
    ASSERT_EQ(backend->write_currents(static_cast<double>(t_ns) / 1e9, loop::CurrentFrame{}), StepStatus::kOk);
  }
};

TEST(UdpBackend, FirstReadSendsHelloThenLockstepNeedsNone) {
  Fixture fx;
  fx.peer->send_sensor(0, 0, frame_for(0));
  loop::SensorFrame out;
  ASSERT_EQ(fx.backend->read_sensors(0.0, out), StepStatus::kOk);
  EXPECT_EQ(out.displacement_m, frame_for(0).displacement_m);
  EXPECT_TRUE(std::isnan(out.monitored_m[0]));

  udp::Message m;
  ASSERT_TRUE(fx.peer->receive(m));
  EXPECT_EQ(m.header.type, udp::MessageType::kHello);
  EXPECT_EQ(m.header.seq, 0u);
  EXPECT_EQ(m.header.tick_time_ns, 0);
  EXPECT_EQ(m.period_ns, kPeriodNs);

  loop::CurrentFrame u;
  u.current_A = {0.5, -0.25, 1.0, -1.0};
  u.speed_command_rad_s = 42.0;
  ASSERT_EQ(fx.backend->write_currents(0.0, u), StepStatus::kOk);
  ASSERT_TRUE(fx.peer->receive(m));
  EXPECT_EQ(m.header.type, udp::MessageType::kCurrentFrame);
  EXPECT_EQ(m.header.seq, 0u);  // the same sequence number as the sensor frame of the tick
  EXPECT_EQ(m.current.current_A, u.current_A);
  EXPECT_EQ(m.current.speed_command_rad_s, 42.0);

  // Tick 1 follows the current frame of tick 0: no hello.
  fx.peer->send_sensor(1, kPeriodNs, frame_for(1));
  ASSERT_EQ(fx.backend->read_sensors(1e-4, out), StepStatus::kOk);
  EXPECT_EQ(out.speed_rad_s, 1.0);
  ASSERT_EQ(fx.backend->write_currents(1e-4, u), StepStatus::kOk);
  ASSERT_TRUE(fx.peer->receive(m));
  EXPECT_EQ(m.header.type, udp::MessageType::kCurrentFrame);
  EXPECT_EQ(m.header.seq, 1u);
  EXPECT_EQ(m.header.tick_time_ns, kPeriodNs);
  EXPECT_TRUE(fx.peer->nothing_pending());

  const UdpCounters c = fx.backend->counters();
  EXPECT_EQ(c.packets_ok, 2u);
  EXPECT_EQ(c.hellos_sent, 1u);
  EXPECT_EQ(c.currents_sent, 2u);
  EXPECT_EQ(c.read_errors, 0u);
}

TEST(UdpBackend, TimeoutIsAnErrorAndTheMissingFrameCountsLostOnceANewerOneArrives) {
  Fixture fx(kShortTimeoutNs);
  fx.exchange(0);
  loop::SensorFrame out = frame_for(99);
  EXPECT_EQ(fx.backend->read_sensors(1e-4, out), StepStatus::kIoError);
  EXPECT_EQ(out.speed_rad_s, 99.0);  // untouched
  EXPECT_EQ(fx.backend->counters().timeouts, 1u);
  EXPECT_EQ(fx.backend->counters().lost, 0u);  // not known to be lost yet
  ASSERT_EQ(fx.backend->write_currents(1e-4, loop::CurrentFrame{}), StepStatus::kOk);

  fx.exchange(2);
  const UdpCounters c = fx.backend->counters();
  EXPECT_EQ(c.lost, 1u);
  EXPECT_EQ(c.timeouts, 1u);
  EXPECT_EQ(c.packets_ok, 2u);
  EXPECT_EQ(c.read_errors, 1u);
}

TEST(UdpBackend, MalformedAndCorruptPacketsAreCountedAndFailTheRead) {
  Fixture fx;
  fx.exchange(0);
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  fx.peer->send_raw(junk, sizeof junk);                         // too short
  udp::SensorPacket p{};
  udp::encode_sensor(1, kPeriodNs, frame_for(1), p);
  udp::SensorPacket bad = p;
  bad[0] ^= 0xFF;                                               // magic
  fx.peer->send_raw(bad.data(), bad.size());
  bad = p;
  bad[4] = 9;                                                   // version
  fx.peer->send_raw(bad.data(), bad.size());
  udp::CurrentPacket cp{};
  udp::encode_current(1, kPeriodNs, loop::CurrentFrame{}, cp);  // valid, but the rig never sends currents
  fx.peer->send_raw(cp.data(), cp.size());
  std::vector<std::uint8_t> big(400, 0x41);                     // longer than any message (truncated)
  fx.peer->send_raw(big.data(), big.size());
  bad = p;
  bad[60] ^= 0x10;                                              // payload bit flip: CRC
  fx.peer->send_raw(bad.data(), bad.size());
  fx.peer->send_raw(p.data(), p.size());                        // and finally the real frame

  loop::SensorFrame out;
  EXPECT_EQ(fx.backend->read_sensors(1e-4, out), StepStatus::kIoError);
  EXPECT_EQ(out.speed_rad_s, 1.0);  // the good frame still arrived and is delivered
  const UdpCounters c = fx.backend->counters();
  EXPECT_EQ(c.malformed, 5u);
  EXPECT_EQ(c.bad_crc, 1u);
  EXPECT_EQ(c.packets_ok, 2u);
  EXPECT_EQ(c.timeouts, 0u);
  EXPECT_EQ(c.read_errors, 1u);
}

TEST(UdpBackend, OldFrameIsReorderedAndFailsTheRead) {
  Fixture fx;
  fx.exchange(0);
  fx.exchange(1);
  fx.peer->send_sensor(0, 0, frame_for(0));  // a duplicate / very late frame
  fx.peer->send_sensor(2, 2 * kPeriodNs, frame_for(2));
  loop::SensorFrame out;
  EXPECT_EQ(fx.backend->read_sensors(2e-4, out), StepStatus::kIoError);
  EXPECT_EQ(out.speed_rad_s, 2.0);
  EXPECT_EQ(fx.backend->counters().reordered, 1u);
  EXPECT_EQ(fx.backend->counters().packets_ok, 3u);
}

TEST(UdpBackend, FrameFromTheFutureOrWithTheWrongTickTimeIsOutOfStep) {
  Fixture fx(kShortTimeoutNs);
  fx.exchange(0);
  fx.peer->send_sensor(5, 5 * kPeriodNs, frame_for(5));  // seq ahead of the tick
  fx.peer->send_sensor(1, 7 * kPeriodNs, frame_for(1));  // right seq, wrong time: periods disagree
  loop::SensorFrame out;
  EXPECT_EQ(fx.backend->read_sensors(1e-4, out), StepStatus::kIoError);
  const UdpCounters c = fx.backend->counters();
  EXPECT_EQ(c.out_of_step, 2u);
  EXPECT_EQ(c.timeouts, 1u);  // neither was accepted as frame 1
  EXPECT_EQ(c.packets_ok, 1u);
}

TEST(UdpBackend, SkippedTicksResynchroniseWithHelloAndDiscardTheSupersededFrame) {
  Fixture fx;
  fx.exchange(0);
  udp::Message m;
  ASSERT_TRUE(fx.peer->receive(m));  // hello 0
  ASSERT_TRUE(fx.peer->receive(m));  // current 0
  // The loop overran and skips ticks 1 and 2. The rig's answer to current
  // frame 0 (frame 1) is in flight, then the answer to the hello for 3.
  fx.peer->send_sensor(1, kPeriodNs, frame_for(1));
  fx.peer->send_sensor(3, 3 * kPeriodNs, frame_for(3));
  loop::SensorFrame out;
  ASSERT_EQ(fx.backend->read_sensors(3e-4, out), StepStatus::kOk);
  EXPECT_EQ(out.speed_rad_s, 3.0);
  ASSERT_TRUE(fx.peer->receive(m));
  EXPECT_EQ(m.header.type, udp::MessageType::kHello);
  EXPECT_EQ(m.header.seq, 3u);
  EXPECT_EQ(m.header.tick_time_ns, 3 * kPeriodNs);
  const UdpCounters c = fx.backend->counters();
  EXPECT_EQ(c.stale, 1u);
  EXPECT_EQ(c.hellos_sent, 2u);
  EXPECT_EQ(c.reordered, 0u);
  EXPECT_EQ(c.read_errors, 0u);
}

TEST(UdpBackend, UnusableTickTimesAreErrorsNotCrashes) {
  Fixture fx(kShortTimeoutNs);
  loop::SensorFrame out;
  EXPECT_EQ(fx.backend->read_sensors(std::nan(""), out), StepStatus::kIoError);
  EXPECT_EQ(fx.backend->read_sensors(-1e-4, out), StepStatus::kIoError);
  EXPECT_EQ(fx.backend->read_sensors(INFINITY, out), StepStatus::kIoError);
  EXPECT_EQ(fx.backend->write_currents(std::nan(""), loop::CurrentFrame{}), StepStatus::kIoError);
  EXPECT_EQ(fx.backend->counters().read_errors, 3u);
  EXPECT_EQ(fx.backend->counters().send_errors, 1u);
}

TEST(UdpBackend, NobodyListeningIsAnErrorNotACrash) {
  std::uint16_t closed_port = 0;
  {
    UdpSocket s(make_ipv4_address("127.0.0.1", 0, ""));
    closed_port = s.local_port();
  }  // closed: datagrams to it draw ICMP port unreachable
  UdpBackendConfig c;
  c.peer_port = closed_port;
  c.receive_timeout_ns = kShortTimeoutNs;
  UdpBackend b(c);
  loop::SensorFrame out;
  for (int k = 0; k < 5; ++k) {
    const double t = 1e-4 * k;
    EXPECT_EQ(b.read_sensors(t, out), StepStatus::kIoError) << k;
    (void)b.write_currents(t, loop::CurrentFrame{});
  }
  const UdpCounters n = b.counters();
  EXPECT_EQ(n.packets_ok, 0u);
  EXPECT_EQ(n.read_errors, 5u);
  EXPECT_GE(n.receive_errors + n.send_errors, 1u);  // ECONNREFUSED surfaced somewhere
}

TEST(UdpBackend, ConfigurationErrorsNameTheField) {
  UdpBackendConfig c;
  auto field_of = [](const UdpBackendConfig& cfg) -> std::string {
    try {
      UdpBackend b(cfg);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "(no error)";
  };
  EXPECT_EQ(field_of(c), "/peer_port");
  c.peer_port = 9;
  c.local_address = "localhost";
  EXPECT_EQ(field_of(c), "/local_address");
  c.local_address = "127.0.0.1";
  c.peer_address = "300.1.2.3";
  EXPECT_EQ(field_of(c), "/peer_address");
  c.peer_address = "127.0.0.1";
  c.period_ns = 0;
  EXPECT_EQ(field_of(c), "/period_ns");
  c.period_ns = kPeriodNs;
  c.receive_timeout_ns = 0;
  EXPECT_EQ(field_of(c), "/receive_timeout_ns");
}

}  // namespace
}  // namespace amb::io
