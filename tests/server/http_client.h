// What the HTTP tests send to the real slv-server and how they read its answers: request bodies
// with small PNG frames, raw exchanges over a loopback socket (for requests a client library would
// not send), and a check of every answer against api/openapi.yaml as served by the server.
#pragma once

// clang-format off
#include <httplib.h>
// clang-format on
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "bgr_png.h"
#include "io/base64.h"
#include "server/openapi_validator.h"

namespace slv::server {

// A frame of `width` x `height` with a red block whose place depends on `seed`.
inline std::string png(int width, int height, int seed = 0) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(180, 210, 230));
  const int x = width / 4 + seed % (width / 2), y = height / 3 + (seed / 3) % (height / 3);
  cv::rectangle(image, {x, y}, {x + width / 6, y + height / 6}, cv::Scalar(40, 50, 200),
                cv::FILLED);
  return bgr_png(image);
}

inline std::string b64(const std::string& bytes) {
  return base64_encode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

// The small test model has 4 joints; `seed` varies the frame and a joint within its range.
inline nlohmann::json session_body(int iterations = 3, int seed = 0) {
  return {{"instruction", "Lift the red cube"},
          {"image", b64(png(64, 48, seed))},
          {"joints", {0.1, -0.2, 0.3 - 0.01 * (seed % 16), 0.02}},
          {"er", {{"iterations", iterations}}}};
}

inline nlohmann::json step_body(int seed = 0) {
  return {{"image", b64(png(64, 48, seed))},
          {"joints", {0.1, -0.2 + 0.01 * (seed % 16), 0.3, 0.02}}};
}

// A TCP connection to the server on loopback, with a 5 s receive timeout; -1 if it fails.
inline int connect_loopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(uint16_t(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd);
    return -1;
  }
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  return fd;
}

// One response: the headers, then as many body bytes as its Content-Length says.
inline std::string read_reply(int fd) {
  std::string reply;
  char buffer[4096];
  for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;) {
    reply.append(buffer, size_t(n));
    const size_t end = reply.find("\r\n\r\n");
    if (end == std::string::npos) continue;
    const size_t length = reply.find("Content-Length: ");
    if (length == std::string::npos || length > end) break;
    if (reply.size() >= end + 4 + std::stoul(reply.substr(length + 16))) break;
  }
  return reply;
}

// Bytes over a fresh TCP connection, and the response.
inline std::string raw_exchange(int port, const std::string& request) {
  const int fd = connect_loopback(port);
  if (fd < 0) return "";
  // MSG_NOSIGNAL: a server that closes early is an answer to read, not a SIGPIPE.
  (void)!send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  const std::string reply = read_reply(fd);
  close(fd);
  return reply;
}

// A response as the tests look at it.
struct Reply {
  int status = 0;  // 0: no answer
  std::string content_type, body;
  httplib::Headers headers;
  nlohmann::json json() const { return nlohmann::json::parse(body, nullptr, false); }
  std::string error_code() const {
    const nlohmann::json j = json();
    return j.is_object() && j.contains("error") && j["error"].is_object()
               ? j["error"].value("code", std::string())
               : std::string();
  }
};

inline Reply reply_of(const httplib::Result& r) {
  Reply out;
  if (!r) return out;
  out.status = r->status;
  out.content_type = r->get_header_value("Content-Type");
  out.body = r->body;
  out.headers = r->headers;
  return out;
}

// The status line, headers and body of a raw reply.
inline Reply parse_reply(const std::string& raw) {
  Reply out;
  const size_t end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.1 ", 0) != 0 || end == std::string::npos) return out;
  out.status = std::stoi(raw.substr(9, 3));
  size_t line = raw.find("\r\n") + 2;
  while (line < end) {
    const size_t next = raw.find("\r\n", line);
    const std::string header = raw.substr(line, next - line);
    const size_t colon = header.find(':');
    if (colon != std::string::npos) {
      std::string value = header.substr(colon + 1);
      value.erase(0, value.find_first_not_of(' '));
      out.headers.emplace(header.substr(0, colon), value);
      if (header.substr(0, colon) == "Content-Type") out.content_type = value;
    }
    line = next + 2;
  }
  out.body = raw.substr(end + 4);
  return out;
}

// A client of one server that checks every answer against the server's own OpenAPI document.
class CheckedClient {
 public:
  CheckedClient(int port, const OpenApiDocument& api)
      : port_(port), api_(api), client_("127.0.0.1", port) {
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);
    client_.set_read_timeout(30, 0);
  }
  Reply get(const std::string& path) { return checked("GET", path, reply_of(client_.Get(path))); }
  Reply del(const std::string& path) {
    return checked("DELETE", path, reply_of(client_.Delete(path)));
  }
  Reply post(const std::string& path, const nlohmann::json& body) {
    return post(path, body.dump(), "application/json");
  }
  Reply post(const std::string& path, const std::string& body, const std::string& type) {
    return checked("POST", path, reply_of(client_.Post(path, body, type)));
  }
  Reply post(const std::string& path, const httplib::MultipartFormDataItems& form) {
    return checked("POST", path, reply_of(client_.Post(path, form)));
  }
  // A request as given, over a fresh connection; its request line names the operation to check.
  Reply raw(const std::string& request) {
    const size_t space = request.find(' '), path_end = request.find(' ', space + 1);
    return checked(request.substr(0, space), request.substr(space + 1, path_end - space - 1),
                   parse_reply(raw_exchange(port_, request)));
  }
  httplib::Client& library() { return client_; }

 private:
  Reply checked(const std::string& method, const std::string& path, Reply reply) const {
    if (reply.status == 0) {
      ADD_FAILURE() << method << " " << path << ": no answer";
      return reply;
    }
    for (const std::string& problem :
         api_.check_response(method, path, reply.status, reply.content_type, reply.body))
      ADD_FAILURE() << method << " " << path << " " << reply.status
                    << " disagrees with api/openapi.yaml: " << problem;
    return reply;
  }

  int port_;
  const OpenApiDocument& api_;
  httplib::Client client_;
};

}  // namespace slv::server
