// Status values of the real-time path.
//
// Nothing on the RT path throws (DESIGN.md §7); every step() and every I/O call
// returns one of these. kSaturated is informational (the step succeeded but an
// output was clipped); everything from kNonFinite on is an error the loop turns
// into a fault.
#pragma once

#include <cstdint>

namespace amb::control {

enum class StepStatus : std::uint8_t {
  kOk = 0,
  kSaturated,          ///< success, at least one output clipped to its limit
  kNonFinite,          ///< an input was NaN/Inf; outputs set to 0, state untouched
  kDimensionMismatch,  ///< input/output sizes differ from the configured ones
  kNotConfigured,      ///< called before configure
  kIoError,            ///< an I/O backend could not read or write
};

/// True for statuses that mean the step did not produce a valid output.
[[nodiscard]] constexpr bool is_error(StepStatus s) noexcept { return s >= StepStatus::kNonFinite; }

/// The more severe of two statuses (errors beat kSaturated beats kOk).
[[nodiscard]] constexpr StepStatus worst(StepStatus a, StepStatus b) noexcept { return a > b ? a : b; }

[[nodiscard]] constexpr const char* to_string(StepStatus s) noexcept {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kSaturated: return "saturated";
    case StepStatus::kNonFinite: return "non_finite";
    case StepStatus::kDimensionMismatch: return "dimension_mismatch";
    case StepStatus::kNotConfigured: return "not_configured";
    case StepStatus::kIoError: return "io_error";
  }
  return "unknown";
}

}  // namespace amb::control
