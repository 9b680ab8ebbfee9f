// Encoding and decoding of the packets in udp_protocol.hpp.
//
// Byte order is produced with shifts, so the code is correct on any host; on
// little-endian hosts the compiler turns the shift loops into plain stores.
#include "rt/io/udp_protocol.hpp"

#include <bit>

namespace amb::io::udp {
namespace {

constexpr std::array<std::uint32_t, 256> make_crc_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

// Little-endian field writer/reader over a fixed buffer; offsets are
// compile-time constants of the layout, so there are no bounds to check at
// run time beyond the static sizes (asserted by the callers' array types).
void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f64(std::uint8_t* p, double v) noexcept { put_u64(p, std::bit_cast<std::uint64_t>(v)); }

std::uint16_t get_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (static_cast<unsigned>(p[1]) << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
double get_f64(const std::uint8_t* p) noexcept { return std::bit_cast<double>(get_u64(p)); }

void put_header(std::uint8_t* p, MessageType type, std::uint64_t seq, std::int64_t tick_time_ns) noexcept {
  put_u32(p + 0, kMagic);
  put_u16(p + 4, kVersion);
  p[6] = static_cast<std::uint8_t>(type);
  p[7] = 0;
  put_u64(p + 8, seq);
  put_u64(p + 16, static_cast<std::uint64_t>(tick_time_ns));  // two's complement, well defined since C++20
}

template <std::size_t N>
void seal(std::array<std::uint8_t, N>& packet) noexcept {
  const std::uint32_t c = crc32(std::span<const std::uint8_t>(packet.data(), N - kCrcSize));
  put_u32(packet.data() + N - kCrcSize, c);
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const std::uint8_t b : bytes) c = kCrcTable[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kWrongSize: return "wrong_size";
    case DecodeStatus::kBadMagic: return "bad_magic";
    case DecodeStatus::kBadVersion: return "bad_version";
    case DecodeStatus::kUnknownType: return "unknown_type";
    case DecodeStatus::kBadCrc: return "bad_crc";
  }
  return "unknown";
}

void encode_hello(std::uint64_t seq, std::int64_t tick_time_ns, std::int64_t period_ns, HelloPacket& out) noexcept {
  put_header(out.data(), MessageType::kHello, seq, tick_time_ns);
  put_u64(out.data() + kHeaderSize, static_cast<std::uint64_t>(period_ns));
  seal(out);
}

void encode_sensor(std::uint64_t seq, std::int64_t tick_time_ns, const loop::SensorFrame& frame,
                   SensorPacket& out) noexcept {
  std::uint8_t* p = out.data();
  put_header(p, MessageType::kSensorFrame, seq, tick_time_ns);
  p += kHeaderSize;
  for (const double v : frame.displacement_m) put_f64(p, v), p += 8;
  for (const double v : frame.monitored_m) put_f64(p, v), p += 8;
  for (const double v : frame.current_A) put_f64(p, v), p += 8;
  put_f64(p, frame.speed_rad_s);
  seal(out);
}

void encode_current(std::uint64_t seq, std::int64_t tick_time_ns, const loop::CurrentFrame& frame,
                    CurrentPacket& out) noexcept {
  std::uint8_t* p = out.data();
  put_header(p, MessageType::kCurrentFrame, seq, tick_time_ns);
  p += kHeaderSize;
  for (const double v : frame.current_A) put_f64(p, v), p += 8;
  put_f64(p, frame.speed_command_rad_s);
  seal(out);
}

DecodeStatus decode(std::span<const std::uint8_t> packet, Message& out) noexcept {
  const std::size_t n = packet.size();
  if (n < kHeaderSize + kCrcSize) return DecodeStatus::kWrongSize;
  const std::uint8_t* p = packet.data();
  if (get_u32(p) != kMagic) return DecodeStatus::kBadMagic;
  if (get_u16(p + 4) != kVersion) return DecodeStatus::kBadVersion;
  const std::uint8_t raw_type = p[6];
  if (raw_type < 1 || raw_type > 3) return DecodeStatus::kUnknownType;
  const auto type = static_cast<MessageType>(raw_type);
  if (n != packet_size(type)) return DecodeStatus::kWrongSize;
  if (crc32(packet.first(n - kCrcSize)) != get_u32(p + n - kCrcSize)) return DecodeStatus::kBadCrc;

  out.header.type = type;
  out.header.seq = get_u64(p + 8);
  out.header.tick_time_ns = static_cast<std::int64_t>(get_u64(p + 16));
  const std::uint8_t* q = p + kHeaderSize;
  switch (type) {
    case MessageType::kHello: out.period_ns = static_cast<std::int64_t>(get_u64(q)); break;
    case MessageType::kSensorFrame:
      for (double& v : out.sensor.displacement_m) v = get_f64(q), q += 8;
      for (double& v : out.sensor.monitored_m) v = get_f64(q), q += 8;
      for (double& v : out.sensor.current_A) v = get_f64(q), q += 8;
      out.sensor.speed_rad_s = get_f64(q);
      break;
    case MessageType::kCurrentFrame:
      for (double& v : out.current.current_A) v = get_f64(q), q += 8;
      out.current.speed_command_rad_s = get_f64(q);
      break;
  }
  return DecodeStatus::kOk;
}

DecodeStatus decode_received(std::span<const std::uint8_t> buffer, std::size_t length, Message& out) noexcept {
  if (length > buffer.size()) return DecodeStatus::kWrongSize;
  return decode(buffer.first(length), out);
}

}  // namespace amb::io::udp
