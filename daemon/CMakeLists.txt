# ambd, the supervisory daemon. Two libraries so that Beast stays in one
# translation unit (it is slow to compile):
#   amb_daemon_core  storage, auth, runs, live rig, stream hub, router and
#                    handlers: no Beast, unit-tested without sockets;
#   amb_daemon_net   daemon/net/http_server.cpp: listener, HTTP and WebSocket
#                    sessions on one io_context (the only Beast TU), and the
#                    handler lanes (net/work_lane.cpp, no Beast).
set(_gen ${CMAKE_BINARY_DIR}/generated/daemon)
file(GLOB _migrations CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql)
string(REPLACE ";" "|" _migrations_arg "${_migrations}")
add_custom_command(OUTPUT ${_gen}/migrations.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${_gen}/migrations.cpp -DFUNC=embedded_migrations
          "-DFILES=${_migrations_arg}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${_migrations} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding SQL migrations"
  VERBATIM)  # the file list is '|'-separated: without VERBATIM the shell reads a pipe
add_custom_command(OUTPUT ${_gen}/openapi.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${_gen}/openapi.cpp -DFUNC=embedded_openapi
          -DFILES=${PROJECT_SOURCE_DIR}/schema/openapi.json -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/schema/openapi.json ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the OpenAPI document")

file(GLOB _core_srcs CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/rig/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/runs/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/storage/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/stream/*.cpp)
add_library(amb_daemon_core STATIC ${_core_srcs} ${_gen}/migrations.cpp ${_gen}/openapi.cpp)
target_include_directories(amb_daemon_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amb_daemon_core PUBLIC amb_app amb_codec SQLite::SQLite3 PkgConfig::SODIUM Threads::Threads
  PRIVATE amb_warnings)
target_compile_definitions(amb_daemon_core PUBLIC AMB_VERSION="${PROJECT_VERSION}"
  AMB_DEFAULT_WEB_DIR="${PROJECT_SOURCE_DIR}/web")

add_library(amb_daemon_net STATIC ${CMAKE_CURRENT_SOURCE_DIR}/net/http_server.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/net/work_lane.cpp)
target_link_libraries(amb_daemon_net PUBLIC amb_daemon_core Boost::headers PRIVATE amb_warnings)
target_compile_definitions(amb_daemon_net PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW BOOST_ASIO_NO_DEPRECATED)

add_executable(ambd ${CMAKE_CURRENT_SOURCE_DIR}/app/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/app/token_cli.cpp)
target_link_libraries(ambd PRIVATE amb_daemon_net amb_warnings)
