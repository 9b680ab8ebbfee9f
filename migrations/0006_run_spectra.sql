-- ambd schema 6: the full spectra of a run-up (issue 16's cascade), one row
-- per tracking block: its speed and time, the bin spacing and bins per side,
-- and the amplitudes [m] as one float32 BLOB (little-endian, planes amb1,
-- disk, amb2 one after the other, each k = -bins .. bins). Keyed (run, row
-- index) with INSERT OR IGNORE, like the points a block also writes.
CREATE TABLE run_spectra (
  run_id     INTEGER NOT NULL REFERENCES runs(id),
  row_index  INTEGER NOT NULL,
  t_s        REAL NOT NULL,
  speed_rpm  REAL NOT NULL,
  df_hz      REAL NOT NULL,
  bins       INTEGER NOT NULL,
  planes     INTEGER NOT NULL,
  data       BLOB NOT NULL,
  PRIMARY KEY (run_id, row_index)
) WITHOUT ROWID;
