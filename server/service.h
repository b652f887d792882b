// The API (DESIGN §7) as one socket-free object: handle() takes a parsed HTTP request and returns
// the response. The HTTP server (http_server.h) only converts to and from cpp-httplib, and tests
// call handle() directly. Model calls go through the inference queue; sessions live in the store.
//
//   GET    /v2/health/live            200 while the process runs
//   GET    /v2/health/ready           200 when the model is loaded and not draining, else 503
//   GET    /v2, /v2/models/{name}     server and model metadata (Open Inference Protocol v2)
//   GET    /metrics                   Prometheus text 0.0.4
//   GET    /openapi.yaml              the API description
//   POST   /v1/sessions               error regression, then a server-held session (201)
//   POST   /v1/sessions/{id}/step     the next joint targets of that session
//   GET    /v1/sessions/{id}          what the session was created with, and its steps
//   DELETE /v1/sessions/{id}          204
//   POST   /v1/regress, /v1/step      the stateless forms: the client carries the state blob
//
// Errors are {"error": {"code", "message"}} with the status of the table in api/openapi.yaml.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "server/engine.h"
#include "server/inference_queue.h"
#include "server/metrics.h"
#include "server/requests.h"
#include "server/sessions.h"
#include "server/state_blob.h"

namespace slv::server {

struct HttpRequest {
  std::string method, path;
  std::map<std::string, std::string> headers;  // names in lower case
  std::string body;
  std::vector<FormPart> parts;  // a multipart/form-data body, already split
  bool multipart = false;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Points as the API writes them: [[x, y], ...] in pixels.
nlohmann::json points_json(const std::vector<Point>& points);

// The body of a regression's answer (POST /v1/sessions and /v1/regress, before the session id or
// the state is added): SLV, ER losses, attention points, decoded instruction, masks, timings.
nlohmann::json regression_json(const RegressResult& result, const std::string& model_version);

struct ServiceOptions {
  Limits limits;
  size_t queue_capacity = 16;
  size_t max_sessions = 64;
  std::chrono::milliseconds session_ttl{std::chrono::minutes(10)};
  std::string api_key;    // empty: no key needed
  std::string state_key;  // authenticates state blobs; replicas must share it
  std::string model_name = "slv";
  // Where the text of an unexpected exception goes (the client gets only "internal").
  std::function<void(const std::string&)> log_internal_error = [](const std::string&) {};
};

class Service {
 public:
  explicit Service(ServiceOptions options);

  // The model is loaded: /v2/health/ready turns 200 and the model routes open.
  void set_engine(std::unique_ptr<Engine> engine);
  // SIGTERM: readiness turns 503, new sessions and regressions are refused with 503, steps of
  // existing sessions go on.
  void start_draining() { draining_ = true; }
  bool ready() const { return engine_loaded_ && !draining_; }

  HttpResponse handle(const HttpRequest& request);
  // The route template of a path, for logs and metrics ("/v1/sessions/{id}/step", "unknown").
  static std::string route_of(const std::string& method, const std::string& path);

 private:
  HttpResponse regress(const HttpRequest& request, bool stateless);
  HttpResponse step_session(const HttpRequest& request, const std::string& id);
  HttpResponse step_stateless(const HttpRequest& request);
  HttpResponse get_session(const std::string& id);
  HttpResponse delete_session(const std::string& id);
  HttpResponse model_metadata(const std::string& name) const;
  RequestBody body_of(const HttpRequest& request) const;
  const Engine& engine() const;

  ServiceOptions options_;
  std::unique_ptr<Engine> engine_;
  std::atomic<bool> engine_loaded_{false}, draining_{false};
  std::unique_ptr<StateCodec> codec_;
  ModelShape shape_;
  InferenceQueue queue_;
  SessionStore sessions_;
  Metrics metrics_;
};

// The bytes of api/openapi.yaml, compiled in.
extern const char* const kOpenApiYaml;

}  // namespace slv::server
