# Numerical core and real-time layer. No JSON, no network, no database here,
# except rt/tools (the CLI and its JSON codecs), which sits on top.


amb_module(amb_core rt/core)
get_target_property(_t amb_core TYPE)
if(_t STREQUAL "INTERFACE_LIBRARY")
  target_link_libraries(amb_core INTERFACE Eigen3::Eigen)
else()
  target_link_libraries(amb_core PUBLIC Eigen3::Eigen)
endif()

# amb_link(target deps...): PUBLIC or INTERFACE depending on the target kind.
function(amb_link target)
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    target_link_libraries(${target} INTERFACE ${ARGN})
  else()
    target_link_libraries(${target} PUBLIC ${ARGN})
  endif()
endfunction()

amb_module(amb_model rt/model)
amb_link(amb_model amb_core)

amb_module(amb_design rt/design)
amb_link(amb_design amb_core ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} gfortran)

# Rotor-specific design (digital-loop plant, PID defaults, closed-loop
# Campbell) on top of the generic design library and the model.
amb_module(amb_rotor_design rt/design/rotor)
amb_link(amb_rotor_design amb_design amb_model)

amb_module(amb_bridge rt/bridge)
amb_link(amb_bridge amb_core)

amb_module(amb_control rt/control)
amb_link(amb_control amb_core)

amb_module(amb_plant rt/plant)
amb_link(amb_plant amb_model amb_design SUNDIALS::cvode SUNDIALS::nvecserial
  SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense)

amb_module(amb_loop rt/loop)
amb_link(amb_loop amb_control amb_plant amb_bridge Threads::Threads)

amb_module(amb_io rt/io)
amb_link(amb_io amb_loop)

# Identification: excitation signals, sine fit, G = Y U^+, model validation fit.
amb_module(amb_ident rt/ident)
amb_link(amb_ident amb_core)

# Campaigns: FRF, run-up, step test on the rig loop (simulated rig as fast as possible).
amb_module(amb_campaign rt/campaign)
amb_link(amb_campaign amb_ident amb_io amb_rotor_design)

# --- above this line: no JSON. rt/tools adds the JSON codecs and the CLI. ---
file(GLOB _codec_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/rt/tools/codec/*.cpp)
add_library(amb_codec STATIC ${_codec_srcs} ${CMAKE_BINARY_DIR}/generated/schemas.cpp)
target_include_directories(amb_codec PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_include_directories(amb_codec SYSTEM PUBLIC ${VALIJSON_INCLUDE_DIR})
target_link_libraries(amb_codec PUBLIC amb_model amb_rotor_design amb_io amb_campaign nlohmann_json::nlohmann_json
  PRIVATE amb_warnings)

# Schemas are embedded at build time so the binaries need no data files.
file(GLOB _schemas CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/*.schema.json)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/generated/schemas.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_BINARY_DIR}/generated/schemas.cpp
          -DSCHEMA_DIR=${PROJECT_SOURCE_DIR}/schema -P ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  DEPENDS ${_schemas} ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  COMMENT "Embedding JSON schemas")

add_executable(amb ${PROJECT_SOURCE_DIR}/rt/tools/amb_cli.cpp)
target_link_libraries(amb PRIVATE amb_codec amb_warnings)


# The rig peer: plays the rig over UDP on loopback (tests, demos, DSP stand-in).
add_executable(amb_rig_peer ${PROJECT_SOURCE_DIR}/rt/tools/amb_rig_peer.cpp)
target_link_libraries(amb_rig_peer PRIVATE amb_codec amb_warnings)
