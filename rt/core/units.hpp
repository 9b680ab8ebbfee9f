// Unit constants and conversions of the numerical core.
//
// SI throughout (rad/s for speeds); rpm appears only at the edges (requests,
// reports, speed tables configured in rpm), and converts here, in one place,
// so that every layer rounds a speed the same way. Header-only and free of
// Eigen, so that light headers (numerics/ident/sine_fit.hpp) can use it.
#pragma once

namespace amb {

constexpr double kPi = 3.14159265358979323846;

/// rad/s per rpm (2 pi / 60), rounded once. rpm -> rad/s multiplies by it and
/// rad/s -> rpm divides by it (the forms the speed tables and the campaigns
/// have always used, so converting here changes no result of theirs); a round
/// trip agrees to within an ulp, not always exactly.
constexpr double kRadSPerRpm = 2.0 * kPi / 60.0;
[[nodiscard]] constexpr double rpm_to_rad_s(double rpm) noexcept { return rpm * kRadSPerRpm; }
[[nodiscard]] constexpr double rad_s_to_rpm(double omega_rad_s) noexcept { return omega_rad_s / kRadSPerRpm; }

}  // namespace amb
