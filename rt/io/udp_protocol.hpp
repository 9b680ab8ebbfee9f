// Wire format of the `udp` I/O backend: one datagram per message, fixed size
// per message type, little-endian, CRC-32 protected.
//
// Why it looks like this. The rig controller (a DSP or an FPGA board next to
// the amplifiers) is simple firmware: it should be able to parse a packet with
// a handful of fixed offsets and no allocation, so every message has a fixed
// size and every field a fixed offset; there are no optional fields and no
// varints. Little-endian because every target we know of (x86, ARM Cortex,
// TI C2000/C6000 DSPs) is little-endian, so the common case is a plain copy.
// Doubles travel as IEEE-754 binary64 bit patterns, so NaN ("not measured" on
// a monitored plane) and the exact value of every sample survive the trip: a
// run over UDP reproduces a run against the same plant in-process bit for bit.
// UDP checksums are optional in IPv4 and weak (16-bit one's complement), so
// the packet carries its own CRC-32 (IEEE 802.3, the zlib/PNG one) over
// everything before it.
//
// Packet layout (byte offsets; all integers unsigned unless noted, all
// multi-byte fields little-endian):
//
//   offset size  field            notes
//   ------ ----  ---------------  ----------------------------------------------
//        0    4  magic            0x55424D41, i.e. the bytes 'A' 'M' 'B' 'U'
//        4    2  version          kVersion (1); other versions are rejected
//        6    1  type             1 hello, 2 sensor frame, 3 current frame
//        7    1  reserved         sent as 0, ignored on receipt
//        8    8  seq              tick index k (u64), see "sequence numbers"
//       16    8  tick_time_ns     k * period in ns (i64): the sample time of a
//                                 sensor frame, the time from which a current
//                                 frame applies, the requested sample time of
//                                 a hello
//       24    P  payload          depends on type, below
//     24+P    4  crc32            CRC-32 of bytes [0, 24+P)
//
//   type 1, hello (daemon -> rig), P = 8, total 36 bytes:
//       24    8  period_ns        i64, the loop period; "sample the rig at
//                                 tick_time_ns and answer with sensor frame seq"
//   type 2, sensor frame (rig -> daemon), P = 120, total 148 bytes (15 x f64):
//       24   32  displacement_m[4]   bearing A x, A y, B x, B y (m)
//       56   48  monitored_m[6]      plane 0 x,y, plane 1 x,y, plane 2 x,y (m), NaN = none
//      104   32  current_A[4]        measured coil currents (A), same channel order
//      136    8  speed_rad_s         shaft speed (rad/s)
//   type 3, current frame (daemon -> rig), P = 40, total 68 bytes (5 x f64):
//       24   32  current_A[4]        control current per axis (A), held until the next frame
//       56    8  speed_command_rad_s drive set-point (rad/s)
//
// A datagram is accepted only if its length is exactly the size of its type;
// magic, version and type are checked before the CRC, so a stray packet of
// another protocol is reported as malformed rather than as a bit error.
//
// Sequence numbers and the exchange (lockstep, daemon-driven):
//   - seq is the loop's tick index k, tick_time_ns = k * period_ns.
//   - tick k: the daemon wants sensor frame k; it then sends current frame k.
//   - The rig answers current frame k by applying the currents from t_k on,
//     sampling at t_{k+1} = t_k + period and sending sensor frame k+1.
//   - When the daemon has not sent current frame k-1 (first tick, the loop
//     skipped ticks after an overrun, a failed send) it first sends hello
//     (seq k, t_k, period) and the rig answers with sensor frame k. Frames
//     the rig produced for skipped ticks arrive too and are discarded.
// The exchange carries no retransmission: a sample that is late is useless
// to a 10 kHz controller. What the daemon does about anomalies is the
// backend's policy (udp_backend.hpp).
//
// All functions here are noexcept, allocation-free and free of UB: bytes are
// assembled with shifts and std::bit_cast, never by aliasing a struct.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "rt/loop/io_backend.hpp"

namespace amb::io::udp {

inline constexpr std::uint32_t kMagic = 0x55424D41u;  // "AMBU" on the wire
inline constexpr std::uint16_t kVersion = 1;

enum class MessageType : std::uint8_t { kHello = 1, kSensorFrame = 2, kCurrentFrame = 3 };

inline constexpr std::size_t kHeaderSize = 24;
inline constexpr std::size_t kCrcSize = 4;
inline constexpr std::size_t kHelloPayloadSize = 8;
inline constexpr std::size_t kSensorPayloadSize = 8 * (loop::kAxes + loop::kMonitoredChannels + loop::kAxes + 1);
inline constexpr std::size_t kCurrentPayloadSize = 8 * (loop::kAxes + 1);
inline constexpr std::size_t kHelloPacketSize = kHeaderSize + kHelloPayloadSize + kCrcSize;      // 36
inline constexpr std::size_t kSensorPacketSize = kHeaderSize + kSensorPayloadSize + kCrcSize;    // 148
inline constexpr std::size_t kCurrentPacketSize = kHeaderSize + kCurrentPayloadSize + kCrcSize;  // 68
inline constexpr std::size_t kMaxPacketSize = kSensorPacketSize;
static_assert(kSensorPacketSize == 148 && kCurrentPacketSize == 68 && kHelloPacketSize == 36,
              "the table in the header comment is the contract with the rig firmware");

using HelloPacket = std::array<std::uint8_t, kHelloPacketSize>;
using SensorPacket = std::array<std::uint8_t, kSensorPacketSize>;
using CurrentPacket = std::array<std::uint8_t, kCurrentPacketSize>;

/// Packet size of a message type, 0 for an unknown type.
[[nodiscard]] constexpr std::size_t packet_size(MessageType t) noexcept {
  switch (t) {
    case MessageType::kHello: return kHelloPacketSize;
    case MessageType::kSensorFrame: return kSensorPacketSize;
    case MessageType::kCurrentFrame: return kCurrentPacketSize;
  }
  return 0;
}

/// CRC-32/ISO-HDLC (IEEE 802.3, zlib): reflected polynomial 0xEDB88320,
/// initial value and final XOR 0xFFFFFFFF. Check value: crc32("123456789") =
/// 0xCBF43926. Table-driven, one table lookup per byte.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

struct Header {
  MessageType type = MessageType::kHello;
  std::uint64_t seq = 0;
  std::int64_t tick_time_ns = 0;
};

/// A decoded packet. Only the member selected by header.type is meaningful.
struct Message {
  Header header;
  std::int64_t period_ns = 0;  ///< hello
  loop::SensorFrame sensor;    ///< sensor frame
  loop::CurrentFrame current;  ///< current frame
};

enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kWrongSize,    ///< shorter than a header + CRC, or not the size of its type
  kBadMagic,
  kBadVersion,
  kUnknownType,
  kBadCrc,
};
[[nodiscard]] const char* to_string(DecodeStatus s) noexcept;

void encode_hello(std::uint64_t seq, std::int64_t tick_time_ns, std::int64_t period_ns, HelloPacket& out) noexcept;
void encode_sensor(std::uint64_t seq, std::int64_t tick_time_ns, const loop::SensorFrame& frame,
                   SensorPacket& out) noexcept;
void encode_current(std::uint64_t seq, std::int64_t tick_time_ns, const loop::CurrentFrame& frame,
                    CurrentPacket& out) noexcept;

/// Validates (size, magic, version, type, CRC, in that order) and decodes one
/// datagram. On anything but kOk, `out` is unspecified.
[[nodiscard]] DecodeStatus decode(std::span<const std::uint8_t> packet, Message& out) noexcept;

/// decode() of a datagram received into `buffer`, whose full length was
/// `length` (UdpSocket::receive reports it even when the datagram did not
/// fit): kWrongSize when it was truncated, else decode() of its bytes.
[[nodiscard]] DecodeStatus decode_received(std::span<const std::uint8_t> buffer, std::size_t length,
                                           Message& out) noexcept;

}  // namespace amb::io::udp
