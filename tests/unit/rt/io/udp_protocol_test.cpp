// The wire format of udp_protocol.hpp: CRC against published check values,
// byte layout against an independently built packet, round trips, and
// rejection of damaged packets.
#include "rt/io/udp_protocol.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string_view>

namespace amb::io::udp {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(UdpCrc32, MatchesPublishedCheckValues) {
  // CRC-32/ISO-HDLC check value from the CRC catalogue (reveng), and the
  // values zlib.crc32 gives for "a" and "".
  EXPECT_EQ(crc32(bytes_of("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32(bytes_of("a")), 0xE8B7BE43u);
  EXPECT_EQ(crc32(bytes_of("")), 0x00000000u);
}

// Built with Python's struct and zlib, independently of this code:
//   hdr = struct.pack('<IHBBQq', 0x55424D41, 1, 3, 0, 0x0102030405060708, -5)
//   pl  = struct.pack('<5d', 1.0, -2.0, 0.5, 0.0, 100.0)
//   pkt = hdr + pl + struct.pack('<I', zlib.crc32(hdr + pl))    # crc 0x18D67A94
constexpr CurrentPacket kGoldenCurrent = {
    0x41, 0x4D, 0x42, 0x55, 0x01, 0x00, 0x03, 0x00, 0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01, 0xFB,
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0xC0, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xE0, 0x3F, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x59, 0x40, 0x94, 0x7A, 0xD6, 0x18};

TEST(UdpProtocol, CurrentFrameBytesMatchTheDocumentedLayout) {
  loop::CurrentFrame f;
  f.current_A = {1.0, -2.0, 0.5, 0.0};
  f.speed_command_rad_s = 100.0;
  CurrentPacket p{};
  encode_current(0x0102030405060708ull, -5, f, p);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i], kGoldenCurrent[i]) << "byte " << i;

  Message m;
  ASSERT_EQ(decode(kGoldenCurrent, m), DecodeStatus::kOk);
  EXPECT_EQ(m.header.type, MessageType::kCurrentFrame);
  EXPECT_EQ(m.header.seq, 0x0102030405060708ull);
  EXPECT_EQ(m.header.tick_time_ns, -5);
  EXPECT_EQ(m.current.current_A, f.current_A);
  EXPECT_EQ(m.current.speed_command_rad_s, 100.0);
}

loop::SensorFrame random_sensor_frame(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  loop::SensorFrame f;
  for (double& v : f.displacement_m) v = u(rng);
  for (double& v : f.monitored_m) v = u(rng);
  for (double& v : f.current_A) v = 1e3 * u(rng);
  f.speed_rad_s = 1e6 * u(rng);
  return f;
}

void expect_bitwise_equal(double a, double b, const char* what, std::size_t i) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(b)) << what << "[" << i << "]";
}

TEST(UdpProtocol, SensorFrameRoundTripIsBitExactIncludingNaNAndSpecials) {
  std::mt19937_64 rng(20240611);
  for (int trial = 0; trial < 200; ++trial) {
    loop::SensorFrame f = random_sensor_frame(rng);
    if (trial == 0) {
      f.monitored_m[2] = std::numeric_limits<double>::quiet_NaN();  // "not measured"
      f.monitored_m[3] = -0.0;
      f.current_A[1] = std::numeric_limits<double>::denorm_min();
      f.speed_rad_s = -std::numeric_limits<double>::infinity();
    }
    const std::uint64_t seq = rng();
    const auto t_ns = static_cast<std::int64_t>(rng() >> 1);
    SensorPacket p{};
    encode_sensor(seq, t_ns, f, p);
    Message m;
    ASSERT_EQ(decode(p, m), DecodeStatus::kOk);
    EXPECT_EQ(m.header.type, MessageType::kSensorFrame);
    EXPECT_EQ(m.header.seq, seq);
    EXPECT_EQ(m.header.tick_time_ns, t_ns);
    for (std::size_t i = 0; i < f.displacement_m.size(); ++i)
      expect_bitwise_equal(m.sensor.displacement_m[i], f.displacement_m[i], "displacement", i);
    for (std::size_t i = 0; i < f.monitored_m.size(); ++i)
      expect_bitwise_equal(m.sensor.monitored_m[i], f.monitored_m[i], "monitored", i);
    for (std::size_t i = 0; i < f.current_A.size(); ++i)
      expect_bitwise_equal(m.sensor.current_A[i], f.current_A[i], "current", i);
    expect_bitwise_equal(m.sensor.speed_rad_s, f.speed_rad_s, "speed", 0);
  }
}

TEST(UdpProtocol, SensorFieldOffsetsAreTheDocumentedOnes) {
  loop::SensorFrame f;
  f.displacement_m = {1, 2, 3, 4};
  f.monitored_m = {5, 6, 7, 8, 9, 10};
  f.current_A = {11, 12, 13, 14};
  f.speed_rad_s = 15;
  SensorPacket p{};
  encode_sensor(7, 700'000, f, p);
  auto f64_at = [&](std::size_t off) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[off + static_cast<std::size_t>(i)]) << (8 * i);
    return std::bit_cast<double>(v);
  };
  EXPECT_EQ(p[6], 2);  // type sensor frame
  EXPECT_EQ(p[8], 7);  // seq low byte
  for (int i = 0; i < 15; ++i) EXPECT_EQ(f64_at(24 + 8 * static_cast<std::size_t>(i)), i + 1.0) << i;
  EXPECT_EQ(f64_at(136), 15.0);  // speed, as in the table
  std::uint32_t crc = 0;
  for (int i = 0; i < 4; ++i) crc |= static_cast<std::uint32_t>(p[144 + static_cast<std::size_t>(i)]) << (8 * i);
  EXPECT_EQ(crc, crc32(std::span<const std::uint8_t>(p.data(), 144)));
}

TEST(UdpProtocol, HelloRoundTrip) {
  HelloPacket p{};
  encode_hello(42, 4'200'000, 100'000, p);
  Message m;
  ASSERT_EQ(decode(p, m), DecodeStatus::kOk);
  EXPECT_EQ(m.header.type, MessageType::kHello);
  EXPECT_EQ(m.header.seq, 42u);
  EXPECT_EQ(m.header.tick_time_ns, 4'200'000);
  EXPECT_EQ(m.period_ns, 100'000);
}

TEST(UdpProtocol, EverySingleBitFlipIsRejected) {
  std::mt19937_64 rng(7);
  SensorPacket good{};
  encode_sensor(123, 12'300'000, random_sensor_frame(rng), good);
  Message m;
  int rejected = 0, total = 0;
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      SensorPacket bad = good;
      bad[byte] ^= static_cast<std::uint8_t>(1u << bit);
      ++total;
      const DecodeStatus s = decode(bad, m);
      if (s != DecodeStatus::kOk) ++rejected;
      // The reserved byte is not covered by any check but the CRC.
      if (byte >= 8 || byte == 7) {
        EXPECT_EQ(s, DecodeStatus::kBadCrc) << byte << ":" << bit;
      }
    }
  }
  EXPECT_EQ(rejected, total);
}

TEST(UdpProtocol, ChecksRunInTheDocumentedOrder) {
  SensorPacket p{};
  encode_sensor(1, 100'000, loop::SensorFrame{}, p);
  Message m;

  EXPECT_EQ(decode(std::span<const std::uint8_t>(p.data(), 27), m), DecodeStatus::kWrongSize);
  EXPECT_EQ(decode(std::span<const std::uint8_t>(p.data(), p.size() - 1), m), DecodeStatus::kWrongSize);
  std::array<std::uint8_t, kSensorPacketSize + 1> longer{};
  std::memcpy(longer.data(), p.data(), p.size());
  EXPECT_EQ(decode(longer, m), DecodeStatus::kWrongSize);

  SensorPacket bad = p;
  bad[0] = 'X';  // wrong magic wins over the (now also wrong) CRC
  EXPECT_EQ(decode(bad, m), DecodeStatus::kBadMagic);
  bad = p;
  bad[4] = 2;
  EXPECT_EQ(decode(bad, m), DecodeStatus::kBadVersion);
  bad = p;
  bad[6] = 0;
  EXPECT_EQ(decode(bad, m), DecodeStatus::kUnknownType);
  bad[6] = 4;
  EXPECT_EQ(decode(bad, m), DecodeStatus::kUnknownType);
  bad = p;
  bad[6] = 3;  // a current frame must be 68 bytes, this is 148
  EXPECT_EQ(decode(bad, m), DecodeStatus::kWrongSize);
  bad = p;
  bad[kSensorPacketSize - 1] ^= 0x80;
  EXPECT_EQ(decode(bad, m), DecodeStatus::kBadCrc);
  EXPECT_EQ(decode(p, m), DecodeStatus::kOk);
}

}  // namespace
}  // namespace amb::io::udp
