// The network edge of ambd: one io_context, a listener, HTTP/1.1 sessions
// and WebSocket sessions (Boost.Beast), all in net/http_server.cpp, the only
// translation unit that includes Beast (it is slow to compile; this header
// keeps it out of everything else behind a pimpl).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "daemon/api/router.hpp"

namespace amb::daemon {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0: any free port (see HttpServer::port())
  int io_threads = 2;          ///< threads running the io_context
  int handler_threads = 4;     ///< threads running handlers (they may compute for a while)
};

class HttpServer {
 public:
  /// Binds and listens (throws std::system_error when it cannot).
  HttpServer(const ServerOptions& options, const Router& router, Services& services);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  /// Serves until SIGINT / SIGTERM or stop(); returns when every io and
  /// handler thread has finished.
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amb::daemon
