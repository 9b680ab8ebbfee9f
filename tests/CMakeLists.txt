find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per source folder: tests/unit/<path>/*_test.cpp mirrors
# <path>/ of the source tree (numerics/model/fem.hpp <-> tests/unit/numerics/model/fem_test.cpp).
function(amb_unit_tests name dir)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${dir}/*_test.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(${name} ${_srcs})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main amb_warnings)
  target_compile_definitions(${name} PRIVATE AMB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AMB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

# Counting allocator (replaces operator new/delete and malloc) for the
# "the RT path never allocates" tests; an OBJECT library so the replacement
# is always linked in, whatever the link order.
add_library(amb_test_support INTERFACE)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/support/counting_allocator.cpp)
  add_library(amb_test_support_obj OBJECT support/counting_allocator.cpp)
  target_link_libraries(amb_test_support_obj PRIVATE amb_warnings)
  target_sources(amb_test_support INTERFACE $<TARGET_OBJECTS:amb_test_support_obj>)
  target_include_directories(amb_test_support INTERFACE ${PROJECT_SOURCE_DIR})
endif()

amb_unit_tests(test_core rt/core amb_core)
amb_unit_tests(test_model numerics/model amb_model)
amb_unit_tests(test_design numerics/design amb_design)
amb_unit_tests(test_rotor_design numerics/design/rotor amb_rotor_design)
amb_unit_tests(test_calibration numerics/calibration amb_calibration)
amb_unit_tests(test_bridge rt/bridge amb_bridge amb_test_support)
amb_unit_tests(test_control rt/control amb_control amb_test_support)
amb_unit_tests(test_plant rt/plant amb_plant amb_test_support)
amb_unit_tests(test_loop rt/loop amb_loop amb_test_support)
amb_unit_tests(test_io rt/io amb_io amb_test_support)
amb_unit_tests(test_ident numerics/ident amb_ident)
amb_unit_tests(test_sweep numerics/sweep amb_sweep)
amb_unit_tests(test_campaign numerics/campaign amb_campaign amb_codec amb_test_support)
amb_unit_tests(test_codec app/codec amb_codec)
amb_unit_tests(test_app app amb_app)

# The CLI, end to end: each case runs the real binary on a JSON file.
file(GLOB _cli_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(c ${_cli_cases})
  get_filename_component(n ${c} NAME_WE)
  add_test(NAME cli.${n} COMMAND ${CMAKE_COMMAND} -DAMB=$<TARGET_FILE:amb>
    -DSRC=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_${n} -P ${c})
  set_tests_properties(cli.${n} PROPERTIES LABELS cli)
endforeach()

# Layering: rt/ and numerics/ include no JSON, network or database code, and
# numerics/ no I/O.
add_test(NAME layering.core_has_no_json_or_net COMMAND ${CMAKE_COMMAND}
  -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)

# Style: no function over 120 lines and no file over 600 in the C++ sources
# (tests, schemas and vendored code excepted). Strict since issue 13 left none:
# an offender fails the suite.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME style.function_and_file_length
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/style/function_and_file_length.py
            ${PROJECT_SOURCE_DIR})
  set_tests_properties(style.function_and_file_length PROPERTIES LABELS style ENVIRONMENT AMB_STYLE_STRICT=1)
endif()

# ---------------------------------------------------------------------------
# ambd (daemon/): handler unit tests without sockets, integration tests against
# a real ambd on a loopback port, the kill -9 crash-safety loop, and the fuzz
# targets' ctest hook (AMB_FUZZ=1; see tests/fuzz/run.sh).
if(TARGET ambd)
amb_unit_tests(test_daemon daemon amb_daemon_core amb_daemon_net)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME daemon.integration
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_integration_test.py
            --ambd $<TARGET_FILE:ambd> --amb $<TARGET_FILE:amb>)
  set_tests_properties(daemon.integration PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME daemon.crash_safety
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_crash_test.py
            --ambd $<TARGET_FILE:ambd> --loops 20)
  set_tests_properties(daemon.crash_safety PROPERTIES LABELS integration TIMEOUT 300)
  # Safe supervision of a spinning rotor (issue 12): activation on the running
  # rig, the trial window, stop, load, recovery. AMB_SAFETY_FULL=1: full counts.
  add_test(NAME daemon.safety
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_safety_test.py
            --ambd $<TARGET_FILE:ambd> --amb $<TARGET_FILE:amb>)
  set_tests_properties(daemon.safety PROPERTIES LABELS integration TIMEOUT 900 RUN_SERIAL TRUE)
  # Hardware (--io udp, a rig peer on loopback): the activation checks judge the rotor of --rig-model.
  add_test(NAME daemon.udp_profile
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_udp_profile_test.py
            --ambd $<TARGET_FILE:ambd> --rig-peer $<TARGET_FILE:amb_rig_peer>)
  set_tests_properties(daemon.udp_profile PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME daemon.live_campaigns
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_live_campaign_test.py
            --ambd $<TARGET_FILE:ambd>)
  set_tests_properties(daemon.live_campaigns PROPERTIES LABELS integration TIMEOUT 300)
  # Control before computation: rig commands and /health under Campbell load and CPU hogs (timings
  # in its output); serial, as it loads every core on purpose.
  add_test(NAME daemon.control_lanes
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/ambd_control_lane_test.py
            --ambd $<TARGET_FILE:ambd>)
  set_tests_properties(daemon.control_lanes PROPERTIES LABELS integration TIMEOUT 600 RUN_SERIAL TRUE)
  # The lab script's Table 3 equals the CLI's end-to-end command's (issue: ship it).
  add_test(NAME examples.lab_script
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/lab_script_test.py
            --ambd $<TARGET_FILE:ambd> --amb $<TARGET_FILE:amb>)
  set_tests_properties(examples.lab_script PROPERTIES LABELS integration TIMEOUT 600)
  # README.md's curl block, run as pasted against a fresh ambd (issue 12: it did not run).
  add_test(NAME examples.readme_curl
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/readme_curl_test.py
            --ambd $<TARGET_FILE:ambd>)
  set_tests_properties(examples.readme_curl PROPERTIES LABELS integration TIMEOUT 900)
endif()
# The dashboard in Debian's chromium (playwright-core) against a real ambd.
# Issue 17: a sweep on a real single-node Slurm cluster (munged, slurmctld,
# slurmd started by the script as root; Debian slurm-wlm + munge, .ci/deps.sh):
# rows bitwise equal to the local executor's, one task cancelled mid-way and
# resubmitted. Fails, saying why, when the cluster cannot start.
add_test(NAME slurm.sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_cluster.sh $<TARGET_FILE:amb>)
set_tests_properties(slurm.sweep PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)

add_test(NAME browser.dashboard COMMAND ${CMAKE_COMMAND} -E env AMB_AMBD=$<TARGET_FILE:ambd>
  bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh)
set_tests_properties(browser.dashboard PROPERTIES LABELS browser TIMEOUT 900 RUN_SERIAL TRUE)
add_test(NAME daemon.fuzz COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh --ctest)
set_tests_properties(daemon.fuzz PROPERTIES LABELS fuzz TIMEOUT 900 SKIP_RETURN_CODE 77)
endif()  # TARGET ambd
