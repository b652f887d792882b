#include "server/service.h"

#include <chrono>
#include <regex>

namespace slv::server {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

const std::regex kSessionPath(R"(/v1/sessions/([^/]+))");
const std::regex kSessionStepPath(R"(/v1/sessions/([^/]+)/step)");
const std::regex kModelPath(R"(/v2/models/([^/]+))");

std::string dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

HttpResponse json_response(int status, const json& body) {
  HttpResponse r;
  r.status = status;
  r.body = dump(body);
  return r;
}

HttpResponse error_response(int status, const std::string& code, const std::string& message) {
  HttpResponse r = json_response(status, {{"error", {{"code", code}, {"message", message}}}});
  if (status == 503 || status == 429) r.headers.emplace_back("Retry-After", "1");
  return r;
}

HttpResponse empty(int status) {
  HttpResponse r;
  r.status = status;
  r.content_type = "text/plain";
  return r;
}

json step_json(const StepResult& s) {
  return {{"joint_targets", s.joint_targets},
          {"predicted_points", points_json(s.predicted_points)},
          {"attention_points", points_json(s.encoded_points)},
          {"step", s.step},
          {"timings_ms", {{"step", s.ms}}}};
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

bool is_session_id(const std::string& id) {
  static const std::regex hex("[0-9a-f]{32}");
  return std::regex_match(id, hex);
}

}  // namespace

json points_json(const std::vector<Point>& points) {
  json out = json::array();
  for (const Point& p : points) out.push_back({p.x, p.y});
  return out;
}

json regression_json(const RegressResult& r, const std::string& model_version) {
  return {{"slv", r.state.slv},
          {"er",
           {{"iterations", r.losses.empty() ? 0 : r.losses.size() - 1},
            {"loss", r.losses},
            {"point_loss", r.point_losses},
            {"language_loss", r.language_losses},
            {"start_losses", r.start_losses},
            {"start", r.start}}},
          {"attention_points", points_json(r.encoded_points)},
          {"decoded_instruction", r.decoded_instruction},
          {"masks",
           {{"source", r.client_masks ? "client" : "predicted"},
            {"rule", r.client_masks ? "client" : mask_rule_name(r.mask_rule)}}},
          {"timings_ms",
           {{"masks", r.masks_ms},
            {"encode", r.encode_ms},
            {"regress", r.regress_ms},
            {"decode", r.decode_ms}}},
          {"model_version", model_version}};
}

Service::Service(ServiceOptions options)
    : options_(std::move(options)),
      queue_(options_.queue_capacity),
      sessions_(options_.max_sessions, options_.session_ttl) {}

void Service::set_engine(std::unique_ptr<Engine> engine) {
  codec_ = std::make_unique<StateCodec>(engine->model_version(), options_.state_key);
  shape_ = model_shape(*engine);
  engine_ = std::move(engine);
  engine_loaded_ = true;
}

const Engine& Service::engine() const {
  return *engine_;
}

std::string Service::route_of(const std::string& method, const std::string& path) {
  static const std::pair<const char*, const char*> kFixed[] = {
      {"GET", "/v2/health/live"}, {"GET", "/v2/health/ready"}, {"GET", "/v2"},
      {"GET", "/metrics"},        {"GET", "/openapi.yaml"},    {"POST", "/v1/sessions"},
      {"POST", "/v1/regress"},    {"POST", "/v1/step"}};
  for (const auto& [m, p] : kFixed)
    if (method == m && path == p) return p;
  if (method == "POST" && std::regex_match(path, kSessionStepPath)) return "/v1/sessions/{id}/step";
  if ((method == "GET" || method == "DELETE") && std::regex_match(path, kSessionPath))
    return "/v1/sessions/{id}";
  if (method == "GET" && std::regex_match(path, kModelPath)) return "/v2/models/{name}";
  return "unknown";
}

RequestBody Service::body_of(const HttpRequest& request) const {
  if (request.multipart) return body_from_multipart(request.parts, options_.limits);
  const auto type = request.headers.find("content-type");
  const std::string content_type = type == request.headers.end() ? "" : type->second;
  if (content_type.rfind("application/json", 0) != 0)
    throw ApiError(415, "unsupported_media_type",
                   "send application/json or multipart/form-data, not \"" + content_type + "\"");
  return body_from_json(request.body, options_.limits);
}

HttpResponse Service::handle(const HttpRequest& request) {
  const std::string route = route_of(request.method, request.path);
  HttpResponse response;
  try {
    std::smatch match;
    const std::string& path = request.path;
    if (route == "/v2/health/live") {
      response = empty(200);
    } else if (route == "/v2/health/ready") {
      response = empty(ready() ? 200 : 503);
    } else if (route == "/v2") {
      response = json_response(
          200, {{"name", "slv-server"}, {"version", "0.1.0"}, {"extensions", json::array()}});
    } else if (route == "/metrics") {
      response.content_type = "text/plain; version=0.0.4";
      response.body =
          metrics_.text(sessions_.size(), sessions_.evicted(), queue_.waiting(), ready());
    } else if (route == "/openapi.yaml") {
      response.content_type = "application/yaml";
      response.body = kOpenApiYaml;
    } else if (route == "unknown") {
      response = error_response(404, "not_found", request.method + " " + path + " is no route");
    } else if (route == "/v2/models/{name}") {
      std::regex_match(path, match, kModelPath);
      response = model_metadata(match[1]);
    } else {
      // The model routes.
      if (!options_.api_key.empty()) {
        const auto key = request.headers.find("authorization");
        if (key == request.headers.end() ||
            !constant_time_equal(key->second, "Bearer " + options_.api_key))
          throw ApiError(401, "unauthorized", "a valid \"Authorization: Bearer <key>\" is needed");
      }
      if (!engine_loaded_) throw ApiError(503, "not_ready", "the model is still loading");
      if (route == "/v1/sessions") {
        response = regress(request, false);
      } else if (route == "/v1/regress") {
        response = regress(request, true);
      } else if (route == "/v1/step") {
        response = step_stateless(request);
      } else if (route == "/v1/sessions/{id}/step") {
        std::regex_match(path, match, kSessionStepPath);
        response = step_session(request, match[1]);
      } else if (request.method == "GET") {
        std::regex_match(path, match, kSessionPath);
        response = get_session(match[1]);
      } else {
        std::regex_match(path, match, kSessionPath);
        response = delete_session(match[1]);
      }
    }
  } catch (const ApiError& e) {
    response = error_response(e.status, e.code, e.what());
  } catch (const InvalidRequest& e) {
    response = error_response(400, "invalid_request", e.what());
  } catch (const StateError& e) {
    response = e.other_model ? error_response(409, "state_model_mismatch", e.what())
                             : error_response(400, "invalid_state", e.what());
  } catch (const QueueFull&) {
    response = error_response(503, "overloaded", "the server is busy; retry shortly");
  } catch (const std::exception& e) {
    // No exception text reaches a client: it may describe the server's insides.
    options_.log_internal_error(request.method + " " + request.path + ": " + e.what());
    response = error_response(500, "internal", "an internal error; the server log has the details");
  }
  metrics_.count_request(route, response.status);
  return response;
}

HttpResponse Service::model_metadata(const std::string& name) const {
  if (name != options_.model_name)
    return error_response(404, "model_not_found", "no model named \"" + name + "\"");
  json m = {{"name", options_.model_name}, {"platform", "slv_safetensors"}, {"ready", ready()}};
  if (engine_loaded_) {
    const Engine& e = engine();
    m["versions"] = {e.model_version()};
    m["inputs"] = {{{"name", "instruction"}, {"datatype", "BYTES"}, {"shape", {1}}},
                   {{"name", "image"}, {"datatype", "UINT8"}, {"shape", {-1, -1, 3}}},
                   {{"name", "joints"}, {"datatype", "FP64"}, {"shape", {e.joints()}}}};
    m["outputs"] = {{{"name", "slv"}, {"datatype", "FP32"}, {"shape", {e.slv_dim()}}},
                    {{"name", "joint_targets"}, {"datatype", "FP64"}, {"shape", {e.joints()}}}};
    m["image_size"] = e.image_size();
  }
  return json_response(200, m);
}

HttpResponse Service::regress(const HttpRequest& request, bool stateless) {
  if (draining_) throw ApiError(503, "draining", "the server is shutting down");
  const RegressRequest r = regress_request(body_of(request), shape_, options_.limits);
  const auto start = Clock::now();
  RegressResult result = queue_.run([&] { return engine_->regress(r); });
  metrics_.observe_regression(std::chrono::duration<double>(Clock::now() - start).count());
  json body = regression_json(result, engine().model_version());
  if (stateless) {
    body["state"] = codec_->encode(result.state);
    return json_response(200, body);
  }
  const auto session = sessions_.create(result.state, body);
  body["session_id"] = session->id;
  HttpResponse response = json_response(201, body);
  response.headers.emplace_back("Location", "/v1/sessions/" + session->id);
  return response;
}

HttpResponse Service::step_session(const HttpRequest& request, const std::string& id) {
  const auto session = is_session_id(id) ? sessions_.find(id) : nullptr;
  if (!session) throw ApiError(404, "session_not_found", "no session " + id + "; create a new one");
  const StepRequest r = step_request(body_of(request), shape_, options_.limits, false);
  std::lock_guard<std::mutex> lock(session->step_mutex);
  const auto start = Clock::now();
  const StepResult s = queue_.run([&] { return engine_->step(session->state, r); });
  metrics_.observe_step(std::chrono::duration<double>(Clock::now() - start).count());
  json body = step_json(s);
  body["session_id"] = id;
  return json_response(200, body);
}

HttpResponse Service::step_stateless(const HttpRequest& request) {
  const RequestBody body = body_of(request);
  EpisodeState state = codec_->decode(state_field(body));
  const StepRequest r = step_request(body, shape_, options_.limits, true);
  const auto start = Clock::now();
  const StepResult s = queue_.run([&] { return engine_->step(state, r); });
  metrics_.observe_step(std::chrono::duration<double>(Clock::now() - start).count());
  json out = step_json(s);
  out["state"] = codec_->encode(state);
  return json_response(200, out);
}

HttpResponse Service::get_session(const std::string& id) {
  const auto session = is_session_id(id) ? sessions_.find(id) : nullptr;
  if (!session) throw ApiError(404, "session_not_found", "no session " + id);
  json body = session->regression;
  body["session_id"] = id;
  {
    std::lock_guard<std::mutex> lock(session->step_mutex);
    body["steps"] = session->state.steps;
  }
  body["instruction"] = session->state.instruction;
  return json_response(200, body);
}

HttpResponse Service::delete_session(const std::string& id) {
  if (!is_session_id(id) || !sessions_.erase(id))
    throw ApiError(404, "session_not_found", "no session " + id);
  return empty(204);
}

}  // namespace slv::server
