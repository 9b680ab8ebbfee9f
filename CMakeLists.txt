cmake_minimum_required(VERSION 3.25)
project(amb_rig VERSION 0.1.0 LANGUAGES C CXX Fortran)

# The layering rule of docs/ARCHITECTURE.md: rt/ (the real-time layer) and
# numerics/ link only Eigen, SLICOT/LAPACK and SUNDIALS. JSON lives in app/
# (codecs), cli/ and daemon/; Asio/Beast and SQLite only in daemon/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(AMB_WERROR "Treat warnings in project code as errors" ON)
option(AMB_BUILD_TESTS "Build the test suite" ON)
option(AMB_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(LAPACK REQUIRED)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_path(VALIJSON_INCLUDE_DIR valijson/validator.hpp REQUIRED)
find_package(Threads REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunlinsoldense sunmatrixdense)
# daemon/ only: Asio/Beast (header-only), SQLite, libsodium.
find_package(Boost 1.81 REQUIRED)
find_package(SQLite3 REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

# Project-wide warning flags, applied per target via amb_project_target().
add_library(amb_warnings INTERFACE)
target_compile_options(amb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  # GCC 12 false positives in libstdc++ string code (GCC PR 105329, 105651).
  -Wno-restrict -Wno-array-bounds -Wno-stringop-overflow
  $<$<BOOL:${AMB_WERROR}>:-Werror>)

# A project library from every .cpp of a folder (CONFIGURE_DEPENDS: new files
# are picked up on the next build without editing this file).
function(amb_module name dir)
  file(GLOB _srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${dir}/*.cpp)
  if(_srcs)
    add_library(${name} STATIC ${_srcs})
    target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE amb_warnings)
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
  endif()
endfunction()

add_subdirectory(rt)
add_subdirectory(numerics)
add_subdirectory(app)
add_subdirectory(cli)
option(AMB_BUILD_DAEMON "Build the supervisory daemon ambd" ON)
if(AMB_BUILD_DAEMON)
  add_subdirectory(daemon)
endif()
if(AMB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AMB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
