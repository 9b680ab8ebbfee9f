# The campaigns through the CLI: a short FRF campaign, validation of its
# result, a run-up, the paper end to end on a short campaign, and bad
# parameters refused with a JSON pointer before anything runs.
include(${SRC}/tests/cli_run_case.cmake)
file(MAKE_DIRECTORY ${WORK})

amb_run(out err rc frf --preset paper-rig --frequencies 2:600:6 --rig-kx-scale 1.12 --rig-ki-scale 0.93
        --rig-delay-s 0.00015 --out ${WORK}/frf.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "frf failed (${rc}): ${err}")
endif()
file(READ ${WORK}/frf.json frf)
string(JSON n LENGTH "${frf}" frequencies_hz)
string(JSON rows LENGTH "${frf}" G_re 0)
if(NOT n EQUAL 6 OR NOT rows EQUAL 4)
  message(FATAL_ERROR "frf result: ${n} frequencies, ${rows} rows")
endif()

amb_run(out err rc validate --preset paper-rig --measured ${WORK}/frf.json --out ${WORK}/val.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "validate failed (${rc}): ${err}")
endif()
file(READ ${WORK}/val.json val)
string(JSON delay GET "${val}" loop computation_delay_samples)
if(delay LESS 1.4 OR delay GREATER 1.6)
  message(FATAL_ERROR "validated delay ${delay} samples, truth 1.5")
endif()

amb_run(out err rc runup --preset paper-rig --max-rpm 3000 --accel-rpm-s 3000 --out ${WORK}/runup.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "runup failed (${rc}): ${err}")
endif()
file(READ ${WORK}/runup.json ru)
string(JSON planes LENGTH "${ru}" table3 rows)
if(NOT planes EQUAL 3)
  message(FATAL_ERROR "Table 3 has ${planes} planes")
endif()

# The unbalance anywhere on the shaft: the AMB rotors' residual unbalance beside the disk's.
amb_run(out err rc runup --preset paper-rig --max-rpm 2000 --accel-rpm-s 4000 --unbalance 0.3:2e-6
        --unbalance 0.11:1e-5 --unbalance 0.49:1e-5:180 --out ${WORK}/runup_list.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "runup with an unbalance list failed (${rc}): ${err}")
endif()
file(READ ${WORK}/runup_list.json rl)
string(JSON nu LENGTH "${rl}" unbalance)
string(JSON z1 GET "${rl}" unbalance 1 position_m)
string(JSON ph2 GET "${rl}" unbalance 2 phase_deg)
if(NOT nu EQUAL 3 OR NOT z1 MATCHES "^0\\.11(0*)$" OR NOT ph2 MATCHES "^180(\\.0*)?$")
  message(FATAL_ERROR "runup unbalance list: ${nu} entries, AMB 1 at ${z1} m, AMB 2 phase ${ph2} deg")
endif()

amb_run(out err rc paper --frequencies 0.9:721:12 --csv ${WORK}/table3.csv --out ${WORK}/paper.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "paper failed (${rc}): ${err}")
endif()
file(STRINGS ${WORK}/table3.csv lines)
list(LENGTH lines nl)
if(NOT nl EQUAL 10)
  message(FATAL_ERROR "Table 3 CSV: ${nl} lines, expected header + 3 controllers x 3 planes")
endif()

# Refused before running, with the pointer to the field.
function(expect_refused pointer)
  amb_run(out err rc ${ARGN})
  if(NOT rc EQUAL 2 OR NOT err MATCHES "\"pointer\": \"${pointer}\"")
    message(FATAL_ERROR "${ARGN}: expected exit 2 with pointer ${pointer}, got ${rc}: ${err}")
  endif()
endfunction()
# --frequencies is a grid ({"frequencies": {start_hz, stop_hz, count}}): the one validation where the
# request enters (the kind's prepare, as in ambd) names its stop_hz. Before issue 13 the CLI skipped the
# cross-field check and the campaign's own check named /frequencies_hz/1, a field the request did not have.
expect_refused("/frequencies/stop_hz" frf --frequencies 100:5000:2)
file(WRITE ${WORK}/paper_bad_pid.json "{\"preset\": \"paper-rig\", \"pid\": [{\"kp\": 8000, \"ki\": 0, \"kd\": 10, \"derivative_cutoff_hz\": 4000}]}")
expect_refused("/pid/0/derivative_cutoff_hz" paper --request ${WORK}/paper_bad_pid.json)
expect_refused("/unbalance/0/position_m" runup --preset paper-rig --unbalance 0.7:1e-5)
expect_refused("/unbalance_kg_m" runup --preset paper-rig --unbalance 0.3:1e-5 --unbalance-kgm 1e-5)
file(WRITE ${WORK}/short.json "{\"preset\": \"paper-rig\", \"frequencies_hz\": [10], \"record_samples\": 1000}")
expect_refused("/record_samples" frf --request ${WORK}/short.json)
expect_refused("/max_rpm" runup --preset paper-rig --max-rpm 12000)
file(WRITE ${WORK}/bad_controller.json "{\"kind\": \"fuzzy\"}")
expect_refused("/controller/kind" runup --preset paper-rig --controller ${WORK}/bad_controller.json)
