// The paper rig: a Bently Nevada RK4 rotor kit modified with two AMBs (paper
// section 5, Fig. 1 and Fig. 11). What the paper states is used as stated:
// a steel shaft 10 mm in diameter (radius 5 mm) and 600 mm long, one mid-span
// disk, two AMB rotor sleeves, a flexible coupling to the drive motor, and
// built-in capacitive sensors beside each actuator. Everything else is an
// assumption, documented in docs/PAPER_RIG.md with its reason, and the
// impulse-test frequencies of Table 1 (75, 251, 376, 611 Hz) are matched by
// model updating (numerics/model/updating.hpp) of the sleeves' effective bending
// diameter and the disk, as the paper did (section 2.2).
#pragma once

#include <vector>

#include "numerics/model/rotor.hpp"
#include "numerics/model/updating.hpp"

namespace amb::model {

/// The nominal (not yet updated) paper-rig description.
RotorDescription paper_rig_nominal();

/// The paper's Table 1 impulse-test frequencies, free-free bending modes 1-4.
std::vector<MeasuredFrequency> paper_impulse_test();

/// The parameters the paper's impulse test is used to fit: the effective
/// bending diameter of each AMB sleeve, and the disk's mass and diametral
/// inertia (the RK4 disk's exact size is not given in the paper).
std::vector<UpdateParameter> paper_update_parameters();

/// The paper rig after model updating against paper_impulse_test(). The
/// updated values are stored in the preset (so the preset does not run an
/// optimisation on every load); a test re-runs the update from the nominal
/// description and checks it lands on these values.
RotorDescription paper_rig();

}  // namespace amb::model
