# Bearing coefficients tabulated against frequency through the CLI (issue 15):
# Campbell reads them at the rotor speed by default, at each mode's own
# frequency with --coefficients-at mode-frequency (and says how each
# converged), and a bad table is exit 2 with a pointer to the entry.
include(${SRC}/tests/cli_run_case.cmake)
file(MAKE_DIRECTORY ${WORK})

set(rotor "{\"materials\": [{\"name\": \"steel\", \"density_kg_m3\": 7850, \"youngs_modulus_pa\": 2.1e11, \"poisson_ratio\": 0.3}],
  \"sections\": [{\"length_m\": 0.5, \"outer_diameter_m\": 0.02, \"material\": \"steel\", \"elements\": 6}],
  \"bearings\": [
    {\"position_m\": 0.0, \"frequency_rpm\": [0, 6000, 12000], \"kxx\": [1e6, 2e6, 3e6], \"kyy\": [1e6, 2e6, 3e6], \"cxx\": 50, \"cyy\": 50},
    {\"position_m\": 0.5, \"frequency_rpm\": [0, 6000, 12000], \"kxx\": [1e6, 2e6, 3e6], \"kyy\": [1e6, 2e6, 3e6], \"cxx\": 50, \"cyy\": 50}]}")
file(WRITE ${WORK}/rotor.json "${rotor}")

amb_run(out err rc campbell --rotor ${WORK}/rotor.json --speeds 0:10000:3 --branches 2)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "campbell on a tabulated rotor failed (${rc}): ${err}")
endif()
string(JSON at GET "${out}" coefficients evaluated_at)
string(JSON fdep GET "${out}" coefficients frequency_dependent)
if(NOT at STREQUAL "rotor-speed" OR NOT fdep)
  message(FATAL_ERROR "expected rotor-speed evaluation of a frequency-dependent rotor, got ${at} ${fdep}")
endif()
string(JSON f_speed GET "${out}" campbell branches 0 freq_hz 2)

amb_run(out err rc campbell --rotor ${WORK}/rotor.json --speeds 0:10000:3 --branches 2 --coefficients-at mode-frequency)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "campbell --coefficients-at mode-frequency failed (${rc}): ${err}")
endif()
string(JSON nc GET "${out}" coefficients not_converged)
string(JSON it GET "${out}" campbell branches 0 coefficient_iterations 2)
string(JSON f_mode GET "${out}" campbell branches 0 freq_hz 2)
if(NOT nc EQUAL 0 OR it LESS 2)
  message(FATAL_ERROR "fixed point: expected every mode converged after >= 2 iterations, got ${nc} not converged, ${it} iterations")
endif()
# At 10,000 rpm the first branch (~147 Hz, i.e. 8,800 rpm) reads softer bearings at its own frequency.
if(NOT f_mode LESS f_speed)
  message(FATAL_ERROR "mode-frequency evaluation should lower the first branch at 10,000 rpm: ${f_mode} vs ${f_speed}")
endif()

string(JSON bad SET "${rotor}" bearings 0 frequency_rpm "[0, 12000, 6000]")
file(WRITE ${WORK}/bad.json "${bad}")
amb_run(out err rc campbell --rotor ${WORK}/bad.json --speeds 0:10000:3 --branches 2)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "non-ascending table: expected exit 2, got ${rc}\n${out}${err}")
endif()
expect_contains("${err}" "\"pointer\": \"/rotor/bearings/0/frequency_rpm/2\"" "non-ascending table")
