# amb sweep FILE and amb run SHARD (issue 17): bad input exits 2 with the
# offending field's pointer; a small sweep writes one row a sample; a shard
# file appends its rows to its results file.
include(${SRC}/tests/cli_run_case.cmake)
file(MAKE_DIRECTORY ${WORK})
set(base "\"base\": {\"request\": {\"preset\": \"paper-rig\"}}")
set(kx "\"pointer\": \"/request/rotor/ambs/0/kx_n_m\", \"relative\": true")

function(expect_refused body field what)
  file(WRITE ${WORK}/bad.json "{${base}, ${body}}")
  amb_run(out err rc sweep ${WORK}/bad.json)
  if(NOT rc EQUAL 2)
    message(FATAL_ERROR "${what}: expected exit 2, got ${rc}\n${out}${err}")
  endif()
  expect_contains("${err}" "\"pointer\": \"${field}\"" "${what}")
  if(ARGC GREATER 3)
    expect_contains("${err}" "${ARGV3}" "${what}")
  endif()
endfunction()

set(mc "\"sampling\": {\"method\": \"monte-carlo\", \"samples\": 4}")
expect_refused("\"parameters\": [{\"pointer\": \"/request/rotor/ambs/0/kz_n_m\", \"distribution\": {\"type\": \"normal\", \"mean\": 1, \"std\": 0.1}}], ${mc}"
  "/parameters/0/pointer" "unknown pointer")
expect_refused("\"parameters\": [{${kx}, \"distribution\": {\"type\": \"normal\", \"mean\": 1, \"std\": -0.1}}], ${mc}"
  "/parameters/0/distribution/std" "negative standard deviation")
expect_refused("\"parameters\": [{${kx}, \"distribution\": {\"type\": \"normal\", \"mean\": 1, \"std\": 0.1}}], \"sampling\": {\"method\": \"monte-carlo\", \"samples\": 1000001}"
  "/sampling/samples" "more than 1e6 samples")
expect_refused("\"parameters\": [{\"pointer\": \"/request/rotor/name\", \"values\": [1, 2]}], \"sampling\": {\"method\": \"full-grid\"}"
  "/parameters/0/pointer" "grid over a non-numeric field" "not a number")

set(good "{${base}, \"parameters\": [{${kx}, \"distribution\": {\"type\": \"normal\", \"mean\": 1, \"std\": 0.05}}], ${mc}, \"seed\": 3}")
file(WRITE ${WORK}/good.json "${good}")
amb_run(out err rc sweep ${WORK}/good.json --rows ${WORK}/rows.jsonl --out ${WORK}/summary.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sweep: expected exit 0, got ${rc}\n${err}")
endif()
file(STRINGS ${WORK}/rows.jsonl rows)
list(LENGTH rows n)
file(READ ${WORK}/summary.json summary)
string(JSON summary_rows GET "${summary}" summary rows)
string(JSON complete GET "${summary}" summary complete)
if(NOT n EQUAL 4 OR NOT summary_rows EQUAL 4 OR NOT complete)
  message(FATAL_ERROR "sweep: expected 4 rows, got ${n} in the file and ${summary_rows} in the summary (complete: ${complete})")
endif()

# The same samples 2..3 as a shard through amb run: the same rows, bitwise.
file(REMOVE ${WORK}/shard_rows.jsonl)
string(JSON shard SET "${good}" shard "{\"first\": 2, \"count\": 2, \"results_file\": \"${WORK}/shard_rows.jsonl\"}")
file(WRITE ${WORK}/shard.json "{\"kind\": \"sweep\", \"params\": ${shard}}")
amb_run(out err rc run ${WORK}/shard.json)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "amb run shard: expected exit 0, got ${rc}\n${err}")
endif()
file(STRINGS ${WORK}/shard_rows.jsonl shard_rows)
list(SUBLIST rows 2 2 expected)
if(NOT "${shard_rows}" STREQUAL "${expected}")
  message(FATAL_ERROR "shard rows differ from the sweep's rows 2..3:\n${shard_rows}\n${expected}")
endif()
