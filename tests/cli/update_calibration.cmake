# `amb update` as a lab runs it: a request file with operating data; the
# result names what the data cannot determine; bad input is problem+json, exit 2.
include(${SRC}/tests/cli_run_case.cmake)
file(MAKE_DIRECTORY ${WORK})

# Two sleeves, one natural frequency: undetermined, said so.
file(WRITE ${WORK}/under.json [=[
{"preset": "paper-rig",
 "parameters": [{"path": "/sleeves/0/effective_diameter_m"}, {"path": "/sleeves/1/effective_diameter_m"}],
 "measured": [{"mode": 1, "freq_hz": 76.0, "sigma": 0.5}]}
]=])
amb_run(out err rc update --request ${WORK}/under.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "update failed (${rc}): ${err}")
endif()
string(JSON n LENGTH "${out}" update identifiability undetermined_parameters)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "expected both sleeves undetermined, got ${n}: ${out}")
endif()

# An amplitude ratio at a plane the rotor does not have: exit 2 with the pointer.
file(WRITE ${WORK}/bad.json [=[
{"preset": "paper-rig",
 "parameters": [{"path": "/ambs/1/sensor_position_m", "lower": 0.42, "upper": 0.46}],
 "measurements": [{"kind": "amplitude_ratio", "speed_rpm": 4700, "plane": "hub", "reference_plane": 0, "ratio": 2}]}
]=])
amb_run(out err rc update --request ${WORK}/bad.json)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "expected exit 2, got ${rc}: ${err}")
endif()
expect_contains("${err}" "/measurements/0/plane" "problem+json pointer")
