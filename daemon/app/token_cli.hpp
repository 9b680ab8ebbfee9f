// `ambd token ...`: bearer tokens on the database, without a running daemon
// (SQLite's busy_timeout lets it write while one runs).
//   ambd token create --role viewer|operator [--db FILE]   prints the token once (stdout), its id on stderr
//   ambd token list [--db FILE]                            id, role, created, last used, revoked; never a secret
//   ambd token revoke ID [--db FILE]                       the token is refused from then on (401)
//   ambd token audit [--db FILE] [--limit N]               failed attempts, throttles, creations, revocations
#pragma once

namespace amb::daemon {

/// argv[1] is "token"; returns the process exit status.
int token_cli(int argc, char** argv);

}  // namespace amb::daemon
