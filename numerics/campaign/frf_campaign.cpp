#include "numerics/campaign/frf_campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <unsupported/Eigen/FFT>

#include "numerics/campaign/batch_session.hpp"
#include "numerics/campaign/workers.hpp"
#include "rt/core/error.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/ident/sine_fit.hpp"

namespace amb::campaign {

namespace {

constexpr int kCh = loop::kAxes;  // 4 inputs, 4 outputs

std::uint64_t point_seed(std::uint64_t seed, int index) {
  // SplitMix64 of (seed, index): independent, reproducible noise per point.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// sigma of G(i, j) from the phasor noise of Y (U's noise is second order
// for the excited input, which dominates U).
Mat propagate_std(const CMat& U, const Mat& sigma_y) {
  const CMat Ui = U.inverse();
  Mat s = Mat::Zero(kCh, kCh);
  for (int i = 0; i < kCh; ++i)
    for (int j = 0; j < kCh; ++j) {
      double v = 0;
      for (int e = 0; e < kCh; ++e) v += sigma_y(i, e) * sigma_y(i, e) * std::norm(Ui(e, j));
      s(i, j) = std::sqrt(v);
    }
  return s;
}

struct PointMeasurement {
  std::vector<FrfPoint> points;  // one (stepped sine) or several (multisine record)
};

loop::Excitation off() { return loop::Excitation{}; }

void excite(RigDriver& s, const loop::Excitation& e) {
  loop::LoopCommand c = s.last_command();
  c.excitation = e;
  s.command(c);
}

// One stepped-sine point's four experiments as they are measured: the sine
// of experiment e, the fit of its record, the point assembled at the end.
// Shared by the single-rig path (stepped_sine_point) and the batched one
// (stepped_sine_batch), so both compute a point with the same code.
class SinePoint {
 public:
  SinePoint(const FrfCampaignConfig& c, int index, double ts) : c_(c), ts_(ts), fit_(0.0, ts) {
    p_.index = index;
    p_.frequency_hz = c.frequencies_hz[static_cast<size_t>(index)];
    p_.U = CMat(kCh, kCh);
    p_.Y = CMat(kCh, kCh);
    coh_exp_ = Mat(kCh, kCh);
    sigma_y_ = Mat(kCh, kCh);
  }
  void pause_frame(const loop::TelemetryFrame& fr) noexcept {
    for (int i = 0; i < kCh; ++i) p_.max_abs_y_m = std::max(p_.max_abs_y_m, std::abs(fr.displacement_m[static_cast<size_t>(i)]));
  }
  /// Experiment e's record starts at tick k0: its excitation, a fresh fit.
  loop::Excitation begin(int e, std::int64_t k0) {
    k0_ = k0;
    fit_ = ident::SineFit<2 * kCh>(p_.frequency_hz, ts_);
    loop::Excitation ex;
    ex.kind = loop::Excitation::Kind::kSine;
    ex.channel = e;
    ex.amplitude_A = c_.amplitude_A;
    ex.frequency_hz = p_.frequency_hz;
    ex.start_tick = k0;
    ex.end_tick = k0 + c_.record_samples;
    return ex;
  }
  void record_frame(const loop::TelemetryFrame& fr) noexcept {
    const auto k = static_cast<std::int64_t>(fr.tick);
    std::array<double, 2 * kCh> x{};
    for (int i = 0; i < kCh; ++i) {
      x[static_cast<size_t>(i)] = fr.current_A[static_cast<size_t>(i)];
      x[static_cast<size_t>(kCh + i)] = fr.displacement_m[static_cast<size_t>(i)];
      p_.max_abs_y_m = std::max(p_.max_abs_y_m, std::abs(fr.displacement_m[static_cast<size_t>(i)]));
    }
    if (k >= k0_ + c_.discard_samples && k < k0_ + c_.record_samples) fit_.add(k - k0_, x);
  }
  void end(int e) {
    const auto r = fit_.solve();
    const double n = static_cast<double>(r.samples);
    for (int i = 0; i < kCh; ++i) {
      p_.U(i, e) = r.phasor[static_cast<size_t>(i)];
      p_.Y(i, e) = r.phasor[static_cast<size_t>(kCh + i)];
      coh_exp_(i, e) = r.coherence[static_cast<size_t>(kCh + i)];
      sigma_y_(i, e) = r.residual_rms[static_cast<size_t>(kCh + i)] * std::sqrt(2.0 / n);
    }
  }
  FrfPoint finish(std::int64_t ticks) {
    p_.G = ident::estimate_frf(p_.U, p_.Y);
    p_.coherence = coh_exp_;  // output i, input j: from experiment j
    p_.std_error = propagate_std(p_.U, sigma_y_);
    p_.ticks = ticks;
    return std::move(p_);
  }

 private:
  const FrfCampaignConfig& c_;
  double ts_;
  FrfPoint p_;
  Mat coh_exp_, sigma_y_;
  ident::SineFit<2 * kCh> fit_;
  std::int64_t k0_ = 0;
};

FrfPoint stepped_sine_point(RigDriver& s, const FrfCampaignConfig& c, int index) {
  s.restart(point_seed(c.seed, index));
  const std::int64_t t0 = s.tick();
  SinePoint pt(c, index, s.ts_s());
  for (int e = 0; e < kCh; ++e) {
    if (e > 0) {
      excite(s, off());
      s.run(c.pause_samples, [&](const loop::TelemetryFrame& fr) { pt.pause_frame(fr); });
    }
    excite(s, pt.begin(e, s.tick()));
    s.run(c.record_samples, [&](const loop::TelemetryFrame& fr) { pt.record_frame(fr); });
    pt.end(e);
  }
  excite(s, off());
  return pt.finish(s.tick() - t0);
}

void excite(BatchSession& s, int lane, const loop::Excitation& e) {
  loop::LoopCommand c = s.last_command(lane);
  c.excitation = e;
  s.command(lane, c);
}

// The points `indices` (one per lane; the last repeated to fill the lanes,
// its copies dropped) measured together, experiment by experiment, exactly
// as stepped_sine_point measures each.
std::vector<FrfPoint> stepped_sine_batch(BatchSession& s, const FrfCampaignConfig& c, const std::vector<int>& indices) {
  const int lanes = s.lanes();
  std::vector<int> lane_index(static_cast<size_t>(lanes), indices.back());
  std::copy(indices.begin(), indices.end(), lane_index.begin());
  std::vector<std::uint64_t> seeds;
  for (int i : lane_index) seeds.push_back(point_seed(c.seed, i));
  s.restart(seeds);
  const std::int64_t t0 = s.tick();
  std::vector<SinePoint> pts;
  pts.reserve(static_cast<size_t>(lanes));
  for (int i : lane_index) pts.emplace_back(c, i, s.ts_s());
  for (int e = 0; e < kCh; ++e) {
    if (e > 0) {
      for (int b = 0; b < lanes; ++b) excite(s, b, off());
      s.run(c.pause_samples, [&](int b, const loop::TelemetryFrame& fr) { pts[static_cast<size_t>(b)].pause_frame(fr); });
    }
    const std::int64_t k0 = s.tick();
    for (int b = 0; b < lanes; ++b) excite(s, b, pts[static_cast<size_t>(b)].begin(e, k0));
    s.run(c.record_samples, [&](int b, const loop::TelemetryFrame& fr) { pts[static_cast<size_t>(b)].record_frame(fr); });
    for (auto& p : pts) p.end(e);
  }
  for (int b = 0; b < lanes; ++b) excite(s, b, off());
  std::vector<FrfPoint> out;
  for (size_t b = 0; b < indices.size(); ++b) out.push_back(pts[b].finish(s.tick() - t0));
  return out;
}

struct MultisinePlan {
  int period = 0;
  std::vector<std::vector<int>> record_bins;      // per record
  std::vector<std::vector<int>> record_points;    // per record: point index per tone
  std::vector<double> point_frequency_hz;         // per point (snapped)
};

MultisinePlan plan_multisine(const FrfCampaignConfig& c, double ts) {
  MultisinePlan plan;
  plan.period = c.record_samples - c.discard_samples;
  std::vector<int> bins;
  for (double f : c.frequencies_hz) {
    const int b = std::max(1, static_cast<int>(std::lround(f * plan.period * ts)));
    if (2 * b < plan.period && (bins.empty() || bins.back() != b)) bins.push_back(b);
  }
  std::sort(bins.begin(), bins.end());
  bins.erase(std::unique(bins.begin(), bins.end()), bins.end());
  const int records = std::max(1, std::min(c.multisine_records, static_cast<int>(bins.size())));
  plan.record_bins.resize(static_cast<size_t>(records));
  plan.record_points.resize(static_cast<size_t>(records));
  for (size_t i = 0; i < bins.size(); ++i) {
    plan.record_bins[i % static_cast<size_t>(records)].push_back(bins[i]);
    plan.record_points[i % static_cast<size_t>(records)].push_back(static_cast<int>(i));
    plan.point_frequency_hz.push_back(bins[i] / (plan.period * ts));
  }
  return plan;
}

std::vector<FrfPoint> multisine_record(RigDriver& s, const FrfCampaignConfig& c, const MultisinePlan& plan,
                                       int record) {
  const auto& bins = plan.record_bins[static_cast<size_t>(record)];
  const ident::Multisine ms = ident::schroeder_multisine(plan.period, bins);
  s.restart(point_seed(c.seed, record));
  auto table = s.excitation_table(0);
  if (table.size() < static_cast<size_t>(plan.period)) throw ConfigError("/record_samples", "excitation table too small");
  std::copy(ms.table.begin(), ms.table.end(), table.begin());
  const std::int64_t t0 = s.tick();
  const size_t nt = bins.size();
  std::vector<FrfPoint> pts(nt);
  std::vector<Mat> coh(nt, Mat(kCh, kCh)), sig(nt, Mat(kCh, kCh));
  for (size_t t = 0; t < nt; ++t) {
    pts[t].index = plan.record_points[static_cast<size_t>(record)][t];
    pts[t].frequency_hz = plan.point_frequency_hz[static_cast<size_t>(pts[t].index)];
    pts[t].U = CMat(kCh, kCh);
    pts[t].Y = CMat(kCh, kCh);
  }
  std::vector<std::vector<double>> win(2 * kCh, std::vector<double>(static_cast<size_t>(plan.period)));
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  double max_y = 0;
  std::vector<char> is_tone(static_cast<size_t>(plan.period / 2 + 2), 0);
  for (int b : bins) is_tone[static_cast<size_t>(b)] = 1;
  for (int e = 0; e < kCh; ++e) {
    if (e > 0) {
      excite(s, off());
      s.run(c.pause_samples, [&](const loop::TelemetryFrame&) {});
    }
    const std::int64_t k0 = s.tick();
    loop::Excitation ex;
    ex.kind = loop::Excitation::Kind::kTable;
    ex.channel = e;
    ex.amplitude_A = c.amplitude_A;
    ex.table_slot = 0;
    ex.table_length = plan.period;
    ex.start_tick = k0;
    ex.end_tick = k0 + c.record_samples;
    excite(s, ex);
    const std::int64_t first = k0 + c.discard_samples;
    s.run(c.record_samples, [&](const loop::TelemetryFrame& fr) {
      const auto k = static_cast<std::int64_t>(fr.tick);
      for (int i = 0; i < kCh; ++i) max_y = std::max(max_y, std::abs(fr.displacement_m[static_cast<size_t>(i)]));
      if (k < first || k >= first + plan.period) return;
      const auto n = static_cast<size_t>(k - first);
      for (int i = 0; i < kCh; ++i) {
        win[static_cast<size_t>(i)][n] = fr.current_A[static_cast<size_t>(i)];
        win[static_cast<size_t>(kCh + i)][n] = fr.displacement_m[static_cast<size_t>(i)];
      }
    });
    // Phase reference: the window starts `discard` samples into the period
    // of the table; the same for u and y, so it cancels in G.
    const double scale = 2.0 / plan.period;
    for (int ch = 0; ch < 2 * kCh; ++ch) {
      fft.fwd(spec, win[static_cast<size_t>(ch)]);
      for (size_t t = 0; t < nt; ++t) {
        const auto b = static_cast<size_t>(bins[t]);
        const cdouble x = scale * spec[b];
        if (ch < kCh) {
          pts[t].U(ch, e) = x;
        } else {
          pts[t].Y(ch - kCh, e) = x;
          // Noise: the unexcited neighbours of the tone.
          double pw = 0;
          int cnt = 0;
          for (int d : {-2, -1, 1, 2}) {
            const long nb = static_cast<long>(b) + d;
            if (nb < 1 || nb >= static_cast<long>(is_tone.size()) - 1 || is_tone[static_cast<size_t>(nb)]) continue;
            pw += std::norm(scale * spec[static_cast<size_t>(nb)]);
            ++cnt;
          }
          const double s2 = cnt > 0 ? pw / cnt : 0.0;
          sig[t](ch - kCh, e) = std::sqrt(s2);
          const double sp = std::norm(x);
          coh[t](ch - kCh, e) = sp + s2 > 0 ? sp / (sp + s2) : 0.0;
        }
      }
    }
  }
  excite(s, off());
  const std::int64_t ticks = s.tick() - t0;
  for (size_t t = 0; t < nt; ++t) {
    pts[t].G = ident::estimate_frf(pts[t].U, pts[t].Y);
    pts[t].coherence = coh[t];
    pts[t].std_error = propagate_std(pts[t].U, sig[t]);
    pts[t].max_abs_y_m = max_y;
    pts[t].ticks = t == 0 ? ticks : 0;
  }
  return pts;
}

/// 1 for each point index a resumed campaign keeps.
std::vector<char> skip_mask(const std::vector<int>& skip, int total_points) {
  std::vector<char> mask(static_cast<size_t>(total_points), 0);
  for (size_t k = 0; k < skip.size(); ++k) {
    const int i = skip[k];
    const std::string at = "/skip_points/" + std::to_string(k);
    if (i < 0 || i >= total_points)
      throw ConfigError(at, "point " + std::to_string(i) + " is not one of this campaign's " +
                                std::to_string(total_points) + " points");
    if (mask[static_cast<size_t>(i)] != 0) throw ConfigError(at, "point " + std::to_string(i) + " is listed twice");
    mask[static_cast<size_t>(i)] = 1;
  }
  return mask;
}

/// The work items still to do: frequency indices (stepped sine) or multisine
/// records, without those all of whose points are skipped.
std::vector<int> pending_items(const FrfCampaignConfig& c, const MultisinePlan* plan, const std::vector<char>& skip) {
  std::vector<int> items;
  if (plan == nullptr) {
    for (int i = 0; i < static_cast<int>(c.frequencies_hz.size()); ++i)
      if (skip[static_cast<size_t>(i)] == 0) items.push_back(i);
    return items;
  }
  for (int r = 0; r < static_cast<int>(plan->record_points.size()); ++r) {
    const auto& pts = plan->record_points[static_cast<size_t>(r)];
    if (std::any_of(pts.begin(), pts.end(), [&](int i) { return skip[static_cast<size_t>(i)] == 0; })) items.push_back(r);
  }
  return items;
}

int skipped_count(const std::vector<char>& skip) { return static_cast<int>(std::count(skip.begin(), skip.end(), 1)); }

using PointsEmit = std::function<void(int, std::vector<FrfPoint>&)>;
using OnPoint = std::function<void(const FrfPoint&, int, int)>;

/// Hands finished points to the result (and to on_point, when given) in order.
PointsEmit emit_points(FrfCampaignResult& out, std::vector<FrfPoint>& collected, const std::vector<char>& skip,
                       int skipped, int total_points, const OnPoint* on_point) {
  return [&out, &collected, &skip, skipped, total_points, on_point](int, std::vector<FrfPoint>& pts) {
    for (auto& p : pts) {
      out.ticks += p.ticks;
      if (skip[static_cast<size_t>(p.index)] != 0) continue;  // a re-measured record's kept point
      collected.push_back(std::move(p));
      if (on_point != nullptr && *on_point) (*on_point)(collected.back(), skipped + static_cast<int>(collected.size()), total_points);
    }
  };
}

/// Lanes per batch: 1 (one rig per point) unless asked for and the rig allows
/// it; auto (0) is kAutoLanes. Never a function of the thread count: the
/// groups, and so the numbers, are the same whatever the threads (each lane's
/// arithmetic does not depend on the other lanes).
constexpr int kAutoLanes = 8;
int batch_lanes(const FrfCampaignConfig& c, const SimRig& rig, int items) {
  if (c.lanes == 1 || items < 2 || !BatchSession::supports(rig)) return 1;
  return std::min(c.lanes > 1 ? c.lanes : kAutoLanes, items);
}

/// Stepped-sine points in groups of `lanes` on batched sessions, one per worker.
void run_batched(const SimRig& rig, const FrfCampaignConfig& c, const std::vector<int>& items, int lanes,
                 const PointsEmit& emit, const std::atomic<bool>* abort) {
  std::vector<std::vector<int>> groups;
  for (size_t k = 0; k < items.size(); k += static_cast<size_t>(lanes))
    groups.emplace_back(items.begin() + static_cast<std::ptrdiff_t>(k),
                        items.begin() + static_cast<std::ptrdiff_t>(std::min(items.size(), k + static_cast<size_t>(lanes))));
  std::function<std::unique_ptr<BatchSession>()> make = [&] {
    return std::make_unique<BatchSession>(rig, lanes, c.isa);
  };
  std::function<std::vector<FrfPoint>(std::unique_ptr<BatchSession>&, int)> work =
      [&](std::unique_ptr<BatchSession>& s, int g) { return stepped_sine_batch(*s, c, groups[static_cast<size_t>(g)]); };
  if (!run_indexed(static_cast<int>(groups.size()), c.threads, make, work, emit, abort)) throw CampaignAborted();
}

}  // namespace

void validate(const FrfCampaignConfig& c, double ts, double amplifier_limit_A) {
  if (c.frequencies_hz.empty()) throw ConfigError("/frequencies", "at least one frequency");
  const double nyquist = 0.5 / ts;
  for (size_t i = 0; i < c.frequencies_hz.size(); ++i) {
    const double f = c.frequencies_hz[i];
    if (!(f > 0) || !std::isfinite(f) || f >= nyquist)
      throw ConfigError("/frequencies_hz/" + std::to_string(i),
                        "frequency " + std::to_string(f) + " Hz is not in (0, Nyquist = " + std::to_string(nyquist) + " Hz)");
  }
  if (c.discard_samples < 0) throw ConfigError("/discard_samples", "must be >= 0");
  if (c.record_samples <= c.discard_samples + 3)
    throw ConfigError("/record_samples", "the record must be longer than the discarded part (" +
                                             std::to_string(c.discard_samples) + " samples) plus 3");
  if (c.pause_samples < 0) throw ConfigError("/pause_samples", "must be >= 0");
  if (!(c.amplitude_A > 0) || !(c.amplitude_A < amplifier_limit_A))
    throw ConfigError("/amplitude_A", "must be in (0, amplifier limit " + std::to_string(amplifier_limit_A) + " A)");
  if (c.threads < 0) throw ConfigError("/threads", "must be >= 0");
  if (c.lanes < 0) throw ConfigError("/lanes", "must be >= 0");
  (void)skip_mask(c.skip_points, static_cast<int>(c.frequencies_hz.size()));
  if (c.method == FrfCampaignConfig::Method::kMultisine) {
    if (c.multisine_records < 1) throw ConfigError("/multisine_records", "must be >= 1");
    if (c.record_samples - c.discard_samples < 16) throw ConfigError("/record_samples", "multisine window too short");
  }
}

FrfCampaignResult run_frf_campaign(const SimRig& rig_in, const FrfCampaignConfig& c,
                                   const std::function<void(const FrfPoint&, int, int)>& on_point,
                                   const std::atomic<bool>* abort) {
  validate(c, rig_in.loop.period_s(), rig_in.loop.amplifier_limit_A);
  SimRig rig = rig_in;
  const bool multisine = c.method == FrfCampaignConfig::Method::kMultisine;
  MultisinePlan plan;
  if (multisine) {
    plan = plan_multisine(c, rig.loop.period_s());
    rig.loop.excitation_table_capacity = static_cast<size_t>(plan.period);
  }
  const int total_points = multisine ? static_cast<int>(plan.point_frequency_hz.size())
                                     : static_cast<int>(c.frequencies_hz.size());
  const std::vector<char> skip = skip_mask(c.skip_points, total_points);
  const std::vector<int> items = pending_items(c, multisine ? &plan : nullptr, skip);
  const int skipped = skipped_count(skip);
  FrfCampaignResult out;
  out.threads = worker_count(c.threads, static_cast<int>(items.size()));
  std::vector<FrfPoint> collected;
  collected.reserve(static_cast<size_t>(total_points - skipped));
  const int lanes = multisine ? 1 : batch_lanes(c, rig, static_cast<int>(items.size()));
  if (lanes > 1) {
    out.threads = worker_count(c.threads, (static_cast<int>(items.size()) + lanes - 1) / lanes);
    run_batched(rig, c, items, lanes, emit_points(out, collected, skip, skipped, total_points, &on_point), abort);
    out.points = std::move(collected);
    out.rig_time_s = static_cast<double>(out.ticks) * rig.loop.period_s();
    return out;
  }
  std::function<std::unique_ptr<RigSession>()> make = [&rig] { return std::make_unique<RigSession>(rig); };
  std::function<std::vector<FrfPoint>(std::unique_ptr<RigSession>&, int)> work =
      [&](std::unique_ptr<RigSession>& s, int k) {
        const int item = items[static_cast<size_t>(k)];
        if (multisine) return multisine_record(*s, c, plan, item);
        return std::vector<FrfPoint>{stepped_sine_point(*s, c, item)};
      };
  std::function<void(int, std::vector<FrfPoint>&)> emit =
      emit_points(out, collected, skip, skipped, total_points, multisine ? nullptr : &on_point);
  if (!items.empty() && !run_indexed(static_cast<int>(items.size()), c.threads, make, work, emit, abort))
    throw CampaignAborted();
  std::sort(collected.begin(), collected.end(), [](const FrfPoint& a, const FrfPoint& b) { return a.index < b.index; });
  if (multisine && on_point)
    for (size_t i = 0; i < collected.size(); ++i) on_point(collected[i], skipped + static_cast<int>(i + 1), total_points);
  out.points = std::move(collected);
  out.rig_time_s = static_cast<double>(out.ticks) * rig.loop.period_s();
  return out;
}

FrfCampaignResult run_frf_campaign_on(RigDriver& rig, const FrfCampaignConfig& c,
                                      const std::function<void(const FrfPoint&, int, int)>& on_point,
                                      const std::atomic<bool>* abort) {
  validate(c, rig.ts_s(), rig.amplifier_limit_A());
  const bool multisine = c.method == FrfCampaignConfig::Method::kMultisine;
  MultisinePlan plan;
  if (multisine) plan = plan_multisine(c, rig.ts_s());
  FrfCampaignResult out;
  out.threads = 1;
  const int total_points = multisine ? static_cast<int>(plan.point_frequency_hz.size())
                                     : static_cast<int>(c.frequencies_hz.size());
  const std::vector<char> skip = skip_mask(c.skip_points, total_points);
  const std::vector<int> items = pending_items(c, multisine ? &plan : nullptr, skip);
  int done = skipped_count(skip);
  for (size_t k = 0; k < items.size(); ++k) {
    if (abort != nullptr && abort->load()) throw CampaignAborted();
    const std::int64_t t0 = rig.tick();
    const int item = items[k];
    std::vector<FrfPoint> pts = multisine ? multisine_record(rig, c, plan, item) : std::vector<FrfPoint>{stepped_sine_point(rig, c, item)};
    if (multisine) std::sort(pts.begin(), pts.end(), [](const FrfPoint& a, const FrfPoint& b) { return a.index < b.index; });
    // Between points a live rig keeps running: pause before the next one.
    if (c.pause_samples > 0 && k + 1 < items.size()) rig.run(c.pause_samples, [](const loop::TelemetryFrame&) {});
    out.ticks += rig.tick() - t0;
    for (auto& p : pts) {
      if (skip[static_cast<size_t>(p.index)] != 0) continue;
      out.points.push_back(std::move(p));
      if (on_point) on_point(out.points.back(), ++done, total_points);
    }
  }
  std::sort(out.points.begin(), out.points.end(), [](const FrfPoint& a, const FrfPoint& b) { return a.index < b.index; });
  out.rig_time_s = static_cast<double>(out.ticks) * rig.ts_s();
  return out;
}

ident::FrfData to_frf_data(const std::vector<FrfPoint>& points) {
  ident::FrfData d;
  for (const auto& p : points) {
    d.frequencies_hz.push_back(p.frequency_hz);
    d.G.push_back(p.G);
    d.coherence.push_back(p.coherence);
    d.std_error.push_back(p.std_error);
  }
  return d;
}

std::vector<CMat> exact_frf(const io::SimBackend& backend, const std::vector<double>& frequencies_hz) {
  std::vector<CMat> g;
  g.reserve(frequencies_hz.size());
  for (double f : frequencies_hz) g.push_back(backend.current_to_sensor_frf(f, 0.0));
  return g;
}

}  // namespace amb::campaign
