-- ambd schema 4: run records that stay true after a crash, and resumed runs.
-- Touches only the runs table (its own new columns), so it applies the same
-- whatever schemas 2 and 3 added.
--
-- last_heartbeat_at: the last time the daemon running the run said it was
-- alive (at start, then every heartbeat, 100 ms). A run the daemon left
-- behind (kill -9, power loss) becomes interrupted at the next start with
-- finished_at NULL -- nobody saw it finish -- and this column says until when
-- it was known to run.
-- resumed_from_run_id: a run that continues an interrupted FRF campaign
-- (POST /api/v1/runs/{id}/resume) keeps the points that run committed.
ALTER TABLE runs ADD COLUMN last_heartbeat_at TEXT;
ALTER TABLE runs ADD COLUMN resumed_from_run_id INTEGER REFERENCES runs(id);
CREATE INDEX runs_resumed_from ON runs(resumed_from_run_id);

-- Runs interrupted under schema 1 got the restart time as finished_at and
-- kept their last ETA: their last sign of life is their newest event.
UPDATE runs SET last_heartbeat_at = (SELECT max(e.t) FROM run_events e WHERE e.run_id = runs.id)
  WHERE state = 'interrupted';
UPDATE runs SET finished_at = NULL, eta_s = NULL WHERE state = 'interrupted';
