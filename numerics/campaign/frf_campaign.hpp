// The FRF campaign of paper section 2.3: with the PID levitating the rotor, a
// sinusoid is added to each of the four current inputs in turn (one
// experiment per input and frequency); the phasors of the plant input u (the
// currents written, control + excitation) and output y (the bearing sensors)
// at the excitation frequency give G(jw) = Y U^+ (numerics/ident/frf.hpp).
//
// Defaults are the paper's: 800 frequencies from 0.9 to 721 Hz, records of
// 11,000 samples at 10 kHz of which the first 2,000 are discarded, a 4,000-
// sample pause between excitations. The phasors come from the three-
// parameter sine fit over the analysed part of the record (numerics/ident/
// sine_fit.hpp), exact for any record length once transients have decayed;
// its residual gives the noise, a coherence and a standard error per entry.
//
// Multisine option: tones on the bins k / (M T) of the analysed window (M =
// record - discard samples), Schroeder phases, the frequency list snapped to
// those bins (duplicates merged) and dealt round-robin to `multisine_records`
// records so that each record spans the band; phasors by a DFT of whole
// periods, noise from the unexcited bins next to each tone.
//
// Batched (FrfCampaignConfig::lanes, default auto): on a simulated rig that
// BatchSession supports, stepped-sine points are measured in groups of up to
// 8, one lane each, on one batched rig (a ControlLoop per lane, one modal
// plant step per tick for all): the work item is then a group, and abort
// acts between groups. Each lane is measured exactly as its point is on its
// own rig; the numbers agree with lanes = 1 (one RigSession per point) to
// rounding, 1e-10 relative (tested, measured ~1e-13).
//
// Workers: frequency points (or multisine records) are independent: each
// starts from restart() with a seed derived from its index, on a session
// owned by one worker. Workers take the next index from an atomic counter;
// results are emitted in index order on the calling thread. Same numbers
// whatever the thread count (tested).
//
// A point per frequency is 4 x (record + pause) ticks minus the last pause
// (the restart replaces it): 56,000 ticks with the defaults, 44.8 million for
// the 800-point campaign.
//
// Resuming: `skip_points` lists the indices a previous, interrupted campaign
// of the same configuration already measured. They are not measured again;
// every other point still starts from its own seeded restart, so what comes
// out is, point for point, what the uninterrupted campaign would have given
// (a multisine record is measured again unless all its points are skipped;
// its skipped points are then dropped, not handed out twice).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "numerics/campaign/rig_session.hpp"
#include "rt/plant/modal_plant.hpp"
#include "numerics/ident/frf.hpp"

namespace amb::campaign {

struct FrfCampaignConfig {
  enum class Method { kSteppedSine, kMultisine } method = Method::kSteppedSine;
  std::vector<double> frequencies_hz;   ///< required, each in (0, Nyquist)
  double amplitude_A = 0.1;             ///< excitation peak current
  int record_samples = 11000;
  int discard_samples = 2000;
  int pause_samples = 4000;
  int multisine_records = 16;           ///< multisine: records the tones are dealt to
  int threads = 0;                      ///< 0 = hardware concurrency
  /// Stepped sine on a simulated rig: points measured together on one batched
  /// rig (BatchSession: one modal plant step for all of them per tick).
  /// 0 = auto (up to 8 when BatchSession::supports the rig), 1 = one rig per
  /// point (RigSession, the dense single-experiment path), n = n per batch.
  /// The same numbers to rounding either way (tested: 1e-10 relative).
  int lanes = 0;
  plant::KernelIsa isa = plant::KernelIsa::kAuto;  ///< the batched plant's kernel
  std::uint64_t seed = 1;
  std::vector<int> skip_points;         ///< point indices already measured (a resumed campaign)
};

/// Throws ConfigError with a JSON pointer (/frequencies_hz/3, /discard_samples,
/// ...) for parameters a rig must not run: frequencies at or above Nyquist,
/// records not longer than the discard, amplitude beyond the amplifier limit.
/// Every one of the four current inputs is excited (G = Y U^+ needs U of
/// full rank). skip_points must be distinct indices of the frequency list
/// (/skip_points/k).
void validate(const FrfCampaignConfig& c, double ts_s, double amplifier_limit_A);

struct FrfPoint {
  int index = 0;
  double frequency_hz = 0.0;  ///< as excited (multisine: snapped to its bin)
  CMat U, Y;                  ///< channels x experiments phasors
  CMat G;                     ///< outputs x inputs (4 x 4)
  Mat coherence;              ///< per element of G (experiment j's record, output i)
  Mat std_error;              ///< standard error of each |G(i, j)|
  double max_abs_y_m = 0.0;   ///< largest sensor reading in the records
  std::int64_t ticks = 0;     ///< rig ticks this point took
};

struct FrfCampaignResult {
  std::vector<FrfPoint> points;  ///< frequency ascending as configured
  std::int64_t ticks = 0;
  double rig_time_s = 0.0;
  int threads = 0;
};

/// on_point(point, done, total) runs on the calling thread, in index order;
/// done counts the skipped points too, and the result holds only the points
/// measured by this call.
/// abort is polled between points; when set, the campaign stops, joins its
/// workers and throws CampaignAborted (points already handed out stay valid).
struct CampaignAborted : std::runtime_error {
  CampaignAborted() : std::runtime_error("campaign aborted") {}
};
FrfCampaignResult run_frf_campaign(const SimRig& rig, const FrfCampaignConfig& config,
                                   const std::function<void(const FrfPoint&, int done, int total)>& on_point = {},
                                   const std::atomic<bool>* abort = nullptr);

/// The same campaign on one rig driver, point after point (a live rig in
/// real time: daemon/rig/live_driver.hpp). Points are not restarted from an
/// equilibrium (a live rig cannot be reset): a pause of pause_samples
/// separates them, as it separates the experiments.
FrfCampaignResult run_frf_campaign_on(RigDriver& rig, const FrfCampaignConfig& config,
                                      const std::function<void(const FrfPoint&, int done, int total)>& on_point = {},
                                      const std::atomic<bool>* abort = nullptr);

/// The measured FRF as validation input.
ident::FrfData to_frf_data(const std::vector<FrfPoint>& points);

/// The exact discrete FRF of the rig's plant (SimBackend::current_to_sensor_frf)
/// at the given frequencies, standstill.
std::vector<CMat> exact_frf(const io::SimBackend& backend, const std::vector<double>& frequencies_hz);

}  // namespace amb::campaign
