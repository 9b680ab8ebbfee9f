#include <gtest/gtest.h>

#include <cmath>

#include "daemon/api/csv.hpp"
#include "daemon/stream/hub.hpp"
#include "daemon/stream/ws_protocol.hpp"

namespace amb::daemon {
namespace {

using nlohmann::json;

TelemetrySample sample(double t, double x) {
  TelemetrySample s;
  s.t_s = t;
  s.monitored_m[0] = x;
  s.frames = 1;
  return s;
}

TEST(Decimator, KeepsTheValueOfLargestMagnitudePerBucket) {
  Decimator d;
  d.set_rate(10.0);  // 100 ms buckets
  TelemetrySample out;
  int closed = 0;
  double got = 0;
  for (int k = 0; k <= 1000; ++k) {  // 1 s at 1 kHz, one negative spike at 0.25 s
    const double t = k * 1e-3;
    const double x = k == 250 ? -7.0 : std::sin(t);
    if (d.add(sample(t, x), out)) {
      ++closed;
      if (out.t_s > 0.2 && out.t_s <= 0.3 + 1e-9) got = out.monitored_m[0];
    }
  }
  EXPECT_EQ(closed, 10);
  EXPECT_DOUBLE_EQ(got, -7.0);  // the spike survives decimation with its sign
}

TEST(Decimator, KeepsWholeSamplesPerPlaneSoACircleStaysACircle) {
  Decimator d;
  d.set_rate(60.0);  // 16.7 ms buckets: most of a revolution at 50 Hz
  TelemetrySample out;
  int closed = 0;
  const double r = 20e-6;
  for (int k = 0; k <= 10000; ++k) {  // 1 s at 10 kHz of a 50 Hz circular orbit of radius 20 um at every plane
    TelemetrySample s;
    s.t_s = k * 1e-4;
    const double w = 2 * 3.141592653589793 * 50 * s.t_s;
    for (std::size_t p = 0; p < 3; ++p) {
      s.monitored_m[2 * p] = r * std::cos(w + p);
      s.monitored_m[2 * p + 1] = r * std::sin(w + p);
    }
    s.frames = 1;
    if (!d.add(s, out)) continue;
    ++closed;
    for (std::size_t p = 0; p < 3; ++p)  // on the circle, not at a corner of its square (radius r sqrt 2)
      EXPECT_NEAR(std::hypot(out.monitored_m[2 * p], out.monitored_m[2 * p + 1]), r, 1e-12) << "plane " << p;
  }
  EXPECT_GE(closed, 59);
}

class CountingSink final : public StreamSink {
 public:
  void on_telemetry(const TelemetrySample& s) override {
    ++telemetry;
    max_abs = std::max(max_abs, std::abs(s.monitored_m[0]));
  }
  void on_event(const std::shared_ptr<const json>&) override { ++evs; }
  int telemetry = 0, evs = 0;
  double max_abs = 0;
};

TEST(StreamHub, DecimatesLoopFramesToEachSubscribersRateAndForgetsDeadOnes) {
  StreamHub hub;
  auto fast = std::make_shared<CountingSink>(), slow = std::make_shared<CountingSink>();
  fast->telemetry_hz = 100.0;
  slow->telemetry_hz = 10.0;
  slow->events = true;
  hub.add(fast);
  hub.add(slow);
  std::vector<loop::TelemetryFrame> frames(10000);  // 1 s at 10 kHz
  for (std::size_t k = 0; k < frames.size(); ++k) {
    frames[k].t_s = static_cast<double>(k) * 1e-4;
    frames[k].monitored_m[0] = k == 5123 ? 3e-5 : 1e-6;
  }
  hub.publish_frames(frames.data(), frames.size());
  EXPECT_NEAR(fast->telemetry, 100, 2);
  EXPECT_NEAR(slow->telemetry, 10, 1);
  EXPECT_DOUBLE_EQ(slow->max_abs, 3e-5);
  hub.publish_event({{"type", "run_state"}});
  EXPECT_EQ(slow->evs, 1);
  EXPECT_EQ(fast->evs, 0);  // did not ask for events
  EXPECT_EQ(hub.subscriber_count(), 2u);
  fast.reset();
  EXPECT_EQ(hub.subscriber_count(), 1u);
}

TEST(WsProtocol, ParsesTheThreeClientMessagesAndRejectsTheRest) {
  auto m = parse_client_message(R"({"type":"subscribe","telemetry_hz":30,"events":true})");
  EXPECT_EQ(m.type, ClientMessage::Type::kSubscribe);
  EXPECT_DOUBLE_EQ(m.telemetry_hz, 30.0);
  EXPECT_EQ(parse_client_message(R"({"type":"unsubscribe"})").type, ClientMessage::Type::kUnsubscribe);
  EXPECT_EQ(parse_client_message(R"({"type":"ping"})").type, ClientMessage::Type::kPing);
  for (const char* bad : {"", "{", "[]", "null", "1e999", R"({"type":"subscribe","telemetry_hz":1e999})", R"({"type":"subscribe","telemetry_hz":5000})",
                          R"({"type":"subscribe","colour":1})", R"({"type":"dance"})", R"({"telemetry_hz":3})"}) {
    const auto b = parse_client_message(bad);
    EXPECT_EQ(b.type, ClientMessage::Type::kInvalid) << bad;
    EXPECT_FALSE(b.detail.empty()) << bad;
  }
}

TEST(WriteQueue, DropsTelemetryWhenFullButNeverEvents) {
  WriteQueue q(2, 5);
  EXPECT_TRUE(q.push_telemetry("t1"));
  EXPECT_TRUE(q.push_telemetry("t2"));
  EXPECT_FALSE(q.push_telemetry("t3"));
  for (int i = 0; i < 5; ++i) q.push_event("e");
  EXPECT_EQ(q.size(), 7u);
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_FALSE(q.overflowed());
  q.push_event("e6");
  EXPECT_TRUE(q.overflowed());  // the session disconnects rather than lose an event
  q.pop();                      // t1 written
  EXPECT_TRUE(q.push_telemetry("t4"));
}

TEST(Csv, FlattensRowsColumnsAndNestedObjects) {
  EXPECT_EQ(rows_to_csv({json{{"a", 1}, {"b", {{"c", "x,y"}}}}, json{{"a", 2}, {"d", {1, 2}}}}),
            "a,b.c,d.0,d.1\n1,\"x,y\",,\n2,,1,2\n");
  const std::string cols = result_to_csv(json{{"speeds_rpm", {0, 100}}, {"amp_um", {1.5, 2.5}}});
  EXPECT_EQ(cols, "amp_um,speeds_rpm\n1.5,0\n2.5,100\n");
  EXPECT_EQ(result_to_csv(json{{"peaks", {{{"rpm", 1}}, {{"rpm", 2}}}}, {"x", 1}}), "rpm\n1\n2\n");
  EXPECT_EQ(result_to_csv(json{{"stable", true}}), "stable\ntrue\n");
}

}  // namespace
}  // namespace amb::daemon
