# The application layer (DESIGN.md section 8): typed services that ambd and
# the CLI call, and the RigProfile that says which rig runs. Policy lives
# here ("may this controller run now?"), judged on the running profile.
add_library(amb_app STATIC rig_profile.cpp activation.cpp)
target_include_directories(amb_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amb_app PUBLIC amb_codec PRIVATE amb_warnings)
