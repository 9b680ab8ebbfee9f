// The daemon's records on top of Database: models, controllers, runs with
// their points, events and sample chunks, tokens and idempotency keys.
//
// Every function is one statement or one transaction, so the caller never
// holds a transaction open across work (a run function computing the next
// point must not keep the writer locked). JSON documents are stored as their
// canonical dump (nlohmann objects are key-sorted), which is also what the
// hashes in provenance are taken of.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/storage/database.hpp"

namespace amb::daemon {

/// BLAKE2b-256 (libsodium crypto_generichash), hex.
std::string hash_hex(const std::string& data);

struct Page {
  std::vector<nlohmann::json> items;
  std::optional<std::int64_t> next_cursor;  ///< pass back as ?cursor=
};

class Store {
 public:
  explicit Store(const std::string& path) : db_(path) {}

  Database& db() noexcept { return db_; }

  // models
  nlohmann::json insert_model(const std::string& name, const nlohmann::json& rotor);
  std::optional<nlohmann::json> model(std::int64_t id, bool with_rotor = true);
  Page models(std::optional<std::int64_t> cursor, int limit);

  // controllers
  nlohmann::json insert_controller(const std::string& name, const std::string& kind, const nlohmann::json& file,
                                   std::optional<std::int64_t> run_id);
  std::optional<nlohmann::json> controller(std::int64_t id, bool with_file = true);
  std::optional<nlohmann::json> controller_by_name(const std::string& name);
  Page controllers(std::optional<std::int64_t> cursor, int limit);

  // runs
  struct NewRun {
    std::string kind;
    nlohmann::json request, params, provenance;
    std::optional<std::int64_t> model_id, controller_id, frf_run_id;
    std::optional<std::int64_t> resumed_from_run_id = {};  ///< a resumed campaign: the run it continues
  };
  std::int64_t insert_run(const NewRun& r);
  std::optional<nlohmann::json> run(std::int64_t id);
  /// The request body the run was started with.
  std::optional<nlohmann::json> run_request(std::int64_t id);
  /// Raw stored result text, nullopt when none.
  std::optional<std::string> run_result(std::int64_t id);
  Page runs(std::optional<std::int64_t> cursor, int limit, const std::string& state_filter = {});
  /// running, started_at = last_heartbeat_at = now.
  void set_run_started(std::int64_t id);
  /// last_heartbeat_at = now for these runs (one statement).
  void set_heartbeat(const std::vector<std::int64_t>& ids);
  void set_run_progress(std::int64_t id, double done, double total, std::optional<double> eta_s);
  /// Final state, with the result (or error) and the controller made from it.
  void set_run_finished(std::int64_t id, const std::string& state, const std::optional<nlohmann::json>& result,
                        const std::optional<nlohmann::json>& error,
                        std::optional<std::int64_t> result_controller_id = std::nullopt);
  /// At start: runs left queued or running by a daemon that died ->
  /// interrupted, finished_at left empty (nobody saw them finish; their
  /// last_heartbeat_at says until when they ran), ETA cleared.
  int mark_interrupted();

  void insert_point(std::int64_t run_id, std::int64_t seq, const nlohmann::json& row);
  Page points(std::int64_t run_id, std::optional<std::int64_t> cursor, int limit);
  std::int64_t point_count(std::int64_t run_id);
  /// Every committed row of a run, in seq order.
  std::vector<nlohmann::json> all_points(std::int64_t run_id);
  void insert_event(std::int64_t run_id, const std::string& type, const nlohmann::json& data);
  std::int64_t event_count(std::int64_t run_id);

  void insert_sample_chunk(std::int64_t run_id, std::int64_t seq, int channels, int samples, double t0_s,
                           const std::vector<float>& data);
  struct SampleChunk {
    int channels = 0, samples = 0;
    double t0_s = 0;
    std::vector<float> data;
  };
  std::vector<SampleChunk> sample_chunks(std::int64_t run_id);

  // tokens (only their hashes are stored)
  std::int64_t insert_token(const std::string& token_hash, const std::string& role);
  /// The role of a token that is neither unknown nor revoked.
  std::optional<std::string> token_role(const std::string& token_hash);
  struct TokenRecord {
    std::int64_t id = 0;
    std::string role;
    bool revoked = false;
  };
  std::optional<TokenRecord> token(const std::string& token_hash);
  void touch_token(std::int64_t id);  ///< last_used_at = now
  /// {id, role, created_at, last_used_at, revoked_at, revoked}: never the hash.
  std::optional<nlohmann::json> token_info(std::int64_t id);
  Page tokens(std::optional<std::int64_t> cursor, int limit);
  /// Sets revoked_at once (a second revoke keeps the first time); nullopt: no such token.
  std::optional<nlohmann::json> revoke_token(std::int64_t id);
  struct TokenAudit {
    std::string outcome;  ///< unknown_token | revoked_token | throttled | created | revoked
    std::string remote;   ///< client address, or "cli"
    std::optional<std::int64_t> token_id;
    std::string fingerprint, method, path, detail;
  };
  void insert_token_audit(const TokenAudit& a);
  Page token_audit(std::optional<std::int64_t> cursor, int limit);

  // idempotency
  struct StoredResponse {
    std::string body_hash;
    int status = 0;
    std::string location, body;
  };
  std::optional<StoredResponse> idempotent(const std::string& key);
  /// false when the key was stored meanwhile (first writer wins).
  bool store_idempotent(const std::string& key, const StoredResponse& r);

  // the rig's event log (migrations/0002_rig_events.sql)
  struct RigEvent {
    std::string kind, severity = "info";  ///< severity: info | warning | alarm
    std::optional<double> speed_rpm;
    std::optional<std::int64_t> controller_id;
    std::string controller, cause;
    nlohmann::json detail = nlohmann::json::object();
  };
  /// Commits the event in its own statement; returns it as stored (with id and t).
  nlohmann::json insert_rig_event(const RigEvent& e);
  /// Newest first; `min_severity` "" (all), "warning" (warning + alarm) or "alarm".
  Page rig_events(std::optional<std::int64_t> cursor, int limit, const std::string& min_severity = {});

 private:
  Database db_;
  std::mutex controller_cache_mutex_;
  std::map<std::int64_t, nlohmann::json> controller_cache_;  // immutable rows, read with their file
};

}  // namespace amb::daemon
