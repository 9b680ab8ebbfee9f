# The command-line edges: amb (every model, design and campaign command on a
# JSON file) and amb_rig_peer (plays the rig over UDP). JSON is decoded and
# validated here, once, and the services in app/ get structs.

add_executable(amb amb_cli.cpp)
target_link_libraries(amb PRIVATE amb_codec amb_warnings)


# The rig peer: plays the rig over UDP on loopback (tests, demos, DSP stand-in).
add_executable(amb_rig_peer amb_rig_peer.cpp)
target_link_libraries(amb_rig_peer PRIVATE amb_codec amb_warnings)
