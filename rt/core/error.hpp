// Errors of the numerical core.
//
// Configuration and user errors are exceptions that name the offending field
// with a JSON-pointer-like path ("/shaft/sections/2/outer_diameter_m"), so the
// CLI and the daemon can turn them into RFC 9457 problem details without
// guessing. Numerical failures (a solver that did not converge, a singular
// pencil) are NumericError. Nothing on the real-time path throws: it returns
// error values instead (see rt/control).
#pragma once

#include <stdexcept>
#include <string>

namespace amb {

/// Bad input: a value out of range, a missing or unknown field, inconsistent
/// dimensions. `field()` is a JSON pointer into the input document ("" when the
/// error concerns the whole document).
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string field, const std::string& message)
      : std::invalid_argument(field.empty() ? message : field + ": " + message),
        field_(std::move(field)),
        detail_(message) {}
  [[nodiscard]] const std::string& field() const noexcept { return field_; }
  [[nodiscard]] const std::string& detail() const noexcept { return detail_; }

 private:
  std::string field_;
  std::string detail_;
};

/// A numerical routine failed (no convergence, singular problem, a SLICOT or
/// LAPACK INFO code). The message says which routine and what INFO means.
class NumericError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace amb
