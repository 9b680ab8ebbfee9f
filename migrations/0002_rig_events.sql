-- ambd schema 2: the rig's event log -- every trip, swap, fallback, override,
-- refused activation, command and fault, with the time, the shaft speed and
-- the controller in charge when it happened. Append-only.
CREATE TABLE rig_events (
  id             INTEGER PRIMARY KEY,
  t              TEXT NOT NULL,
  kind           TEXT NOT NULL,
  severity       TEXT NOT NULL CHECK (severity IN ('info','warning','alarm')),
  speed_rpm      REAL,
  controller_id  INTEGER,
  controller     TEXT,
  cause          TEXT,
  detail         TEXT NOT NULL
);
CREATE INDEX rig_events_severity ON rig_events(severity, id);
