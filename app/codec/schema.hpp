// JSON Schema validation of every document that enters through the CLI or the
// daemon, against the schemas in schema/ (embedded at build time, see
// cmake/embed_schemas.cmake), with valijson.
//
// The first error is reported as amb::ConfigError with a JSON pointer to the
// offending field: for an unknown field the pointer names the field itself
// ("/sections/0/colour"), not only its parent object, so the message can say
// which key to remove.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace amb::codec {

/// Throws ConfigError(pointer, message) when `doc` does not satisfy the
/// schema `name` (file schema/<name>.schema.json). `pointer_prefix` is
/// prepended to the reported pointer (for documents nested in a request).
void validate_schema(const std::string& name, const nlohmann::json& doc,
                     const std::string& pointer_prefix = "");

/// Compiles every embedded schema now. The compiled schemas are cached under
/// one lock on first use; a daemon calls this at start so that no request
/// handler waits behind another one's compilation.
void precompile_schemas();

/// How many documents this process has validated against schema `name`
/// (tests count validations: a request that enters once is validated once).
std::uint64_t schema_validations(std::string_view name);

/// The raw text of an embedded schema; throws std::out_of_range if unknown.
std::string_view schema_text(const std::string& name);

/// Parse JSON text; a syntax error becomes ConfigError("", "invalid JSON at
/// byte N: ...").
nlohmann::json parse_json(std::string_view text);

}  // namespace amb::codec
