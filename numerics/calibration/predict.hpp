// The model's value of each calibration measurement (calibration.hpp says
// what each kind means): one FEM assembly per call, one closed-loop Campbell
// sweep when any critical speed is measured, one design plant per FRF speed,
// one closed-loop unbalance solve per amplitude-ratio speed.
#pragma once

#include <vector>

#include "numerics/calibration/calibration.hpp"

namespace amb::calibration {

struct Prediction {
  bool available = false;
  cdouble value;  ///< scalar kinds: real part
};

/// Throws ConfigError (the measurement's field) for a measurement the model
/// cannot address at all (a channel, plane or position it lacks).
std::vector<Prediction> predict(const model::RotorDescription& rotor, const std::vector<Measurement>& measurements,
                                const Options& options);

/// The top of the closed-loop Campbell sweep: options.campbell_max_rpm, or
/// 1.25 x the highest measured critical speed.
double campbell_top_rpm(const std::vector<Measurement>& measurements, const Options& options);

/// The measured value of a measurement (scalar kinds: real part).
cdouble measured_value(const Measurement& m);

}  // namespace amb::calibration
