// The learned policy over HTTP (`slv-sim run --policy http --server URL`): at the start of an
// episode it sends the instruction, the first front image and the joints to slv-server, which
// runs the error regression; then at every step it sends the image and joints and takes the
// joint targets back (the gripper's as a GripperLoop, policy.h). Either a server-held session
// (POST /v1/sessions, deleted at the end) or the stateless form (POST /v1/regress and /v1/step, the
// state blob carried here), which is retried on a lost connection because a step with the same
// state gives the same answer. The measured joints go to the server within kJointLower..kJointUpper
// (scene.h).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "policy.h"

namespace httplib {
class Client;
}

namespace slv::sim {

struct HttpPolicyOptions {
  std::string server = "http://127.0.0.1:8080";
  bool stateless = false;
  std::string api_key;
  int timeout_seconds = 30;
  // Attempts after a 503 or 429 with Retry-After (either form), and in the stateless form after
  // a lost connection too.
  int retries = 3;
  int er_iterations = -1;  // -1: the model's default
};

// A failed call: the server's error code and message, or the transport error.
class HttpPolicyError : public std::runtime_error {
 public:
  explicit HttpPolicyError(const std::string& message, int status = 0)
      : std::runtime_error(message), status(status) {}
  // The HTTP status of the server's error answer; 0 when no usable answer came (the server was
  // not reached, or its answer does not fit the simulator).
  int status;
};

// GET /v2/health/ready: throws HttpPolicyError unless the server is there with its model loaded.
void check_server_ready(const HttpPolicyOptions& options);

class HttpPolicy : public Policy {
 public:
  explicit HttpPolicy(HttpPolicyOptions options);
  ~HttpPolicy() override;

  void begin(const EpisodeSpec& spec, const Observation& first) override;
  Joints act(const Observation& now) override;
  // The regression's answer (SLV, loss per iteration, decoded instruction, attention points,
  // mask rule, model version) and the steps' round-trip times.
  nlohmann::json report() const override;

 private:
  nlohmann::json post(const std::string& path, const nlohmann::json& body, bool retry);
  void end_session();

  HttpPolicyOptions options_;
  std::unique_ptr<httplib::Client> client_;
  std::string session_, state_;
  nlohmann::json regression_;
  std::vector<double> step_ms_;
  GripperLoop gripper_;
  int retried_ = 0;
};

}  // namespace slv::sim
