# The application layer (DESIGN.md section 8): typed services that ambd and
# the CLI call, and the RigProfile that says which rig runs. Policy lives
# here ("may this controller run now?"), judged on the running profile.
add_library(amb_app STATIC rig_profile.cpp activation.cpp)
target_include_directories(amb_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amb_app PUBLIC amb_codec PRIVATE amb_warnings)

# The JSON codecs of the application's structs (from_json/to_json beside each)
# and the schemas they validate against, embedded at build time.
file(GLOB _codec_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/codec/*.cpp)
add_library(amb_codec STATIC ${_codec_srcs} ${CMAKE_BINARY_DIR}/generated/schemas.cpp)
target_include_directories(amb_codec PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_include_directories(amb_codec SYSTEM PUBLIC ${VALIJSON_INCLUDE_DIR})
target_link_libraries(amb_codec PUBLIC amb_model amb_rotor_design amb_calibration amb_io amb_campaign amb_sweep nlohmann_json::nlohmann_json
  PRIVATE amb_warnings)

# Schemas are embedded at build time so the binaries need no data files.
file(GLOB _schemas CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/*.schema.json)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/generated/schemas.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_BINARY_DIR}/generated/schemas.cpp
          -DSCHEMA_DIR=${PROJECT_SOURCE_DIR}/schema -P ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  DEPENDS ${_schemas} ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  COMMENT "Embedding JSON schemas")

