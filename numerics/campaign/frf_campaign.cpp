#include "numerics/campaign/frf_campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <unsupported/Eigen/FFT>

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

FrfPoint stepped_sine_point(RigDriver& s, const FrfCampaignConfig& c, int index) {
  const double f = c.frequencies_hz[static_cast<size_t>(index)];
  s.restart(point_seed(c.seed, index));
  const std::int64_t t0 = s.tick();
  FrfPoint p;
  p.index = index;
  p.frequency_hz = f;
  p.U = CMat(kCh, kCh);
  p.Y = CMat(kCh, kCh);
  Mat coh_exp(kCh, kCh), sigma_y(kCh, kCh);
  for (int e = 0; e < kCh; ++e) {
    if (e > 0) {
      excite(s, off());
      s.run(c.pause_samples, [&](const loop::TelemetryFrame& fr) {
        for (int i = 0; i < kCh; ++i) p.max_abs_y_m = std::max(p.max_abs_y_m, std::abs(fr.displacement_m[static_cast<size_t>(i)]));
      });
    }
    const std::int64_t k0 = s.tick();
    loop::Excitation ex;
    ex.kind = loop::Excitation::Kind::kSine;
    ex.channel = e;
    ex.amplitude_A = c.amplitude_A;
    ex.frequency_hz = f;
    ex.start_tick = k0;
    ex.end_tick = k0 + c.record_samples;
    excite(s, ex);
    ident::SineFit<2 * kCh> fit(f, s.ts_s());
    const std::int64_t first = k0 + c.discard_samples, last = k0 + c.record_samples;
    s.run(c.record_samples, [&](const loop::TelemetryFrame& fr) {
      const auto k = static_cast<std::int64_t>(fr.tick);
      std::array<double, 2 * kCh> x{};
      for (int i = 0; i < kCh; ++i) {
        x[static_cast<size_t>(i)] = fr.current_A[static_cast<size_t>(i)];
        x[static_cast<size_t>(kCh + i)] = fr.displacement_m[static_cast<size_t>(i)];
        p.max_abs_y_m = std::max(p.max_abs_y_m, std::abs(fr.displacement_m[static_cast<size_t>(i)]));
      }
      if (k >= first && k < last) fit.add(k - k0, x);
    });
    const auto r = fit.solve();
    const double n = static_cast<double>(r.samples);
    for (int i = 0; i < kCh; ++i) {
      p.U(i, e) = r.phasor[static_cast<size_t>(i)];
      p.Y(i, e) = r.phasor[static_cast<size_t>(kCh + i)];
      coh_exp(i, e) = r.coherence[static_cast<size_t>(kCh + i)];
      sigma_y(i, e) = r.residual_rms[static_cast<size_t>(kCh + i)] * std::sqrt(2.0 / n);
    }
  }
  excite(s, off());
  p.G = ident::estimate_frf(p.U, p.Y);
  p.coherence = coh_exp;  // output i, input j: from experiment j
  p.std_error = propagate_std(p.U, sigma_y);
  p.ticks = s.tick() - t0;
  return p;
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
  std::function<std::unique_ptr<RigSession>()> make = [&rig] { return std::make_unique<RigSession>(rig); };
  std::function<std::vector<FrfPoint>(std::unique_ptr<RigSession>&, int)> work =
      [&](std::unique_ptr<RigSession>& s, int k) {
        const int item = items[static_cast<size_t>(k)];
        if (multisine) return multisine_record(*s, c, plan, item);
        return std::vector<FrfPoint>{stepped_sine_point(*s, c, item)};
      };
  std::function<void(int, std::vector<FrfPoint>&)> emit = [&](int, std::vector<FrfPoint>& pts) {
    for (auto& p : pts) {
      out.ticks += p.ticks;
      if (skip[static_cast<size_t>(p.index)] != 0) continue;  // a re-measured record's kept point
      collected.push_back(std::move(p));
      if (!multisine && on_point) on_point(collected.back(), skipped + static_cast<int>(collected.size()), total_points);
    }
  };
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
