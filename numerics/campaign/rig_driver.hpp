// What a campaign needs from a rig: the seam between the campaigns' analysis
// (FRF phasors, 1x tracking) and whatever runs the 10 kHz loop.
//
// Two drivers exist: RigSession (numerics/campaign/rig_session.hpp), a private
// simulated rig run as fast as possible on the virtual clock, and the
// daemon's live rig (daemon/rig/live_driver.hpp), the loop that runs in real
// time on the simulated rig or on hardware over UDP. A campaign is the same
// code on both: it commands the loop (excitation, speed set-point) and reads
// every telemetry frame in tick order.
//
// Contract:
//  - restart(seed): a known start. A simulated rig resets to its equilibrium
//    with noise from `seed` (points reproducible whatever ran before); a live
//    rig cannot be reset and only checks that it is levitated (RigFault).
//  - tick(): a tick index at or after the one the next command can take
//    effect at; excitations are scheduled from it.
//  - run(n, sink): hands every frame up to tick() + n - 1 to `sink`, in
//    order, each once; throws RigFault if the loop latched a fault or the
//    telemetry stopped.
//  - excitation_table(slot): writable only while the loop does not play that
//    slot (a live driver waits for it).
//  - drive_ramps(): whether the drive's own acceleration limit is the run-up
//    ramp (a simulated rig configured for it); otherwise the campaign ramps
//    the speed set-point itself, as it must on a real drive.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>

#include "rt/loop/loop.hpp"

namespace amb::campaign {

/// The rig stopped with a latched fault during a campaign (touchdown, over-
/// current, ...), or stopped reporting: the campaign's result would not mean
/// anything.
struct RigFault : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RigDriver {
 public:
  virtual ~RigDriver() = default;
  virtual void restart(std::uint64_t noise_seed) = 0;
  virtual void command(const loop::LoopCommand& c) = 0;
  [[nodiscard]] virtual const loop::LoopCommand& last_command() const = 0;
  virtual void run(std::int64_t n_ticks, const std::function<void(const loop::TelemetryFrame&)>& sink) = 0;
  [[nodiscard]] virtual std::int64_t tick() const = 0;
  [[nodiscard]] virtual double ts_s() const = 0;
  virtual std::span<double> excitation_table(int slot) = 0;
  [[nodiscard]] virtual bool drive_ramps() const = 0;
  [[nodiscard]] virtual double amplifier_limit_A() const = 0;

 protected:
  RigDriver() = default;
  RigDriver(const RigDriver&) = default;
  RigDriver& operator=(const RigDriver&) = default;
};

}  // namespace amb::campaign
