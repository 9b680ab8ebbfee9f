// SQLite storage: one connection, one writer.
//
// Why one connection behind a mutex: the daemon's write rate is small (a run
// point, a progress event, a heartbeat: tens per second) and SQLite allows a
// single writer anyway; serialising every statement through one mutex makes
// "each point in its own transaction" trivially true and leaves no
// SQLITE_BUSY paths to test. Reads are short indexed lookups and share it.
//
// Durability (DESIGN.md section 4): WAL journal, synchronous=FULL (a commit
// is on disk when sqlite3_step returns), foreign_keys=ON, busy_timeout for
// the `ambd token create` process that may write while the daemon runs.
// Migrations are the embedded migrations/NNNN_*.sql files, applied in order
// at open, each in one transaction with PRAGMA user_version = NNNN; a newer
// user_version than the binary knows is refused (SchemaTooNew).
//
// Rows come back as JSON objects (column name -> value; BLOB columns as
// Blob) because every consumer turns them into JSON anyway.
#pragma once

#include <sqlite3.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace amb::daemon {

class StorageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SchemaTooNew : public StorageError {
 public:
  using StorageError::StorageError;
};

using Blob = std::vector<std::uint8_t>;
using SqlValue = std::variant<std::nullptr_t, std::int64_t, double, std::string, Blob>;

/// One result row: JSON object of the non-BLOB columns, and BLOB columns by name.
struct Row {
  nlohmann::json values = nlohmann::json::object();
  std::vector<std::pair<std::string, Blob>> blobs;
  [[nodiscard]] const Blob* blob(const std::string& name) const {
    for (const auto& [k, b] : blobs)
      if (k == name) return &b;
    return nullptr;
  }
};

class Database {
 public:
  /// Opens (creating) `path`, sets the pragmas, applies migrations.
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  /// Executes one statement; returns sqlite3_last_insert_rowid.
  std::int64_t exec(const std::string& sql, const std::vector<SqlValue>& params = {});
  /// Number of rows changed by one statement.
  int exec_changes(const std::string& sql, const std::vector<SqlValue>& params = {});
  std::vector<Row> query(const std::string& sql, const std::vector<SqlValue>& params = {});
  /// BEGIN IMMEDIATE ... COMMIT around fn (ROLLBACK when it throws).
  void transaction(const std::function<void()>& fn);

  /// After close(), every call throws StorageError (late writers from runs
  /// still finishing during shutdown are refused, not written half-way).
  void close();
  /// Lock-free (GET /health asks it and must not wait behind a write in progress).
  [[nodiscard]] bool is_open() const noexcept { return open_.load(std::memory_order_acquire); }

  [[nodiscard]] int user_version();
  [[nodiscard]] std::string integrity_check();
  /// Highest migration number embedded in this binary.
  static int known_schema_version();
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  void migrate();
  std::int64_t exec_locked(const std::string& sql, const std::vector<SqlValue>& params, int* changes);
  std::vector<Row> query_locked(const std::string& sql, const std::vector<SqlValue>& params);

  std::string path_;
  sqlite3* db_ = nullptr;
  std::atomic<bool> open_{false};
  mutable std::recursive_mutex mutex_;
};

/// ISO 8601 UTC with milliseconds, "2024-05-01T12:00:00.123Z".
std::string utc_now();

}  // namespace amb::daemon
