find_package(benchmark REQUIRED)
# Every benchmark program of the project, in one target: amb_bench.
#   build/bench/amb_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
file(GLOB _bench CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(_bench)
  add_executable(amb_bench ${_bench})
  target_link_libraries(amb_bench PRIVATE amb_codec amb_campaign amb_model amb_design amb_rotor_design amb_loop
    benchmark::benchmark benchmark::benchmark_main amb_warnings)
endif()
