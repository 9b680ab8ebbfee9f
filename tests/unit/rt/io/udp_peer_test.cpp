// UdpRigPeer on its own (driven by serve_once from the test thread) and the
// amb_rig_peer command line.
#include "rt/io/udp_peer.hpp"

#include <gtest/gtest.h>

#include "rt/core/error.hpp"
#include "rt/loop/clock.hpp"
#include "rt/io/point_mass_rig.hpp"

namespace amb::io {
namespace {

struct Client {
  UdpSocket socket{make_ipv4_address("127.0.0.1", 0, "")};
  sockaddr_in peer{};
  explicit Client(std::uint16_t port) : peer(make_ipv4_address("127.0.0.1", port, "")) {}
  template <std::size_t N>
  void send(const std::array<std::uint8_t, N>& p) {
    ASSERT_EQ(socket.send_to(p.data(), N, peer), static_cast<long>(N));
  }
  bool receive(udp::Message& m, std::int64_t timeout_ns = 1'000'000'000) {
    std::uint8_t buf[256];
    if (!socket.wait_readable(loop::monotonic_now_ns() + timeout_ns)) return false;
    const long n = socket.receive(buf, sizeof buf);
    return n > 0 &&
           udp::decode(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)), m) == udp::DecodeStatus::kOk;
  }
};

TEST(UdpRigPeer, AnswersHelloAndCurrentFramesFromThePlant) {
  PointMassRig plant;
  plant.set_position(0, 1e-5);
  UdpRigPeer peer(UdpRigPeerConfig{}, plant);
  Client client(peer.local_port());

  udp::HelloPacket h{};
  udp::encode_hello(10, 1'000'000, 50'000, h);  // tick 10 at 1 ms, period 50 us
  client.send(h);
  ASSERT_TRUE(peer.serve_once(1'000'000'000));
  udp::Message m;
  ASSERT_TRUE(client.receive(m));
  EXPECT_EQ(m.header.type, udp::MessageType::kSensorFrame);
  EXPECT_EQ(m.header.seq, 10u);
  EXPECT_EQ(m.header.tick_time_ns, 1'000'000);
  EXPECT_EQ(plant.last_read_t_s(), 1e-3);
  EXPECT_EQ(m.sensor.displacement_m[0], plant.x(0));

  loop::CurrentFrame u;
  u.current_A = {0.1, 0.2, 0.3, 0.4};
  u.speed_command_rad_s = 5.0;
  udp::CurrentPacket c{};
  udp::encode_current(10, 1'000'000, u, c);
  client.send(c);
  ASSERT_TRUE(peer.serve_once(1'000'000'000));
  ASSERT_TRUE(client.receive(m));
  EXPECT_EQ(m.header.seq, 11u);
  EXPECT_EQ(m.header.tick_time_ns, 1'050'000);  // the hello's period, not the default
  EXPECT_EQ(plant.current(3), 0.4);
  EXPECT_EQ(plant.speed_command(), 5.0);
  EXPECT_EQ(m.sensor.speed_rad_s, 5.0);
  EXPECT_EQ(m.sensor.current_A[3], 0.4);

  // Garbage is counted and not answered.
  udp::HelloPacket bad = h;
  bad[20] ^= 1;
  client.send(bad);
  ASSERT_TRUE(peer.serve_once(1'000'000'000));
  EXPECT_FALSE(client.receive(m, 20'000'000));
  EXPECT_EQ(peer.counters().bad_packets, 1u);
  EXPECT_EQ(peer.counters().sensors_sent, 2u);
  EXPECT_FALSE(peer.serve_once(1'000'000));  // nothing more to serve
}

TEST(UdpRigPeer, SilentPeerStillStepsThePlantButSendsNothing) {
  PointMassRig plant;
  UdpRigPeer peer(UdpRigPeerConfig{}, plant);
  Client client(peer.local_port());
  peer.set_silent(true);
  udp::HelloPacket h{};
  udp::encode_hello(3, 300'000, 100'000, h);
  client.send(h);
  ASSERT_TRUE(peer.serve_once(1'000'000'000));
  udp::Message m;
  EXPECT_FALSE(client.receive(m, 20'000'000));
  EXPECT_EQ(peer.counters().dropped, 1u);
  EXPECT_EQ(plant.reads(), 1);
}

std::string error_of(const std::vector<std::string>& args) {
  try {
    (void)parse_rig_peer_options(args);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RigPeerOptions, ParsesEveryFlag) {
  const RigPeerOptions o = parse_rig_peer_options({"--bind", "127.0.0.2", "--port", "0", "--period-ns", "50000",
                                                   "--duration-s", "1.5", "--drop", "7", "--swap", "8",
                                                   "--corrupt-crc", "9", "--silent-from", "10", "--quiet"});
  EXPECT_EQ(o.peer.local_address, "127.0.0.2");
  EXPECT_EQ(o.peer.local_port, 0);
  EXPECT_EQ(o.peer.default_period_ns, 50'000);
  EXPECT_EQ(o.duration_s, 1.5);
  EXPECT_EQ(o.drop_seq, 7);
  EXPECT_EQ(o.swap_seq, 8);
  EXPECT_EQ(o.corrupt_seq, 9);
  EXPECT_EQ(o.silent_from_seq, 10);
  EXPECT_TRUE(o.quiet);
  EXPECT_FALSE(o.help);
  const RigPeerOptions d = parse_rig_peer_options({});
  EXPECT_EQ(d.peer.local_address, "127.0.0.1");
  EXPECT_EQ(d.peer.local_port, 47000);
  EXPECT_EQ(d.drop_seq, UdpRigPeer::kNone);
  EXPECT_TRUE(parse_rig_peer_options({"--help"}).help);
}

TEST(RigPeerOptions, BadFlagsGiveClearErrors) {
  EXPECT_EQ(error_of({"--prot", "1"}), "--prot: unknown option (see --help)");
  EXPECT_EQ(error_of({"--port"}), "--port: needs a value");
  EXPECT_EQ(error_of({"--port", "70000"}), "--port: '70000' is out of range [0, 65535]");
  EXPECT_EQ(error_of({"--port", "12ab"}), "--port: '12ab' is not an integer");
  EXPECT_EQ(error_of({"--port", "-1"}), "--port: '-1' is not an integer");
  EXPECT_EQ(error_of({"--period-ns", "0"}), "--period-ns: '0' is out of range [1, 1000000000]");
  EXPECT_EQ(error_of({"--drop", "-3"}), "--drop: '-3' is out of range [0, 4611686018427387904]");
  EXPECT_EQ(error_of({"--duration-s", "soon"}), "--duration-s: 'soon' is not a non-negative number of seconds");
  EXPECT_EQ(error_of({"--duration-s", "-1"}), "--duration-s: '-1' is not a non-negative number of seconds");
  EXPECT_EQ(error_of({"--bind", "example.org"}),
            "--bind: 'example.org' is not an IPv4 address (dotted quad, e.g. 127.0.0.1)");
}

}  // namespace
}  // namespace amb::io
