# The real-time layer: what runs on or feeds the 10 kHz thread (core types,
# control, bridge, plant, loop, io). No JSON, no network, no database here
# (tests/layering.cmake); the numerics beside it are numerics/.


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

