-- ambd schema 3: token lifecycle and the audit of token use.
-- Independent of 0002 (rig events) and 0004 (runs): it only adds to `tokens`
-- (from 0001) and creates its own table, so the three apply in any merge.
--   last_used_at  written on a successful use, at most once a minute per token
--   revoked_at    set once by `ambd token revoke ID` or POST /tokens/{id}/revoke;
--                 a revoked token is refused like an unknown one (401)
-- token_audit: failed attempts (unknown or revoked token), the start of a
-- throttle for a client address, and tokens created and revoked. The token
-- itself is never stored: `fingerprint` is the first 12 hex digits of the
-- BLAKE2b hash of what was presented (tells one stale token retried from
-- many different guesses).
ALTER TABLE tokens ADD COLUMN last_used_at TEXT;
ALTER TABLE tokens ADD COLUMN revoked_at TEXT;

CREATE TABLE token_audit (
  id           INTEGER PRIMARY KEY,
  t            TEXT NOT NULL,
  outcome      TEXT NOT NULL CHECK (outcome IN ('unknown_token','revoked_token','throttled','created','revoked')),
  remote       TEXT NOT NULL,
  token_id     INTEGER REFERENCES tokens(id),
  fingerprint  TEXT,
  method       TEXT,
  path         TEXT,
  detail       TEXT
);
