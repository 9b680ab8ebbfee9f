# The layering rule (DESIGN.md section 8, docs/ARCHITECTURE.md):
#  - nothing under rt/ (the real-time layer) or numerics/ includes nlohmann-json,
#    Boost (Asio/Beast), SQLite or valijson;
#  - numerics/ does no I/O: no sockets, files or streams, and of rt/io only the
#    simulated rig (the campaigns drive a rig through campaign::RigDriver).
file(GLOB_RECURSE files ${SRC}/rt/*.hpp ${SRC}/rt/*.cpp ${SRC}/numerics/*.hpp ${SRC}/numerics/*.cpp)
set(bad "")
list(LENGTH files n)
foreach(f ${files})
  file(STRINGS ${f} lines REGEX "#include *[<\"](nlohmann|boost|sqlite3|valijson)")
  if(lines)
    list(APPEND bad "${f}: ${lines}")
  endif()
  if(f MATCHES "/numerics/")
    file(STRINGS ${f} io REGEX "#include *[<\"](fstream|iostream|cstdio|stdio.h|sys/socket.h|netinet/|arpa/|unistd.h|rt/io/udp)")
    if(io)
      list(APPEND bad "${f} (numerics do no I/O): ${io}")
    endif()
  endif()
endforeach()
if(n LESS 50)
  message(FATAL_ERROR "layering: only ${n} files found under ${SRC}/rt and ${SRC}/numerics")
endif()
if(bad)
  message(FATAL_ERROR "layering violated:\n${bad}")
endif()
message(STATUS "layering ok: ${n} files of rt/ and numerics/ checked")
