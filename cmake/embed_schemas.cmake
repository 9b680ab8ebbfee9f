# Writes OUT: a C++ file defining amb::embedded_schema(name) for every
# SCHEMA_DIR/*.schema.json, so that schema/ stays the single source of truth.
file(GLOB schemas ${SCHEMA_DIR}/*.schema.json)
list(SORT schemas)
set(body "// Generated from schema/ by cmake/embed_schemas.cmake. Do not edit.\n#include <string_view>\n#include <map>\n#include <string>\nnamespace amb {\nconst std::map<std::string, std::string_view>& embedded_schemas() {\n  static const std::map<std::string, std::string_view> m = {\n")
foreach(s ${schemas})
  get_filename_component(n ${s} NAME)
  string(REPLACE ".schema.json" "" n ${n})
  file(READ ${s} content)
  string(APPEND body "    {\"${n}\", R\"amb_schema(${content})amb_schema\"},\n")
endforeach()
string(APPEND body "  };\n  return m;\n}\n}  // namespace amb\n")
file(WRITE ${OUT}.tmp "${body}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
