// The HTTP side of slv-server on cpp-httplib 0.11.4 (Debian), with the settings that library
// needs (../shared/reference/serving.md §2): TCP_NODELAY, an own thread pool, keep-alive beyond
// 5 requests, read and write timeouts, a body limit, SO_REUSEADDR without SO_REUSEPORT, chunked
// and compressed bodies refused before they are read, JSON errors for every status, no exception
// text to clients. Every request is logged as one JSON line with its request id.
#pragma once

#include <memory>
#include <string>

#include "server/service.h"

namespace httplib {
class Server;
}

namespace slv::server {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (tests)
  int threads = 8;  // connections served at once; each keep-alive connection holds one
  int read_timeout_seconds = 5, write_timeout_seconds = 5, keep_alive_seconds = 10;
  size_t max_body_bytes = 8 << 20;
};

class HttpServer {
 public:
  HttpServer(Service& service, HttpOptions options);
  ~HttpServer();

  // Binds the listening socket; false (with errno set) if the address is taken.
  bool bind();
  int port() const { return port_; }
  // Serves until stop(); returns after the requests in flight are answered.
  void run();
  void stop();

 private:
  Service& service_;
  HttpOptions options_;
  std::unique_ptr<httplib::Server> server_;
  int port_ = 0;
  int listen_socket_ = -1;  // the socket the library binds, as its socket options saw it
};

// One JSON log line on stderr: {"time", "level", ...fields}.
void log_line(const std::string& level, const nlohmann::json& fields);

}  // namespace slv::server
