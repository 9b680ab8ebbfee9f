// `amb rig`: run the 10 kHz loop against the simulated rig (or the UDP
// backend) for a given time, as fast as possible (virtual clock) or in real
// time, and report the statistics: ticks, overruns, wake latency and compute
// time percentiles, the scheduling policy obtained, the lifecycle and fault,
// and the displacements seen. The same wiring (controller file -> RT
// controller in the loop's channel order, backend from configuration) is what
// the daemon's rig uses.
#pragma once

#include <nlohmann/json.hpp>
#include <atomic>
#include <memory>

#include "rt/control/controller.hpp"
#include "rt/io/sim_backend.hpp"
#include "app/codec/design_commands.hpp"

namespace amb::codec {

/// The loop's channel order is [A x, A y, B x, B y]; the design's per-plane
/// controllers map [sensor 1, sensor 2] of one plane. This lays a plane
/// controller out on both planes (x: channels 0, 2; y: 1, 3).
DiscreteStateSpace plane_to_loop_layout(const DiscreteStateSpace& plane);

/// An RT controller from a controller file (PID per AMB, optional state
/// space per plane in parallel), output limits from the PID's. id is the
/// controller id reported in telemetry.
std::unique_ptr<control::Controller> rt_controller(const ControllerFile& file, std::uint32_t id);

/// The simulated rig that plays the paper rig's hardware: the rotor, the
/// digital loop's amplifier and sensor lags and its computation delay, noise.
io::SimBackendConfig paper_rig_sim_config(const model::RotorDescription& rotor, double noise_rms_m = 0.0,
                                          std::uint64_t seed = 1);

/// Run request: schema/rig_request.schema.json. `stop` (optional) ends the
/// run early at a tick boundary (the daemon's abort); the result then says
/// "stopped": true.
nlohmann::json run_rig(const nlohmann::json& request, const std::atomic<bool>* stop = nullptr);

}  // namespace amb::codec
