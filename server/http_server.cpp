// First: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "server/http_server.h"

#include <httplib.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <mutex>

namespace slv::server {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// What one connection thread knows about the request it is serving, from pre-routing to the log.
thread_local Clock::time_point request_start;
thread_local std::string request_id;
// Whether the service answered (its statuses are final, even with an empty body) or the library.
thread_local bool answered_by_service = false;

// A client's X-Request-Id is kept if it is short and plain, so it cannot forge log lines.
std::string request_id_of(const httplib::Request& req) {
  const std::string given = req.get_header_value("X-Request-Id");
  if (given.empty() || given.size() > 64) return random_hex(16);
  for (char c : given)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      return random_hex(16);
  return given;
}

void set_error(httplib::Response& res, int status, const std::string& code,
               const std::string& message) {
  res.status = status;
  res.set_content(json{{"error", {{"code", code}, {"message", message}}}}.dump(),
                  "application/json");
}

HttpRequest convert(const httplib::Request& req) {
  HttpRequest r;
  r.method = req.method;
  r.path = req.path;
  for (const auto& [name, value] : req.headers) {
    std::string lower = name;
    for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
    r.headers[lower] = value;
  }
  r.multipart = req.is_multipart_form_data();
  if (r.multipart) {
    for (const auto& [name, file] : req.files)
      r.parts.push_back({name, file.content, file.content_type, file.filename});
  } else {
    r.body = req.body;
  }
  return r;
}

}  // namespace

void log_line(const std::string& level, const json& fields) {
  static std::mutex mutex;
  char time[32];
  const std::time_t now = std::time(nullptr);
  std::tm utc;
  gmtime_r(&now, &utc);
  std::strftime(time, sizeof time, "%Y-%m-%dT%H:%M:%SZ", &utc);
  json line = {{"time", time}, {"level", level}};
  line.update(fields);
  const std::string text = line.dump(-1, ' ', false, json::error_handler_t::replace);
  std::lock_guard<std::mutex> lock(mutex);
  std::cerr << text << std::endl;
}

HttpServer::HttpServer(Service& service, HttpOptions options)
    : service_(service),
      options_(std::move(options)),
      server_(std::make_unique<httplib::Server>()) {
  httplib::Server& s = *server_;
  const int threads = options_.threads;
  s.new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
  s.set_tcp_nodelay(true);  // else Nagle and delayed ACKs add about 44 ms to each request
  s.set_keep_alive_max_count(100000);
  s.set_keep_alive_timeout(options_.keep_alive_seconds);
  s.set_read_timeout(options_.read_timeout_seconds, 0);
  s.set_write_timeout(options_.write_timeout_seconds, 0);
  s.set_payload_max_length(options_.max_body_bytes);
  // SO_REUSEADDR only: the library's default SO_REUSEPORT lets a second server share the port.
  s.set_socket_options([this](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    listen_socket_ = sock;
  });

  // Before the body is read: the library limits only bodies that declare their length.
  const size_t max_body = options_.max_body_bytes;
  s.set_pre_routing_handler([max_body](const httplib::Request& req, httplib::Response& res) {
    request_start = Clock::now();
    request_id = request_id_of(req);
    answered_by_service = false;
    if (req.has_header("Transfer-Encoding")) {
      set_error(res, 411, "length_required",
                "chunked bodies are not accepted; send Content-Length");
      return httplib::Server::HandlerResponse::Handled;
    }
    const std::string encoding = req.get_header_value("Content-Encoding");
    if (!encoding.empty() && encoding != "identity") {
      set_error(res, 415, "unsupported_encoding", "compressed bodies are not accepted");
      return httplib::Server::HandlerResponse::Handled;
    }
    if ((req.method == "POST" || req.method == "PUT") && !req.has_header("Content-Length")) {
      set_error(res, 411, "length_required", "a body needs a Content-Length");
      return httplib::Server::HandlerResponse::Handled;
    }
    // At once, rather than after the library has waited a read timeout for a body it would
    // discard; the client is told to close the connection, whose unread body is then garbage.
    const std::string length = req.get_header_value("Content-Length");
    const bool digits = !length.empty() && length.size() <= 18 &&
                        std::all_of(length.begin(), length.end(), [](char c) {
                          return std::isdigit(static_cast<unsigned char>(c));
                        });
    if (!length.empty() && !digits) {
      set_error(res, 400, "bad_request", "Content-Length must be a number");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (digits && std::stoull(length) > max_body) {
      set_error(
          res, 413, "payload_too_large",
          "the body is larger than the server accepts (" + std::to_string(max_body) + " bytes)");
      res.set_header("Connection", "close");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  const auto route = [this](const httplib::Request& req, httplib::Response& res) {
    const HttpResponse out = service_.handle(convert(req));
    answered_by_service = true;
    res.status = out.status;
    for (const auto& [name, value] : out.headers) res.set_header(name, value);
    if (out.status != 204) res.set_content(out.body, out.content_type);
  };
  s.Get(".*", route);
  s.Post(".*", route);
  s.Delete(".*", route);
  // Statuses the library sets itself (413, 400 on a malformed request, 404 for other methods).
  s.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        if (answered_by_service || !res.body.empty())
          return httplib::Server::HandlerResponse::Unhandled;
        if (res.status == 413)
          set_error(res, 413, "payload_too_large", "the body is larger than the server accepts");
        else if (res.status == 404 || res.status == 405)
          set_error(res, 404, "not_found", "no such route");
        else
          set_error(res, res.status, "bad_request", "the request could not be read");
        return httplib::Server::HandlerResponse::Handled;
      }));
  s.set_exception_handler([](const httplib::Request& req, httplib::Response& res,
                             std::exception_ptr error) {
    try {
      std::rethrow_exception(error);
    } catch (const std::exception& e) {
      log_line("error", {{"request_id", request_id}, {"path", req.path}, {"exception", e.what()}});
    } catch (...) {
      log_line("error", {{"request_id", request_id}, {"path", req.path}});
    }
    set_error(res, 500, "internal", "an internal error; the server log has the details");
  });
  s.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    res.set_header("X-Request-Id", request_id);
  });
  s.set_logger([](const httplib::Request& req, const httplib::Response& res) {
    const double ms =
        std::chrono::duration<double, std::milli>(Clock::now() - request_start).count();
    log_line("info", {{"request_id", request_id},
                      {"method", req.method},
                      {"route", Service::route_of(req.method, req.path)},
                      {"status", res.status},
                      {"ms", ms}});
    // A request the library refuses before pre-routing (a malformed request line) finds this
    // thread's state as the last request left it: make that a fresh request's.
    answered_by_service = false;
    request_id = random_hex(16);
  });
}

HttpServer::~HttpServer() = default;

bool HttpServer::bind() {
  bool bound;
  if (options_.port == 0) {
    port_ = server_->bind_to_any_port(options_.host);
    bound = port_ > 0;
  } else {
    port_ = options_.port;
    bound = server_->bind_to_port(options_.host, options_.port);
  }
  // Debian's shared cpp-httplib listens with a backlog of 5 (CPPHTTPLIB_LISTEN_BACKLOG, compiled
  // into the .so). A burst of more new connections than that overflows the accept queue: the
  // kernel answers with SYN cookies and some clients get no answer. listen() again on the bound
  // socket sets the kernel's limit instead.
  if (bound && listen_socket_ >= 0) ::listen(listen_socket_, SOMAXCONN);
  return bound;
}

void HttpServer::run() {
  server_->listen_after_bind();
}

void HttpServer::stop() {
  server_->stop();
}

}  // namespace slv::server
