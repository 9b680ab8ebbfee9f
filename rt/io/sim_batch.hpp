// Several simulated rigs that share one plant, stepped together: the
// campaigns' batched backend.
//
// SimBatch plays B copies of what SimBackend plays (the same rig: plant,
// sensor/actuator chain, speed), one per lane, each behind its own
// loop::IoBackend (lane(b)), so B ControlLoops -- the loop code the live rig
// runs, unchanged -- each drive one lane. The plant is the modal, batched
// engine (rt/plant/modal_plant.hpp): one step() advances every lane, which is
// where the saving is. Each lane keeps its own delay line, noise generator and
// command; what a lane's loop reads and writes is, to rounding, what it would
// read and write on its own SimBackend (tested against it in
// tests/unit/rt/io/sim_batch_test.cpp).
//
// Driving it (the lockstep contract): at tick k every lane's loop ticks once
// (read_sensors(k T), then write_currents(k T)), then advance() steps the
// plant to k + 1. A lane read at any other tick is kIoError. With SimBackend
// the plant integrates to k inside read_sensors(k T); here advance() does it
// after the writes of tick k, with the same delayed commands, so the physics
// is the same.
//
// Which rigs: the linear engine without touchdown bearings, at a constant
// speed that is a speed-table entry (supports(); standstill in the FRF
// campaigns). A lane that commands another speed is kIoError (the drive
// would ramp, the batch cannot), and so is a read out of step.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rt/io/sim_backend.hpp"
#include "rt/plant/modal_plant.hpp"

namespace amb::io {

class SimBatch {
 public:
  /// Whether SimBatch can play this rig (see the header comment); when not,
  /// `why` (if given) says what stands in the way.
  static bool supports(const SimBackendConfig& config, std::string* why = nullptr);

  /// Builds the plant (speed table and modal form) and `lanes` lanes, each
  /// with noise seeded from the config's noise_seed. Throws ConfigError when
  /// !supports(config) or the plant has no modal form.
  SimBatch(const SimBackendConfig& config, int lanes, plant::KernelIsa isa = plant::KernelIsa::kAuto);
  ~SimBatch();
  SimBatch(const SimBatch&) = delete;
  SimBatch& operator=(const SimBatch&) = delete;

  /// Every lane back to the state after construction (SimBackend::reset),
  /// lane b's noise from seeds[b] (seeds.size() == lanes()). Not for the RT path.
  void reset(std::span<const std::uint64_t> seeds);

  [[nodiscard]] loop::IoBackend& lane(int b) noexcept;
  [[nodiscard]] int lanes() const noexcept { return static_cast<int>(lanes_.size()); }
  /// Steps every lane to the next tick (after each lane's loop ticked). kIoError
  /// when a lane broke the contract (a read out of step, another speed command).
  loop::StepStatus advance() noexcept;
  [[nodiscard]] std::int64_t tick() const noexcept { return k_; }
  [[nodiscard]] double ts_s() const noexcept { return ts_; }
  [[nodiscard]] int n_states() const noexcept { return modal_.n_states(); }
  [[nodiscard]] const plant::ModalPlant& plant() const noexcept { return modal_; }
  /// The dense plant the modal form was derived from (the single-rig engine).
  [[nodiscard]] const plant::LinearPlant& dense_plant() const noexcept { return dense_; }

 private:
  class Lane;
  plant::LinearPlant dense_;
  plant::ModalPlant modal_;
  std::vector<std::unique_ptr<Lane>> lanes_;
  double ts_ = 0, speed_ = 0;
  int delay_whole_ = 0;
  std::int64_t k_ = 0;
  bool broken_ = false;
};

}  // namespace amb::io
