-- ambd schema 5: one row per sweep sample (issue 17). The key is (run, sample
-- index), so importing a Slurm task's results file twice -- a resubmitted
-- task, a restarted import -- adds nothing (INSERT OR IGNORE). The row as the
-- sample wrote it is kept whole in `row` (bitwise what every executor
-- writes); parameters, figures, zone and stable are its parts for queries.
CREATE TABLE sweep_samples (
  run_id       INTEGER NOT NULL REFERENCES runs(id),
  sample_index INTEGER NOT NULL,
  seed         INTEGER NOT NULL,
  parameters   TEXT NOT NULL,
  figures      TEXT,
  zone         TEXT,
  stable       INTEGER,
  error        TEXT,
  row          TEXT NOT NULL,
  PRIMARY KEY (run_id, sample_index)
) WITHOUT ROWID;
