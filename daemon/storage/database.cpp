#include "daemon/storage/database.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <string_view>

namespace amb::daemon {

const std::map<std::string, std::string_view>& embedded_migrations();

namespace {

[[noreturn]] void fail(sqlite3* db, const std::string& what) {
  throw StorageError(what + ": " + (db ? sqlite3_errmsg(db) : "no connection"));
}

struct Statement {
  sqlite3_stmt* s = nullptr;
  ~Statement() { sqlite3_finalize(s); }
};

void bind_all(sqlite3* db, sqlite3_stmt* s, const std::vector<SqlValue>& params) {
  for (std::size_t i = 0; i < params.size(); ++i) {
    const int k = static_cast<int>(i) + 1;
    int rc = SQLITE_OK;
    const auto& p = params[i];
    if (std::holds_alternative<std::nullptr_t>(p)) rc = sqlite3_bind_null(s, k);
    else if (const auto* v = std::get_if<std::int64_t>(&p)) rc = sqlite3_bind_int64(s, k, *v);
    else if (const auto* d = std::get_if<double>(&p)) rc = sqlite3_bind_double(s, k, *d);
    else if (const auto* t = std::get_if<std::string>(&p))
      rc = sqlite3_bind_text(s, k, t->data(), static_cast<int>(t->size()), SQLITE_TRANSIENT);
    else if (const auto* b = std::get_if<Blob>(&p))
      rc = sqlite3_bind_blob(s, k, b->data(), static_cast<int>(b->size()), SQLITE_TRANSIENT);
    if (rc != SQLITE_OK) fail(db, "bind");
  }
}

}  // namespace

std::string utc_now() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const std::time_t t = system_clock::to_time_t(now);
  const auto ms = duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

int Database::known_schema_version() {
  int v = 0;
  for (const auto& [name, sql] : embedded_migrations()) v = std::max(v, std::stoi(name.substr(0, 4)));
  return v;
}

Database::Database(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StorageError("cannot open database " + path + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec("PRAGMA foreign_keys=ON");
  migrate();
  open_.store(true, std::memory_order_release);
}

Database::~Database() { close(); }

void Database::close() {
  std::lock_guard lock(mutex_);
  open_.store(false, std::memory_order_release);
  if (db_ != nullptr) sqlite3_close_v2(db_);
  db_ = nullptr;
}


void Database::migrate() {
  const int have = user_version();
  const int known = known_schema_version();
  if (have > known)
    throw SchemaTooNew("database " + path_ + " has schema version " + std::to_string(have) +
                       ", newer than this ambd knows (" + std::to_string(known) + "); refusing to open it");
  for (const auto& [name, sql] : embedded_migrations()) {  // std::map: in file-name order
    const int v = std::stoi(name.substr(0, 4));
    if (v <= have) continue;
    transaction([&] {
      char* err = nullptr;
      if (sqlite3_exec(db_, std::string(sql).c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
        const std::string m = err ? err : "?";
        sqlite3_free(err);
        throw StorageError("migration " + name + ": " + m);
      }
      exec("PRAGMA user_version = " + std::to_string(v));
    });
  }
}

int Database::user_version() {
  auto rows = query("PRAGMA user_version");
  return rows.empty() ? 0 : rows.front().values.begin()->get<int>();
}

std::string Database::integrity_check() {
  auto rows = query("PRAGMA integrity_check");
  return rows.empty() ? "" : rows.front().values.begin()->get<std::string>();
}

std::int64_t Database::exec(const std::string& sql, const std::vector<SqlValue>& params) {
  std::lock_guard lock(mutex_);
  return exec_locked(sql, params, nullptr);
}

int Database::exec_changes(const std::string& sql, const std::vector<SqlValue>& params) {
  std::lock_guard lock(mutex_);
  int changes = 0;
  exec_locked(sql, params, &changes);
  return changes;
}

std::int64_t Database::exec_locked(const std::string& sql, const std::vector<SqlValue>& params, int* changes) {
  if (db_ == nullptr) throw StorageError("database closed");
  Statement st;
  if (sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &st.s, nullptr) != SQLITE_OK)
    fail(db_, "prepare '" + sql + "'");
  bind_all(db_, st.s, params);
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
  }
  if (rc != SQLITE_DONE) fail(db_, "step '" + sql.substr(0, 60) + "'");
  if (changes) *changes = sqlite3_changes(db_);
  return sqlite3_last_insert_rowid(db_);
}

std::vector<Row> Database::query(const std::string& sql, const std::vector<SqlValue>& params) {
  std::lock_guard lock(mutex_);
  return query_locked(sql, params);
}

std::vector<Row> Database::query_locked(const std::string& sql, const std::vector<SqlValue>& params) {
  if (db_ == nullptr) throw StorageError("database closed");
  Statement st;
  if (sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &st.s, nullptr) != SQLITE_OK)
    fail(db_, "prepare '" + sql + "'");
  bind_all(db_, st.s, params);
  std::vector<Row> out;
  int rc;
  const int n = sqlite3_column_count(st.s);
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
    Row r;
    for (int c = 0; c < n; ++c) {
      const std::string name = sqlite3_column_name(st.s, c);
      switch (sqlite3_column_type(st.s, c)) {
        case SQLITE_INTEGER: r.values[name] = static_cast<std::int64_t>(sqlite3_column_int64(st.s, c)); break;
        case SQLITE_FLOAT: r.values[name] = sqlite3_column_double(st.s, c); break;
        case SQLITE_TEXT:
          r.values[name] = std::string(reinterpret_cast<const char*>(sqlite3_column_text(st.s, c)),
                                       static_cast<std::size_t>(sqlite3_column_bytes(st.s, c)));
          break;
        case SQLITE_BLOB: {
          const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.s, c));
          r.blobs.emplace_back(name, Blob(p, p + sqlite3_column_bytes(st.s, c)));
          break;
        }
        default: r.values[name] = nullptr;
      }
    }
    out.push_back(std::move(r));
  }
  if (rc != SQLITE_DONE) fail(db_, "step '" + sql.substr(0, 60) + "'");
  return out;
}

void Database::transaction(const std::function<void()>& fn) {
  std::lock_guard lock(mutex_);
  exec_locked("BEGIN IMMEDIATE", {}, nullptr);
  try {
    fn();
    exec_locked("COMMIT", {}, nullptr);
  } catch (...) {
    if (db_ != nullptr) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

}  // namespace amb::daemon
