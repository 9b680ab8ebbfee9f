// Beast HTTP + WebSocket server of ambd (the shape of Beast's
// example/advanced/server and example/websocket/server/chat-multi).
//
// HTTP: each connection reads one request at a time (keep-alive), with
// limits on the header (431), the request target (414) and the body (413);
// a request Beast cannot parse is 400. Every such refusal is a problem+json
// answer followed by a lingering close (the rest of what the client sends is
// read and dropped for a moment), so the client reads the answer instead of
// a TCP reset. A well-formed request is checked against the edge policy
// (Host 421, Origin 403: daemon/api/edge_policy.hpp), turned into the
// daemon's plain Request and run by the router on one of two handler lanes
// (daemon/net/work_lane.hpp): the control lane for rig commands and small
// reads, the bounded compute lane for everything that computes (503 +
// Retry-After when it is full or a request waited too long). The io threads
// never run a handler, so they keep accepting and streaming meanwhile. The
// response is posted back to the connection's strand and written there.
//
// WebSocket /api/v1/stream: the edge policy and authentication run on the
// upgrade request, before it is accepted. Each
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
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <csignal>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "daemon/api/edge_policy.hpp"
#include "daemon/net/work_lane.hpp"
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

Request to_request(http::request<http::string_body>& in) {
  Request r;
  r.method = std::string(in.method_string());
  r.target = std::string(in.target());
  split_target(r.target, r.path, r.query);
  for (const auto& f : in) {
    std::string name(f.name_string());
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    r.headers[name] = std::string(f.value());
  }
  r.body = std::move(in.body());
  return r;
}

/// What every session shares: the router and services, the two lanes, the
/// edge policy and the limits.
struct ServerContext {
  const ServerOptions& options;
  const Router& router;
  Services& services;
  WorkLane& control;
  WorkLane& compute;
  EdgePolicy policy;
  std::string server_header;  ///< "ambd/<version>", built once
};

/// The answer to a request Beast refused to parse, or nullopt when there is
/// no one to answer (the peer left, a timeout, a socket error).
std::optional<Response> parse_refusal(const beast::error_code& ec, const beast::flat_buffer& buffer,
                                      const ServerOptions& o) {
  if (ec == http::error::header_limit) {
    const std::string_view seen(static_cast<const char*>(buffer.data().data()), buffer.size());
    const auto eol = seen.find('\n');
    if (eol == std::string_view::npos || eol > o.target_limit)
      return problem_response(414, "URI too long", "the request line is longer than the target limit of " +
                                                       std::to_string(o.target_limit) + " bytes");
    return problem_response(431, "Request header fields too large",
                            "the request line and headers exceed " + std::to_string(o.header_limit) + " bytes");
  }
  if (ec == http::error::partial_message || ec.category() != http::make_error_code(http::error::bad_method).category())
    return std::nullopt;
  return problem_response(400, "Bad request", "the request is not HTTP/1.1 this server can parse: " + ec.message());
}

Response lane_refusal(const WorkLane& lane, const std::string& title, const std::string& detail) {
  const int retry = lane.retry_after_s();
  Response r = problem_response(503, title, detail, "",
                                {{"lane", lane.options().name}, {"retry_after_s", retry},
                                 {"queued", lane.stats().queued}});
  r.headers.emplace_back("Retry-After", std::to_string(retry));
  return r;
}

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ServerContext& ctx) : stream_(std::move(socket)), ctx_(ctx) {}

  void run() { net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this())); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(ctx_.services.options.body_limit);
    parser_->header_limit(static_cast<std::uint32_t>(ctx_.options.header_limit));
    stream_.expires_after(std::chrono::seconds(60));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) {
      if (ec == http::error::body_limit)
        return send(problem_response(413, "Payload too large",
                                     "the body limit is " + std::to_string(ctx_.services.options.body_limit) + " bytes"),
                    false, 11);
      if (auto refusal = parse_refusal(ec, buffer_, ctx_.options)) send(*refusal, false, 11);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (req.target().size() > ctx_.options.target_limit)
      return send(problem_response(414, "URI too long", "the request target is longer than the limit of " +
                                                            std::to_string(ctx_.options.target_limit) + " bytes"),
                  false, req.version());
    Request r = to_request(req);
    if (!peer_known_) {  // once per connection, not a getpeername() per request
      beast::error_code peer_ec;
      const auto peer = stream_.socket().remote_endpoint(peer_ec);
      if (!peer_ec) peer_ = peer.address().to_string();
      peer_known_ = !peer_ec;
    }
    r.remote_address = peer_;
    if (auto refusal = refuse_cross_site(r, ctx_.policy)) return send(*refusal, false, req.version());
    if (websocket::is_upgrade(req)) return upgrade(std::move(req), r);
    dispatch_to_lane(std::move(r), req.keep_alive(), req.version(), req.method() == http::verb::head);
  }

  void upgrade(http::request<http::string_body> req, const Request& r) {
    if (r.path != "/api/v1/stream")
      return send(problem_response(404, "Not found", "the WebSocket endpoint is /api/v1/stream"), false, req.version());
    Response err;
    if (!Router::authenticate(r, ctx_.services, err, true)) return send(err, false, req.version());
    stream_.expires_never();
    std::make_shared<WsSession>(stream_.release_socket(), ctx_.services)->run(std::move(req));
  }

  void dispatch_to_lane(Request r, bool keep_alive, unsigned version, bool head) {
    const Lane which = ctx_.router.lane(r);
    if (which == Lane::kInline) {  // a cheap read: answered here, on the connection's strand
      Response resp = ctx_.router.handle(r, ctx_.services);
      if (head) resp.body.clear();
      return send(std::move(resp), keep_alive, version);
    }
    WorkLane& lane = which == Lane::kCompute ? ctx_.compute : ctx_.control;
    auto self = shared_from_this();
    auto run = [self, r = std::move(r), keep_alive, version, head] {
      Response resp = self->ctx_.router.handle(r, self->ctx_.services);
      if (resp.defer) {
        // Completed later from the service's thread (activation): the lane's
        // thread is free at once.
        auto defer = std::move(resp.defer);
        defer([self, keep_alive, version, head](Response out) {
          if (head) out.body.clear();
          self->post_send(std::move(out), keep_alive, version);
        });
        return;
      }
      if (head) resp.body.clear();
      self->post_send(std::move(resp), keep_alive, version);
    };
    auto expired = [self, &lane, keep_alive, version] {
      std::ostringstream detail;
      detail << "the request waited longer than " << lane.options().max_wait.count() / 1000.0 << " s for the "
             << lane.options().name << " lane and was not computed";
      self->post_send(lane_refusal(lane, "Request timed out in the queue", detail.str()), keep_alive, version);
    };
    switch (lane.submit(std::move(run), std::move(expired))) {
      case WorkLane::Admission::kQueued: return;
      case WorkLane::Admission::kFull:
        return send(lane_refusal(lane, "Server busy",
                                 std::to_string(lane.options().max_queued) + " requests already wait for the " +
                                     lane.options().name + " lane; rig commands are not affected"),
                    keep_alive, version);
      case WorkLane::Admission::kStopped:
        return send(problem_response(503, "Shutting down", "the daemon is stopping"), false, version);
    }
  }

  void post_send(Response resp, bool keep_alive, unsigned version) {
    net::post(stream_.get_executor(), [self = shared_from_this(), resp = std::move(resp), keep_alive, version]() mutable {
      self->send(std::move(resp), keep_alive, version);
    });
  }

  void send(Response resp, bool keep_alive, unsigned version) {
    auto msg = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(resp.status), version);
    msg->set(http::field::server, ctx_.server_header);
    msg->set(http::field::content_type, resp.content_type);
    msg->set(http::field::cache_control, "no-store");
    for (const auto& [k, v] : resp.headers) msg->set(k, v);
    msg->keep_alive(keep_alive);
    msg->body() = std::move(resp.body);
    msg->prepare_payload();
    http::async_write(stream_, *msg, [self = shared_from_this(), msg, keep_alive](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (!keep_alive) return self->linger();
      self->do_read();
    });
  }

  // After the last answer: no more writes, then read and drop what the
  // client still sends (the rest of a refused header or body) until it
  // closes, for 2 s or 1 MiB at most. Closing with unread bytes would make
  // the kernel answer them with a reset that can overtake the response.
  void linger() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    if (ec) return;
    buffer_.consume(buffer_.size());
    stream_.expires_after(std::chrono::seconds(2));
    drain();
  }

  void drain() {
    stream_.async_read_some(buffer_.prepare(16 * 1024), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      self->drained_ += n;
      if (ec || self->drained_ > (1u << 20)) return;
      self->buffer_.consume(self->buffer_.size());
      self->drain();
    });
  }

  beast::tcp_stream stream_;
  ServerContext& ctx_;
  std::string peer_;  ///< the peer's address, read once
  bool peer_known_ = false;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::size_t drained_ = 0;
};

WorkLaneOptions lane_options(const char* name, int threads, std::size_t queue, double timeout_s, int nice) {
  WorkLaneOptions o;
  o.name = name;
  o.threads = std::max(1, threads);
  o.max_queued = queue;
  o.max_wait = std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000.0));
  o.nice = nice;
  return o;
}

EdgePolicy edge_policy(const ServerOptions& o) {
  EdgePolicy p;
  p.allowed_hosts = o.allowed_hosts;
  p.allowed_origins = o.allowed_origins;
  if (o.bind != "0.0.0.0" && o.bind != "::") p.allowed_hosts.push_back(o.bind);  // an address is no DNS name
  return p;
}

}  // namespace

struct HttpServer::Impl {
  Impl(const ServerOptions& o, const Router& r, Services& s)
      : options(o), ioc(std::max(1, o.io_threads)),
        control(lane_options("control", o.control_threads, 0, 0, o.control_nice)),
        compute(lane_options("compute", o.handler_threads, o.compute_queue, o.compute_timeout_s, o.compute_nice)),
        context{options, r, s, control, compute, edge_policy(o), "ambd/" + s.options.version}, acceptor(net::make_strand(ioc)),
        signals(ioc, SIGINT, SIGTERM) {
    const tcp::endpoint ep(net::ip::make_address(o.bind), o.port);
    acceptor.open(ep.protocol());
    acceptor.set_option(net::socket_base::reuse_address(true));
    acceptor.bind(ep);
    acceptor.listen(net::socket_base::max_listen_connections);
    context.policy.port = acceptor.local_endpoint().port();
  }

  void do_accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), context)->run();
      }
      do_accept();
    });
  }

  ServerOptions options;
  net::io_context ioc;
  WorkLane control, compute;  // after ioc: stopped and joined before it goes
  ServerContext context;
  tcp::acceptor acceptor;
  net::signal_set signals;
  bool handlers_ended = true;
};

HttpServer::HttpServer(const ServerOptions& options, const Router& router, Services& services)
    : impl_(std::make_unique<Impl>(options, router, services)) {}

HttpServer::~HttpServer() {
  if (!impl_->handlers_ended) {
    // A detached lane thread still computes with this state: leave it be
    // (the process is about to _Exit).
    (void)impl_.release();
    return;
  }
  stop();
}

std::uint16_t HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

bool HttpServer::handlers_ended() const { return impl_->handlers_ended; }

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
  for (int i = 1; i < std::max(1, impl_->options.io_threads); ++i)
    threads.emplace_back([this] {
      (void)adjust_thread_nice(impl_->options.control_nice);  // the control lane says when it is not permitted
      impl_->ioc.run();
    });
  impl_->ioc.run();
  for (auto& t : threads) t.join();
  const bool control_ended = impl_->control.stop(std::chrono::seconds(3));
  const bool compute_ended = impl_->compute.stop(std::chrono::seconds(3));
  impl_->handlers_ended = control_ended && compute_ended;
}

}  // namespace amb::daemon
