#include "daemon/api/csv.hpp"

#include <map>

namespace amb::daemon {

using nlohmann::json;

namespace {

void flatten(const json& v, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  if (v.is_object()) {
    if (v.empty() && !prefix.empty()) out.emplace_back(prefix, "");
    for (const auto& [k, x] : v.items()) flatten(x, prefix.empty() ? k : prefix + "." + k, out);
  } else if (v.is_array()) {
    if (v.empty() && !prefix.empty()) out.emplace_back(prefix, "");
    for (std::size_t i = 0; i < v.size(); ++i)
      flatten(v[i], prefix.empty() ? std::to_string(i) : prefix + "." + std::to_string(i), out);
  } else if (v.is_string()) {
    out.emplace_back(prefix.empty() ? "value" : prefix, v.get<std::string>());
  } else if (v.is_null()) {
    out.emplace_back(prefix.empty() ? "value" : prefix, "");
  } else {
    out.emplace_back(prefix.empty() ? "value" : prefix, v.dump());
  }
}

bool array_of_objects(const json& v) {
  if (!v.is_array() || v.empty()) return false;
  for (const auto& x : v)
    if (!x.is_object()) return false;
  return true;
}

bool array_of_numbers(const json& v) {
  if (!v.is_array() || v.empty()) return false;
  for (const auto& x : v)
    if (!x.is_number()) return false;
  return true;
}

}  // namespace

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string rows_to_csv(const std::vector<json>& rows) {
  std::vector<std::string> columns;
  std::map<std::string, std::size_t> index;
  std::vector<std::vector<std::pair<std::string, std::string>>> flat;
  for (const auto& r : rows) {
    flat.emplace_back();
    flatten(r, "", flat.back());
    for (const auto& [k, v] : flat.back())
      if (index.emplace(k, columns.size()).second) columns.push_back(k);
  }
  std::string out;
  for (std::size_t c = 0; c < columns.size(); ++c) out += (c ? "," : "") + csv_field(columns[c]);
  out += "\n";
  for (const auto& f : flat) {
    std::vector<std::string> cells(columns.size());
    for (const auto& [k, v] : f) cells[index.at(k)] = v;
    for (std::size_t c = 0; c < cells.size(); ++c) out += (c ? "," : "") + csv_field(cells[c]);
    out += "\n";
  }
  return out;
}

std::string result_to_csv(const json& result) {
  if (array_of_objects(result)) return rows_to_csv(std::vector<json>(result.begin(), result.end()));
  if (result.is_object()) {
    const json* best = nullptr;
    for (const auto& [k, v] : result.items())
      if (array_of_objects(v) && (best == nullptr || v.size() > best->size())) best = &v;
    if (best != nullptr) return rows_to_csv(std::vector<json>(best->begin(), best->end()));
    // Column form: group numeric arrays by length, take the longest length.
    std::map<std::size_t, std::vector<std::string>> by_len;
    for (const auto& [k, v] : result.items())
      if (array_of_numbers(v)) by_len[v.size()].push_back(k);
    if (!by_len.empty()) {
      const auto& [n, keys] = *by_len.rbegin();
      std::string out;
      for (std::size_t c = 0; c < keys.size(); ++c) out += (c ? "," : "") + csv_field(keys[c]);
      out += "\n";
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t c = 0; c < keys.size(); ++c) out += (c ? "," : "") + result.at(keys[c])[i].dump();
        out += "\n";
      }
      return out;
    }
  }
  return rows_to_csv({result});
}

}  // namespace amb::daemon
