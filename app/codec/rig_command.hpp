// `amb rig`: run the 10 kHz loop against the simulated rig (or the UDP
// backend) for a given time, as fast as possible (virtual clock) or in real
// time, and report the statistics: ticks, overruns, wake latency and compute
// time percentiles, the scheduling policy obtained, the lifecycle and fault,
// and the displacements seen. The same wiring (controller file -> RT
// controller in the loop's channel order, backend from configuration) is what
// the daemon's rig uses (the RT controller: numerics/design/rotor/controller.hpp).
#pragma once

#include <nlohmann/json.hpp>
#include <atomic>
#include <memory>

#include "rt/io/sim_backend.hpp"
#include "app/codec/design_commands.hpp"

namespace amb::codec {

/// The simulated rig that plays the paper rig's hardware: the rotor, the
/// digital loop's amplifier and sensor lags and its computation delay, noise.
io::SimBackendConfig paper_rig_sim_config(const model::RotorDescription& rotor, double noise_rms_m = 0.0,
                                          std::uint64_t seed = 1);

/// Run request: schema/rig_request.schema.json. `stop` (optional) ends the
/// run early at a tick boundary (the daemon's abort); the result then says
/// "stopped": true.
nlohmann::json run_rig(const nlohmann::json& request, const std::atomic<bool>* stop = nullptr);

}  // namespace amb::codec
