// The network edge of ambd: one io_context, a listener, HTTP/1.1 sessions
// and WebSocket sessions (Boost.Beast), all in net/http_server.cpp, the only
// translation unit that includes Beast (it is slow to compile; this header
// keeps it out of everything else behind a pimpl).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "daemon/api/router.hpp"

namespace amb::daemon {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0: any free port (see HttpServer::port())
  int io_threads = 2;          ///< threads running the io_context (parsing, writing, WebSocket)
  int control_threads = 3;     ///< control lane: rig commands and state, swaps, health, small reads
  int handler_threads = 2;     ///< compute lane: models, modes, Campbell, run starts, results
  std::size_t compute_queue = 16;  ///< compute requests waiting at most (more: 503 + Retry-After)
  double compute_timeout_s = 30;   ///< a compute request that waited longer is answered 503, not computed
  int compute_nice = 5;            ///< nice increment of the compute lane's threads
  int control_nice = -5;           ///< nice increment of the io and control threads (where permitted)
  std::size_t header_limit = 16 * 1024;  ///< request line + headers (beyond: 431, or 414 for the line)
  std::size_t target_limit = 8 * 1024;   ///< request target (beyond: 414)
  /// Host names (beyond loopback and the bind address) and exact origins a
  /// browser may use (daemon/api/edge_policy.hpp).
  std::vector<std::string> allowed_hosts, allowed_origins;
};

class HttpServer {
 public:
  /// Binds and listens (throws std::system_error when it cannot).
  HttpServer(const ServerOptions& options, const Router& router, Services& services);
  /// When a handler was still computing at the end of run(), the server's
  /// state is left allocated for it (see handlers_ended()).
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  /// Serves until SIGINT / SIGTERM or stop(); returns when every io thread
  /// has finished and the handler lanes have stopped (running handlers get
  /// a few seconds to finish).
  void run();
  void stop();
  /// False when run() returned with a handler still computing (a Campbell
  /// sweep cannot be interrupted): the caller must not tear down the
  /// services it uses, and should leave with _Exit once its state is safe.
  [[nodiscard]] bool handlers_ended() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amb::daemon
