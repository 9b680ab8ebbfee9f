// The daemon's own run kind, `record`: the live rig's decimated telemetry
// kept as float32 sample chunks (one chunk and one summary row per chunk_s),
// for GET /api/v1/runs/{id}/samples. See run_manager.hpp.
#include <algorithm>
#include <cmath>
#include <mutex>
#include <thread>

#include "daemon/runs/run_manager.hpp"
#include "rt/core/types.hpp"

namespace amb::daemon {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

/// Collects the live rig's decimated telemetry for a `record` run.
class RecorderSink final : public StreamSink {
 public:
  void on_telemetry(const TelemetrySample& s) override {
    std::lock_guard lock(mutex_);
    samples_.push_back(s);
  }
  void on_event(const std::shared_ptr<const json>&) override {}
  std::vector<TelemetrySample> take() {
    std::lock_guard lock(mutex_);
    std::vector<TelemetrySample> out;
    out.swap(samples_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<TelemetrySample> samples_;
};

const char* const kSampleChannels[] = {"t_s",      "speed_rpm", "amb1_x_um", "amb1_y_um", "disk_x_um", "disk_y_um",
                                       "amb2_x_um", "amb2_y_um", "i_ax_A",   "i_ay_A",    "i_bx_A",    "i_by_A"};
constexpr int kSampleChannelCount = 12;

}  // namespace

json RunManager::record_run(const json& params, const codec::RunContext& ctx, std::int64_t run_id) {
  const double seconds = params.value("seconds", 1.0);
  const double rate_hz = params.value("rate_hz", 100.0);
  const double chunk_s = params.value("chunk_s", 0.1);
  auto sink = std::make_shared<RecorderSink>();
  sink->telemetry_hz = rate_hz;
  hub_.add(sink);
  const auto t0 = Clock::now();
  std::int64_t chunk = 0, samples = 0;
  std::optional<double> first_t;
  double max_abs_um[3] = {0, 0, 0};
  auto flush = [&] {
    auto got = sink->take();
    if (got.empty()) return;
    const double c0 = got.front().t_s;
    if (!first_t) first_t = c0;
    std::vector<float> data;
    data.reserve(got.size() * kSampleChannelCount);
    double chunk_max[3] = {0, 0, 0};
    for (const auto& s : got) {
      data.push_back(static_cast<float>(s.t_s - c0));
      data.push_back(static_cast<float>(rad_s_to_rpm(s.speed_rad_s)));
      for (std::size_t c = 0; c < 6; ++c) {
        data.push_back(static_cast<float>(s.monitored_m[c] * 1e6));
        chunk_max[c / 2] = std::max(chunk_max[c / 2], std::abs(s.monitored_m[c]) * 1e6);
      }
      for (std::size_t c = 0; c < 4; ++c) data.push_back(static_cast<float>(s.current_A[c]));
    }
    store_.insert_sample_chunk(run_id, chunk, kSampleChannelCount, static_cast<int>(got.size()), c0, data);
    for (int p = 0; p < 3; ++p) max_abs_um[p] = std::max(max_abs_um[p], chunk_max[p]);
    ctx.emit({{"chunk", chunk},
              {"t0_s", c0},
              {"samples", got.size()},
              {"max_abs_um", {{"amb1", chunk_max[0]}, {"disk", chunk_max[1]}, {"amb2", chunk_max[2]}}}});
    ++chunk;
    samples += static_cast<std::int64_t>(got.size());
  };
  for (;;) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    ctx.report(std::min(elapsed, seconds), seconds);
    if (elapsed >= seconds) break;
    ctx.check_abort();
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(chunk_s, seconds - elapsed)));
    flush();
  }
  sink->telemetry_hz = 0.0;
  flush();
  json channels = json::array();
  for (const char* c : kSampleChannels) channels.push_back(c);
  return {{"seconds", seconds},     {"rate_hz", rate_hz},      {"chunks", chunk},
          {"samples", samples},     {"channels", channels},    {"first_t_s", first_t ? json(*first_t) : json(nullptr)},
          {"max_abs_um", {{"amb1", max_abs_um[0]}, {"disk", max_abs_um[1]}, {"amb2", max_abs_um[2]}}}};
}

}  // namespace amb::daemon
