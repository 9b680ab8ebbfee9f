// Beast HTTP + WebSocket server of ambd (the shape of Beast's
// example/advanced/server and example/websocket/server/chat-multi).
//
// HTTP: each connection reads one request at a time (keep-alive), with a
// body limit (413 beyond it), turns it into the daemon's plain Request and
// runs the router on a separate handler pool, because some handlers compute
// (a stability check, a Campbell diagram) and the io threads must keep
// accepting and streaming meanwhile. The response is posted back to the
// connection's strand and written there.
//
// WebSocket /api/v1/stream: authenticated on the upgrade request. Each
// session is a StreamSink of the hub; everything it sends goes through its
// strand into its bounded WriteQueue (telemetry droppable, events not), and
// one async_write at a time drains it. Sequence numbers are assigned on the
// strand at enqueue, so they increase in the order the client receives.
#include "daemon/net/http_server.hpp"

#include <boost/asio/bind_executor.hpp>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <csignal>
#include <optional>
#include <thread>
#include <vector>

#include "daemon/stream/ws_protocol.hpp"

namespace amb::daemon {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

namespace {

class WsSession final : public StreamSink, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, Services& s) : ws_(std::move(socket)), services_(s) {}

  void run(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(64 * 1024);
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
  }

  void on_telemetry(const TelemetrySample& sample) override {
    net::post(ws_.get_executor(), [self = shared_from_this(), sample] {
      if (self->closed_) return;
      json j = telemetry_json(sample, self->queue_.dropped());
      j["seq"] = self->seq_ + 1;
      if (self->queue_.push_telemetry(j.dump(-1, ' ', false, json::error_handler_t::replace))) {
        ++self->seq_;
        self->do_write();
      }
    });
  }

  void on_event(const std::shared_ptr<const json>& ev) override {
    net::post(ws_.get_executor(), [self = shared_from_this(), ev] { self->send_event(*ev); });
  }

 private:
  void send_event(json j) {
    if (closed_) return;
    j["seq"] = ++seq_;
    queue_.push_event(j.dump(-1, ' ', false, json::error_handler_t::replace));
    do_write();
  }

  void on_accept(beast::error_code ec) {
    if (ec) return;
    services_.hub.add(shared_from_this());
    send_event({{"type", "hello"}, {"version", services_.options.version}});
    do_read();
  }

  void do_read() { ws_.async_read(buffer_, beast::bind_front_handler(&WsSession::on_read, shared_from_this())); }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {
      close();
      return;
    }
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    const ClientMessage m = parse_client_message(text);
    switch (m.type) {
      case ClientMessage::Type::kSubscribe:
        telemetry_hz = m.telemetry_hz;
        events = m.events;
        send_event({{"type", "subscribed"}, {"telemetry_hz", m.telemetry_hz}, {"events", m.events}});
        if (m.events) send_event({{"type", "rig_state"}, {"state", services_.rig.state()}});
        break;
      case ClientMessage::Type::kUnsubscribe:
        telemetry_hz = 0.0;
        events = false;
        send_event({{"type", "unsubscribed"}});
        break;
      case ClientMessage::Type::kPing: send_event({{"type", "pong"}}); break;
      case ClientMessage::Type::kInvalid: send_event({{"type", "error"}, {"detail", m.detail}}); break;
    }
    do_read();
  }

  void do_write() {
    if (writing_ || closed_ || queue_.empty()) return;
    if (queue_.overflowed()) {  // events are never dropped: a client this slow is let go instead
      close();
      ws_.async_close(websocket::close_code::policy_error, [self = shared_from_this()](beast::error_code) {});
      return;
    }
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(queue_.front()), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) {
      close();
      return;
    }
    queue_.pop();
    do_write();
  }

  void close() {
    closed_ = true;
    telemetry_hz = 0.0;
    events = false;
  }

  websocket::stream<beast::tcp_stream> ws_;
  Services& services_;
  beast::flat_buffer buffer_;
  WriteQueue queue_{32};
  std::uint64_t seq_ = 0;
  bool writing_ = false, closed_ = false;
};

Request to_request(const http::request<http::string_body>& in) {
  Request r;
  r.method = std::string(in.method_string());
  r.target = std::string(in.target());
  split_target(r.target, r.path, r.query);
  for (const auto& f : in) {
    std::string name(f.name_string());
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    r.headers[name] = std::string(f.value());
  }
  r.body = in.body();
  return r;
}

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, const Router& router, Services& s, net::thread_pool& pool)
      : stream_(std::move(socket)), router_(router), services_(s), pool_(pool) {}

  void run() { net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this())); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(services_.options.body_limit);
    stream_.expires_after(std::chrono::seconds(60));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec == http::error::body_limit) {
      send(problem_response(413, "Payload too large",
                            "the body limit is " + std::to_string(services_.options.body_limit) + " bytes"),
           false, 11);
      return;
    }
    if (ec) return;
    http::request<http::string_body> req = parser_->release();
    Request r = to_request(req);
    if (websocket::is_upgrade(req)) {
      if (r.path != "/api/v1/stream") {
        send(problem_response(404, "Not found", "the WebSocket endpoint is /api/v1/stream"), false, req.version());
        return;
      }
      Response err;
      if (!Router::authenticate(r, services_, err)) {
        send(err, false, req.version());
        return;
      }
      stream_.expires_never();
      std::make_shared<WsSession>(stream_.release_socket(), services_)->run(std::move(req));
      return;
    }
    const bool keep_alive = req.keep_alive();
    const unsigned version = req.version();
    const bool head = req.method() == http::verb::head;
    net::post(pool_, [self = shared_from_this(), r = std::move(r), keep_alive, version, head]() mutable {
      Response resp = self->router_.handle(r, self->services_);
      auto deliver = [self, keep_alive, version, head](Response out) {
        if (head) out.body.clear();
        net::post(self->stream_.get_executor(), [self, out = std::move(out), keep_alive, version]() mutable {
          self->send(out, keep_alive, version);
        });
      };
      if (resp.defer) {
        auto defer = std::move(resp.defer);
        defer(std::move(deliver));  // completes later, from the service's thread
        return;
      }
      deliver(std::move(resp));
    });
  }

  void send(const Response& resp, bool keep_alive, unsigned version) {
    auto msg = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(resp.status), version);
    msg->set(http::field::server, "ambd/" + services_.options.version);
    msg->set(http::field::content_type, resp.content_type);
    msg->set(http::field::cache_control, "no-store");
    for (const auto& [k, v] : resp.headers) msg->set(k, v);
    msg->keep_alive(keep_alive);
    msg->body() = resp.body;
    msg->prepare_payload();
    http::async_write(stream_, *msg, [self = shared_from_this(), msg, keep_alive](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (!keep_alive) {
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
        return;
      }
      self->do_read();
    });
  }

  beast::tcp_stream stream_;
  const Router& router_;
  Services& services_;
  net::thread_pool& pool_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

struct HttpServer::Impl {
  Impl(const ServerOptions& o, const Router& r, Services& s)
      : options(o), router(r), services(s), ioc(std::max(1, o.io_threads)),
        pool(static_cast<std::size_t>(std::max(1, o.handler_threads))), acceptor(net::make_strand(ioc)),
        signals(ioc, SIGINT, SIGTERM) {
    const tcp::endpoint ep(net::ip::make_address(o.bind), o.port);
    acceptor.open(ep.protocol());
    acceptor.set_option(net::socket_base::reuse_address(true));
    acceptor.bind(ep);
    acceptor.listen(net::socket_base::max_listen_connections);
  }

  void do_accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), router, services, pool)->run();
      }
      do_accept();
    });
  }

  ServerOptions options;
  const Router& router;
  Services& services;
  net::io_context ioc;
  net::thread_pool pool;
  tcp::acceptor acceptor;
  net::signal_set signals;
};

HttpServer::HttpServer(const ServerOptions& options, const Router& router, Services& services)
    : impl_(std::make_unique<Impl>(options, router, services)) {}

HttpServer::~HttpServer() {
  stop();
  impl_->pool.join();
}

std::uint16_t HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

void HttpServer::stop() {
  net::post(impl_->ioc, [this] {
    beast::error_code ec;
    impl_->acceptor.close(ec);
    impl_->ioc.stop();
  });
}

void HttpServer::run() {
  impl_->signals.async_wait([this](beast::error_code ec, int) {
    if (ec) return;
    beast::error_code ignored;
    impl_->acceptor.close(ignored);
    impl_->ioc.stop();
  });
  impl_->do_accept();
  std::vector<std::thread> threads;
  for (int i = 1; i < std::max(1, impl_->options.io_threads); ++i) threads.emplace_back([this] { impl_->ioc.run(); });
  impl_->ioc.run();
  for (auto& t : threads) t.join();
  impl_->pool.stop();
  impl_->pool.join();
}

}  // namespace amb::daemon
