// The controller of the AMB rotor, as designed, checked, stored and run: the
// typed content of a controller file (schema/controller.schema.json; the JSON
// codec is app/codec/design_commands.hpp), and the two things made from it:
//  - its LTI model y -> v (controller_realization), which the checks and the
//    activation close loops with;
//  - the RT controller the 10 kHz loop runs (rt_controller), in the loop's
//    channel order and the RT sign convention.
//
// Sign convention: a Controller maps sensor displacement y [m] to v, and the
// current command is u = -v [A] (design convention, numerics/design/checks.hpp).
// The RT controller outputs the current itself, so rt_controller negates the
// state-space part's C and D; the RT PID (rt/control/pid.hpp) runs the
// recursion of design::pid_realization on e = -y, which is the same negation.
//
// Channels: the design orders a plane's sensors [AMB 1, AMB 2]; the loop's
// channels are [A x, A y, B x, B y] (plane_to_loop_layout).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rt/control/controller.hpp"
#include "rt/core/types.hpp"
#include "numerics/design/pid.hpp"

namespace amb::design::rotor {

/// Per-AMB PID (x and y alike) plus an optional discrete state-space part in
/// parallel with it, all y [m] -> v, u = -v [A].
struct Controller {
  std::string name;
  std::string kind;  ///< "pid" | "state-space" | "pid+lqg" (as in the file)
  double ts_s = 1e-4;
  std::vector<PidAxis> pid;  ///< one per AMB (one entry: every AMB alike)
  std::optional<DiscreteStateSpace> state_space;  ///< one plane (2 x 2) or the loop's 4 channels
  std::string plant_hash;  ///< which plant it was designed and checked for (empty: unknown)
};

/// The controller's LTI model y -> v (PID and state space in parallel), for
/// `channels` sensor channels (the PID list is repeated if shorter). Throws
/// ConfigError("/controller/state_space") when the state space does not map
/// `channels` sensors to as many currents.
DiscreteStateSpace controller_realization(const Controller& c, Eigen::Index channels);

/// The loop's channel order is [A x, A y, B x, B y]; the design's per-plane
/// controllers map [sensor 1, sensor 2] of one plane. This lays a plane
/// controller out on both planes (x: channels 0, 2; y: 1, 3).
DiscreteStateSpace plane_to_loop_layout(const DiscreteStateSpace& plane);

/// The RT controller (PID per AMB, optional state space per plane in
/// parallel, output limits from the PID's), u = -v. id is the controller id
/// reported in telemetry. Throws ConfigError for a controller of another
/// shape (not two AMBs, a state space of the wrong size).
std::unique_ptr<control::Controller> rt_controller(const Controller& c, std::uint32_t id);

/// The same controller without its state-space part (kind "pid"): the loop's
/// safe controller under a PID + LQG.
Controller pid_part(const Controller& c);

}  // namespace amb::design::rotor
