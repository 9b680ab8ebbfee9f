-- ambd schema 1: models, controllers, runs and their rows, tokens, idempotency keys.
-- JSON documents are stored as TEXT (canonical nlohmann dump); timestamps are
-- ISO 8601 UTC strings; bulk samples are little-endian float32 BLOB chunks.
CREATE TABLE models (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  created_at  TEXT NOT NULL,
  rotor       TEXT NOT NULL,
  hash        TEXT NOT NULL
);

CREATE TABLE runs (
  id             INTEGER PRIMARY KEY,
  kind           TEXT NOT NULL,
  state          TEXT NOT NULL CHECK (state IN ('queued','running','completed','aborted','failed','interrupted')),
  request        TEXT NOT NULL,
  params         TEXT NOT NULL,
  model_id       INTEGER REFERENCES models(id),
  controller_id  INTEGER REFERENCES controllers(id),
  frf_run_id     INTEGER REFERENCES runs(id),
  result_controller_id INTEGER REFERENCES controllers(id),
  created_at     TEXT NOT NULL,
  started_at     TEXT,
  finished_at    TEXT,
  progress_done  REAL NOT NULL DEFAULT 0,
  progress_total REAL NOT NULL DEFAULT 0,
  eta_s          REAL,
  provenance     TEXT NOT NULL,
  result         TEXT,
  error          TEXT
);
CREATE INDEX runs_state ON runs(state);

CREATE TABLE controllers (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  kind        TEXT NOT NULL,
  created_at  TEXT NOT NULL,
  run_id      INTEGER REFERENCES runs(id),
  file        TEXT NOT NULL,
  hash        TEXT NOT NULL
);

CREATE TABLE run_events (
  id       INTEGER PRIMARY KEY,
  run_id   INTEGER NOT NULL REFERENCES runs(id),
  t        TEXT NOT NULL,
  type     TEXT NOT NULL,
  data     TEXT NOT NULL
);
CREATE INDEX run_events_run ON run_events(run_id, id);

CREATE TABLE run_points (
  run_id  INTEGER NOT NULL REFERENCES runs(id),
  seq     INTEGER NOT NULL,
  row     TEXT NOT NULL,
  PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;

CREATE TABLE sample_chunks (
  run_id    INTEGER NOT NULL REFERENCES runs(id),
  seq       INTEGER NOT NULL,
  channels  INTEGER NOT NULL,
  samples   INTEGER NOT NULL,
  t0_s      REAL NOT NULL,
  data      BLOB NOT NULL,
  PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;

CREATE TABLE tokens (
  id          INTEGER PRIMARY KEY,
  hash        TEXT NOT NULL UNIQUE,
  role        TEXT NOT NULL CHECK (role IN ('viewer','operator')),
  created_at  TEXT NOT NULL
);

CREATE TABLE idempotency_keys (
  key         TEXT PRIMARY KEY,
  body_hash   TEXT NOT NULL,
  status      INTEGER NOT NULL,
  location    TEXT,
  body        TEXT NOT NULL,
  created_at  TEXT NOT NULL
);
