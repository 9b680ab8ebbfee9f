#include "daemon/storage/sweep_samples.hpp"

namespace amb::daemon {

using nlohmann::json;

namespace {

SqlValue text_or_null(const json& row, const char* key) {
  if (!row.contains(key)) return nullptr;
  const json& v = row.at(key);
  return v.is_string() ? SqlValue(v.get<std::string>()) : SqlValue(v.dump());
}

SqlValue flag_or_null(const json& row, const char* key) {
  if (!row.contains(key)) return nullptr;
  return std::int64_t{row.at(key).get<bool>() ? 1 : 0};
}

}  // namespace

bool insert_sweep_sample(Database& db, std::int64_t run_id, const json& row) {
  return db.exec_changes(
             "INSERT OR IGNORE INTO sweep_samples(run_id, sample_index, seed, parameters, figures, zone, stable, error, row) "
             "VALUES (?,?,?,?,?,?,?,?,?)",
             {run_id, row.at("sample_index").get<std::int64_t>(), row.at("seed").get<std::int64_t>(),
              row.at("parameters").dump(), text_or_null(row, "figures"), text_or_null(row, "zone"), flag_or_null(row, "stable"),
              text_or_null(row, "error"), row.dump()}) > 0;
}

std::int64_t sweep_sample_count(Database& db, std::int64_t run_id) {
  return db.query("SELECT count(*) AS n FROM sweep_samples WHERE run_id = ?", {run_id})
      .front()
      .values.at("n")
      .get<std::int64_t>();
}

std::vector<json> sweep_samples(Database& db, std::int64_t run_id) {
  std::vector<json> rows;
  for (const auto& r : db.query("SELECT row FROM sweep_samples WHERE run_id = ? ORDER BY sample_index", {run_id}))
    rows.push_back(json::parse(r.values.at("row").get<std::string>()));
  return rows;
}

}  // namespace amb::daemon
