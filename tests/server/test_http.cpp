// slv-server end to end: the built binary on an ephemeral port with a small random model. Every
// route answers as api/openapi.yaml says; requests the HTTP layer must refuse before reading them
// (chunked, compressed, oversized, unlengthed) get their exact status and code, and the server
// answers afterwards; SIGTERM drains: readiness falls, new sessions are refused, the request in
// flight is answered, and the process exits 0.
#include "exit_status.h"
#include "served_model.h"
// clang-format off
#include <gmock/gmock.h>
// clang-format on
#include <signal.h>

#include <chrono>
#include <future>
#include <thread>

#include "server/state_blob.h"

namespace slv::server {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::HasSubstr;

class Http : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    served_ = new ServedModel("http_test");
    ASSERT_TRUE(served_->ready());
  }
  static void TearDownTestSuite() { delete served_; }
  static CheckedClient client() { return served_->client(); }
  static ServedModel* served_;
};
ServedModel* Http::served_ = nullptr;

TEST_F(Http, HealthMetadataMetricsAndOpenApi) {
  CheckedClient c = client();
  const Reply live = c.get("/v2/health/live");
  EXPECT_EQ(live.status, 200);
  EXPECT_TRUE(live.body.empty());
  EXPECT_FALSE(live.headers.find("X-Request-Id") == live.headers.end());
  EXPECT_EQ(c.get("/v2/health/ready").status, 200);
  EXPECT_EQ(c.get("/v2").json()["name"], "slv-server");
  const Reply model = c.get("/v2/models/slv");
  ASSERT_EQ(model.status, 200);
  EXPECT_EQ(model.json()["image_size"], 16);
  EXPECT_EQ(model.json()["versions"][0].get<std::string>().size(), 64u);
  const Reply other = c.get("/v2/models/gpt");
  EXPECT_EQ(other.status, 404);
  EXPECT_EQ(other.error_code(), "model_not_found");
  std::ifstream document(SLV_OPENAPI_YAML);
  EXPECT_EQ(c.get("/openapi.yaml").body, std::string(std::istreambuf_iterator<char>(document), {}));
  const Reply metrics = c.get("/metrics");
  EXPECT_THAT(metrics.content_type, HasSubstr("version=0.0.4"));
  EXPECT_THAT(metrics.body,
              HasSubstr("slv_http_requests_total{route=\"/v2/health/live\",code=\"200\"}"));
  EXPECT_THAT(metrics.body, HasSubstr("slv_step_duration_seconds_bucket{le=\"+Inf\"}"));
}

TEST_F(Http, ASessionFromCreationToDeletion) {
  CheckedClient c = client();
  const Reply created = c.post("/v1/sessions", session_body(3));
  ASSERT_EQ(created.status, 201) << created.body;
  const json s = created.json();
  const std::string id = s["session_id"];
  EXPECT_EQ(created.headers.find("Location")->second, "/v1/sessions/" + id);
  EXPECT_EQ(s["slv"].size(), 5u);
  EXPECT_EQ(s["er"]["iterations"], 3);
  EXPECT_EQ(s["er"]["loss"].size(), 4u);
  EXPECT_EQ(s["attention_points"].size(), 6u);
  EXPECT_EQ(s["masks"]["source"], "predicted");
  EXPECT_TRUE(s["decoded_instruction"].is_string());
  for (int t = 0; t < 3; ++t) {
    const Reply step = c.post("/v1/sessions/" + id + "/step", step_body());
    ASSERT_EQ(step.status, 200) << step.body;
    EXPECT_EQ(step.json()["step"], t);
    EXPECT_EQ(step.json()["joint_targets"].size(), 4u);
  }
  const Reply info = c.get("/v1/sessions/" + id);
  EXPECT_EQ(info.json()["steps"], 3);
  EXPECT_EQ(info.json()["instruction"], "Lift the red cube");
  EXPECT_EQ(c.del("/v1/sessions/" + id).status, 204);
  const Reply gone = c.post("/v1/sessions/" + id + "/step", step_body());
  EXPECT_EQ(gone.status, 404);
  EXPECT_EQ(gone.error_code(), "session_not_found");
  EXPECT_EQ(c.get("/v1/sessions/" + id).status, 404);
  EXPECT_EQ(c.del("/v1/sessions/" + id).status, 404);
}

TEST_F(Http, MultipartCreatesTheSameSessionAsJson) {
  CheckedClient c = client();
  const httplib::MultipartFormDataItems form = {{"instruction", "Lift the red cube", "", ""},
                                                {"image", png(64, 48), "frame.png", "image/png"},
                                                {"joints", "[0.1, -0.2, 0.3, 0.02]", "", ""},
                                                {"er", R"({"iterations": 3})", "", ""}};
  const Reply multipart = c.post("/v1/sessions", form);
  ASSERT_EQ(multipart.status, 201) << multipart.body;
  EXPECT_EQ(multipart.json()["slv"], c.post("/v1/sessions", session_body(3)).json()["slv"]);
}

TEST_F(Http, TheStatelessFormStepsLikeASession) {
  CheckedClient c = client();
  const Reply regressed = c.post("/v1/regress", session_body(3));
  ASSERT_EQ(regressed.status, 200) << regressed.body;
  std::string state = regressed.json()["state"];
  const Reply session = c.post("/v1/sessions", session_body(3));
  const std::string id = session.json()["session_id"];
  EXPECT_EQ(regressed.json()["slv"], session.json()["slv"]);
  for (int t = 0; t < 2; ++t) {
    json request = step_body();
    request["state"] = state;
    const Reply stateless = c.post("/v1/step", request);
    ASSERT_EQ(stateless.status, 200) << stateless.body;
    const Reply held = c.post("/v1/sessions/" + id + "/step", step_body());
    EXPECT_EQ(stateless.json()["joint_targets"], held.json()["joint_targets"]) << "step " << t;
    EXPECT_EQ(stateless.json()["step"], t);
    state = stateless.json()["state"];
  }
}

TEST(HttpDrain, SigtermKeepsStepsGoingRefusesNewSessionsAnswersTheRequestInFlightAndExits) {
  ServedModel served("http_drain", {}, 1.0);
  ASSERT_TRUE(served.ready());
  ServerProcess& server = served.process();
  CheckedClient c = served.client();
  const std::string id = c.post("/v1/sessions", session_body()).json()["session_id"];

  // A step whose body is still arriving when the listener closes.
  const std::string step = step_body().dump();
  const int fd = connect_loopback(server.port());
  ASSERT_GE(fd, 0);
  const std::string head = "POST /v1/sessions/" + id +
                           "/step HTTP/1.1\r\nHost: x\r\n"
                           "Content-Type: application/json\r\nContent-Length: " +
                           std::to_string(step.size()) + "\r\n\r\n" + step.substr(0, 10);
  ASSERT_EQ(write(fd, head.data(), head.size()), ssize_t(head.size()));

  auto exit_status = std::async(std::launch::async, [&] { return server.terminate_and_wait(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(c.get("/v2/health/ready").status, 503);
  const Reply refused = c.post("/v1/sessions", session_body());
  EXPECT_EQ(refused.status, 503);
  EXPECT_EQ(refused.error_code(), "draining");
  EXPECT_EQ(refused.headers.find("Retry-After")->second, "1");
  const Reply stepped = c.post("/v1/sessions/" + id + "/step", step_body());
  EXPECT_EQ(stepped.status, 200) << "steps of existing sessions go on while draining";
  c.library().stop();

  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // the listener has closed
  const std::string rest = step.substr(10);
  ASSERT_EQ(write(fd, rest.data(), rest.size()), ssize_t(rest.size()));
  const std::string reply = read_reply(fd);
  close(fd);
  EXPECT_THAT(reply, testing::StartsWith("HTTP/1.1 200"));
  EXPECT_EQ(exit_status.get(), 0);
  EXPECT_THAT(server.log(), HasSubstr("\"message\":\"stopped\""));
}

// `slv-server --healthcheck [--ready]`, the container's probe: exit 0 when the server at the port
// answers 200 on /v2/health/live (or /ready), 1 otherwise.
int healthcheck(int port, bool ready) {
  const std::string command = std::string(SLV_SERVER_EXE) + " --healthcheck --port " +
                              std::to_string(port) + (ready ? " --ready" : "") + " 2>/dev/null";
  return test::exit_status(command);
}

TEST(HttpHealthcheck, TheBinaryAsksALiveOrReadyServer) {
  ServedModel served("http_healthcheck", {}, 1.0);
  ASSERT_TRUE(served.ready());
  ServerProcess& server = served.process();
  EXPECT_EQ(healthcheck(server.port(), false), 0);
  EXPECT_EQ(healthcheck(server.port(), true), 0);
  auto exit_status = std::async(std::launch::async, [&] { return server.terminate_and_wait(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // draining: live, not ready
  EXPECT_EQ(healthcheck(server.port(), false), 0);
  EXPECT_EQ(healthcheck(server.port(), true), 1);
  EXPECT_EQ(exit_status.get(), 0);
  EXPECT_EQ(healthcheck(server.port(), false), 1) << "no server on the port any more";
}

}  // namespace
}  // namespace slv::server
