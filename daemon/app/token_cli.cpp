#include "daemon/app/token_cli.hpp"

#include <sodium.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "daemon/storage/store.hpp"

namespace amb::daemon {

using nlohmann::json;

namespace {

struct TokenArgs {
  std::string command, role, db = "ambd.sqlite", id;
  int limit = 50;
};

int token_usage() {
  std::fputs(
      "usage: ambd token create --role viewer|operator [--db FILE]\n"
      "       ambd token list [--db FILE]\n"
      "       ambd token revoke ID [--db FILE]\n"
      "       ambd token audit [--db FILE] [--limit N]\n",
      stderr);
  return 2;
}

std::optional<TokenArgs> parse_token_args(int argc, char** argv) {
  if (argc < 3) return std::nullopt;
  TokenArgs t;
  t.command = argv[2];
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--role" && i + 1 < argc) t.role = argv[++i];
    else if (a == "--db" && i + 1 < argc) t.db = argv[++i];
    else if (a == "--limit" && i + 1 < argc) t.limit = std::stoi(argv[++i]);
    else if (t.command == "revoke" && t.id.empty() && a.find_first_not_of("0123456789") == std::string::npos && !a.empty())
      t.id = a;
    else return std::nullopt;
  }
  return t;
}

std::string text_or_dash(const json& v) { return v.is_string() ? v.get<std::string>() : "-"; }

int create(const TokenArgs& t) {
  if (t.role != "viewer" && t.role != "operator") {
    std::fputs("ambd token create: --role viewer|operator is required\n", stderr);
    return 2;
  }
  if (sodium_init() < 0) return 1;
  unsigned char raw[32];
  randombytes_buf(raw, sizeof raw);
  char hex[2 * sizeof raw + 1];
  sodium_bin2hex(hex, sizeof hex, raw, sizeof raw);
  const std::string token = std::string("amb_") + hex;
  Store store(t.db);
  const std::int64_t id = store.insert_token(hash_hex(token), t.role);
  store.insert_token_audit({"created", "cli", id, "", "", "", "role " + t.role});
  std::printf("%s\n", token.c_str());
  std::fprintf(stderr, "ambd token create: token %lld (%s); only its hash is stored, keep it now\n",
               static_cast<long long>(id), t.role.c_str());
  return 0;
}

int list(const TokenArgs& t) {
  Store store(t.db);
  std::printf("%-6s %-9s %-25s %-25s %s\n", "id", "role", "created", "last used", "revoked");
  std::optional<std::int64_t> cursor;
  do {
    const Page page = store.tokens(cursor, 500);
    for (const auto& k : page.items)
      std::printf("%-6lld %-9s %-25s %-25s %s\n", static_cast<long long>(k.at("id").get<std::int64_t>()),
                  k.at("role").get<std::string>().c_str(), text_or_dash(k.at("created_at")).c_str(),
                  text_or_dash(k.at("last_used_at")).c_str(), text_or_dash(k.at("revoked_at")).c_str());
    cursor = page.next_cursor;
  } while (cursor);
  return 0;
}

int revoke(const TokenArgs& t) {
  if (t.id.empty() || t.id.size() > 18) return token_usage();
  Store store(t.db);
  const std::int64_t id = std::stoll(t.id);
  const auto before = store.token_info(id);
  if (!before) {
    std::fprintf(stderr, "ambd token revoke: no token %lld\n", static_cast<long long>(id));
    return 1;
  }
  const auto after = store.revoke_token(id);
  if (!before->at("revoked").get<bool>()) store.insert_token_audit({"revoked", "cli", id, "", "", "", "ambd token revoke"});
  std::printf("token %lld (%s) revoked at %s\n", static_cast<long long>(id), after->at("role").get<std::string>().c_str(),
              text_or_dash(after->at("revoked_at")).c_str());
  return 0;
}

int audit(const TokenArgs& t) {
  Store store(t.db);
  const Page page = store.token_audit(std::nullopt, std::max(1, t.limit));
  for (const auto& a : page.items) std::printf("%s\n", a.dump().c_str());
  return 0;
}

}  // namespace

int token_cli(int argc, char** argv) {
  try {
    const auto args = parse_token_args(argc, argv);
    if (!args) return token_usage();
    if (args->command == "create") return create(*args);
    if (args->command == "list") return list(*args);
    if (args->command == "revoke") return revoke(*args);
    if (args->command == "audit") return audit(*args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd token: %s\n", e.what());
    return 1;
  }
  return token_usage();
}

}  // namespace amb::daemon
