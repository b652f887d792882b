// First: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "http_policy.h"
// clang-format off
#include <httplib.h>
// clang-format on

#include <algorithm>
#include <chrono>
#include <thread>

#include "io/base64.h"

namespace slv::sim {
namespace {

using json = nlohmann::json;

std::string png_base64(const Image& image) {
  const std::vector<uint8_t> png = encode_png(image);
  return base64_encode(png.data(), png.size());
}

// Within the bounds, which the server's range check would otherwise refuse.
json joints_json(const Joints& measured) {
  const Joints j = within_joint_limits(measured);
  return json(std::vector<double>(j.begin(), j.end()));
}

// The answer's Retry-After in whole seconds, within 0..10 (a date or junk reads as 1).
int retry_after_seconds(const httplib::Response& r) {
  const std::string value = r.get_header_value("Retry-After");
  int seconds = 1;
  if (!value.empty() && value.size() <= 4 &&
      value.find_first_not_of("0123456789") == std::string::npos)
    seconds = std::stoi(value);
  return std::min(seconds, 10);
}

}  // namespace

void check_server_ready(const HttpPolicyOptions& options) {
  httplib::Client client(options.server);
  if (!client.is_valid()) throw HttpPolicyError("not a server URL: " + options.server);
  client.set_connection_timeout(options.timeout_seconds, 0);
  client.set_read_timeout(options.timeout_seconds, 0);
  const httplib::Result r = client.Get("/v2/health/ready");
  if (!r)
    throw HttpPolicyError("/v2/health/ready: " + httplib::to_string(r.error()) + " (" +
                          options.server + ")");
  if (r->status != 200)
    throw HttpPolicyError("/v2/health/ready: " + std::to_string(r->status) + " (" + options.server +
                              " is not ready to serve)",
                          r->status);
}

HttpPolicy::HttpPolicy(HttpPolicyOptions options)
    : options_(std::move(options)), client_(std::make_unique<httplib::Client>(options_.server)) {
  if (!client_->is_valid()) throw HttpPolicyError("not a server URL: " + options_.server);
  client_->set_keep_alive(true);
  client_->set_tcp_nodelay(true);  // else Nagle adds tens of milliseconds to every step
  client_->set_connection_timeout(options_.timeout_seconds, 0);
  client_->set_read_timeout(options_.timeout_seconds, 0);
  client_->set_write_timeout(options_.timeout_seconds, 0);
  if (!options_.api_key.empty())
    client_->set_default_headers({{"Authorization", "Bearer " + options_.api_key}});
}

HttpPolicy::~HttpPolicy() {
  try {
    end_session();
  } catch (...) {  // the server may be gone; the session then expires there
  }
}

json HttpPolicy::post(const std::string& path, const json& body, bool retry) {
  const std::string text = body.dump();
  for (int attempt = 0;; ++attempt) {
    const httplib::Result r = client_->Post(path.c_str(), text, "application/json");
    if (r) {
      const json answer = json::parse(r->body, nullptr, false);
      if (r->status >= 200 && r->status < 300 && answer.is_object()) return answer;
      // A refusal with Retry-After (a full queue, a rate limit) ran nothing, so even a session's
      // step can be sent again once the server asks for it.
      if ((r->status == 503 || r->status == 429) && r->has_header("Retry-After") &&
          attempt < options_.retries) {
        ++retried_;
        std::this_thread::sleep_for(std::chrono::seconds(retry_after_seconds(*r)));
        continue;
      }
      const json error =
          answer.is_object() ? answer.value("error", json::object()) : json::object();
      throw HttpPolicyError(path + ": " + std::to_string(r->status) + " " +
                                error.value("code", std::string("?")) + ": " +
                                error.value("message", r->body.substr(0, 200)),
                            r->status);
    }
    if (!retry || attempt >= options_.retries)
      throw HttpPolicyError(path + ": " + httplib::to_string(r.error()) + " (" + options_.server +
                            ")");
    ++retried_;
  }
}

void HttpPolicy::end_session() {
  if (session_.empty()) return;
  client_->Delete(("/v1/sessions/" + session_).c_str());
  session_.clear();
}

void HttpPolicy::begin(const EpisodeSpec& spec, const Observation& first) {
  end_session();
  state_.clear();
  step_ms_.clear();
  gripper_.reset();
  regression_ = json::object();  // a failed call leaves no earlier episode's answer behind
  json body = {{"instruction", spec.instruction},
               {"image", png_base64(*first.image)},
               {"joints", joints_json(first.joints)}};
  if (options_.er_iterations >= 0) body["er"] = {{"iterations", options_.er_iterations}};
  regression_ = post(options_.stateless ? "/v1/regress" : "/v1/sessions", body, options_.stateless);
  if (options_.stateless) {
    state_ = regression_.at("state");
    regression_.erase("state");
  } else {
    session_ = regression_.at("session_id");
  }
}

Joints HttpPolicy::act(const Observation& now) {
  json body = {{"image", png_base64(*now.image)},
               {"joints", joints_json(gripper_.model_input(now.joints))}};
  if (options_.stateless) body["state"] = state_;
  const auto start = std::chrono::steady_clock::now();
  const json answer = options_.stateless ? post("/v1/step", body, true)
                                         : post("/v1/sessions/" + session_ + "/step", body, false);
  step_ms_.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  if (options_.stateless) state_ = answer.at("state");
  const json& targets = answer.at("joint_targets");
  if (!targets.is_array() || targets.size() != size_t(kJoints))
    throw HttpPolicyError("the server's model has " + std::to_string(targets.size()) +
                          " joints, the simulator " + std::to_string(kJoints));
  Joints out;
  for (int j = 0; j < kJoints; ++j) out[size_t(j)] = targets[size_t(j)].get<double>();
  return gripper_.targets(out);
}

json HttpPolicy::report() const {
  json r = {{"regression", regression_}, {"stateless", options_.stateless}, {"retries", retried_}};
  if (!step_ms_.empty()) r["step_round_trip_ms"] = step_times_json(step_ms_);
  return r;
}

}  // namespace slv::sim
