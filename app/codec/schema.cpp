#include "app/codec/schema.hpp"

#include <map>
#include <memory>
#include <mutex>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "rt/core/error.hpp"

namespace amb {
const std::map<std::string, std::string_view>& embedded_schemas();
}

namespace amb::codec {

std::string_view schema_text(const std::string& name) { return embedded_schemas().at(name); }

nlohmann::json parse_json(std::string_view text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError("", "invalid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range for a number like 1e999: still the client's input.
    throw ConfigError("", std::string("invalid JSON: ") + e.what());
  }
}

namespace {

const valijson::Schema& compiled(const std::string& name) {
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<valijson::Schema>> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  const nlohmann::json doc = nlohmann::json::parse(schema_text(name));
  auto schema = std::make_unique<valijson::Schema>();
  valijson::SchemaParser parser;
  valijson::adapters::NlohmannJsonAdapter adapter(doc);
  parser.populateSchema(adapter, *schema);
  return *cache.emplace(name, std::move(schema)).first->second;
}

std::string escape_pointer(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string pointer_of(const std::vector<std::string>& context) {
  std::string p;
  for (const auto& c : context) {
    if (c == "<root>") continue;
    std::string s = c;
    if (s.size() >= 2 && s.front() == '[' && s.back() == ']') s = s.substr(1, s.size() - 2);
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
    p += "/" + escape_pointer(s);
  }
  return p;
}

std::mutex g_count_mutex;
std::map<std::string, std::uint64_t, std::less<>> g_counts;

}  // namespace

void precompile_schemas() {
  for (const auto& [name, text] : embedded_schemas()) {
    if (text.find("\"$schema\"") == std::string_view::npos) continue;  // not a JSON Schema (openapi.json)
    compiled(name);
  }
}

std::uint64_t schema_validations(std::string_view name) {
  std::lock_guard lock(g_count_mutex);
  const auto it = g_counts.find(name);
  return it == g_counts.end() ? 0 : it->second;
}

void validate_schema(const std::string& name, const nlohmann::json& doc, const std::string& prefix) {
  {
    std::lock_guard lock(g_count_mutex);
    ++g_counts[name];
  }
  const auto& schema = compiled(name);
  valijson::Validator validator;
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(doc);
  if (validator.validate(schema, adapter, &results)) return;
  // The deepest error is the most specific one.
  const valijson::ValidationResults::Error* best = nullptr;
  for (const auto& e : results)
    if (!best || e.context.size() > best->context.size()) best = &e;
  std::string pointer = pointer_of(best->context);
  std::string message = best->description;
  // Unknown properties: valijson names the property in quotes in the message.
  const std::string key = "could not be validated using 'properties' or 'additionalProperties'";
  if (message.find(key) != std::string::npos || message.find("additionalProperties") != std::string::npos) {
    const auto end = message.rfind('\'');
    const auto start = end == std::string::npos ? std::string::npos : message.rfind('\'', end - 1);
    if (start != std::string::npos && end > start + 1) {
      const std::string field = message.substr(start + 1, end - start - 1);
      if (field != "properties" && field != "additionalProperties") {
        pointer += "/" + escape_pointer(field);
        message = "unknown field '" + field + "'";
      }
    }
  }
  throw ConfigError(prefix + pointer, message);
}

}  // namespace amb::codec
