// slv-server end to end: the built binary on an ephemeral port with a small random model. Every
// route answers as api/openapi.yaml says; requests the HTTP layer must refuse before reading them
// (chunked, compressed, oversized, unlengthed) get their exact status and code, and the server
// answers afterwards; SIGTERM drains: readiness falls, new sessions are refused, the request in
// flight is answered, and the process exits 0.
#include "small_bundle.h"
// After every Eigen header: httplib.h pulls in <resolv.h>, whose `_res` macro breaks them.
#include "server_process.h"
// clang-format off
#include <httplib.h>
// clang-format on
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "io/base64.h"
#include "server/state_blob.h"

namespace slv::server {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::HasSubstr;

std::string png(int width, int height) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(180, 210, 230));
  cv::rectangle(image, {width / 4, height / 3}, {width / 3, height / 2}, cv::Scalar(40, 50, 200),
                cv::FILLED);
  std::vector<uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  return {bytes.begin(), bytes.end()};
}

std::string b64(const std::string& bytes) {
  return base64_encode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

json session_body(int iterations = 3) {
  return {{"instruction", "Lift the red cube"},
          {"image", b64(png(64, 48))},
          {"joints", {0.1, -0.2, 0.3, 0.02}},
          {"er", {{"iterations", iterations}}}};
}

json step_body() {
  return {{"image", b64(png(64, 48))}, {"joints", {0.1, -0.2, 0.3, 0.02}}};
}

// A TCP connection to the server on loopback, with a 5 s receive timeout; -1 if it fails.
int connect_loopback(int port) {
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
std::string read_reply(int fd) {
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
std::string raw_exchange(int port, const std::string& request) {
  const int fd = connect_loopback(port);
  if (fd < 0) return "";
  (void)!write(fd, request.data(), request.size());
  const std::string reply = read_reply(fd);
  close(fd);
  return reply;
}

class Http : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs each test as a process of its own, in parallel: each needs its own folder.
    dir_ = new std::string(testing::TempDir() + "/slv_http_test_" + std::to_string(getpid()));
    fs::remove_all(*dir_);
    LoadedBundle b = small_bundle();
    save_bundle(*dir_ + "/bundle", *b.model, b.tokenizer, b.info, DType::F32);
    server_ = new ServerProcess(*dir_ + "/bundle", *dir_ + "/server.log");
    ASSERT_TRUE(server_->wait_ready());
  }
  static void TearDownTestSuite() {
    delete server_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  httplib::Client client() const { return httplib::Client("127.0.0.1", server_->port()); }
  static json body(const httplib::Result& r) {
    if (!r) {
      ADD_FAILURE() << "no answer: " << httplib::to_string(r.error());
      return json::object();
    }
    return json::parse(r->body, nullptr, false);
  }

  static std::string* dir_;
  static ServerProcess* server_;
};
std::string* Http::dir_ = nullptr;
ServerProcess* Http::server_ = nullptr;

TEST_F(Http, HealthMetadataMetricsAndOpenApi) {
  httplib::Client c = client();
  auto live = c.Get("/v2/health/live");
  ASSERT_TRUE(live);
  EXPECT_EQ(live->status, 200);
  EXPECT_TRUE(live->body.empty());
  EXPECT_EQ(c.Get("/v2/health/ready")->status, 200);
  auto server = c.Get("/v2");
  EXPECT_EQ(body(server)["name"], "slv-server");
  auto model = c.Get("/v2/models/slv");
  ASSERT_EQ(model->status, 200);
  EXPECT_EQ(body(model)["image_size"], 16);
  EXPECT_EQ(body(model)["versions"][0].get<std::string>().size(), 64u);
  auto other = c.Get("/v2/models/gpt");
  EXPECT_EQ(other->status, 404);
  EXPECT_EQ(body(other)["error"]["code"], "model_not_found");
  auto api = c.Get("/openapi.yaml");
  EXPECT_THAT(api->body, testing::StartsWith("openapi: 3.0.3"));
  auto metrics = c.Get("/metrics");
  EXPECT_THAT(metrics->get_header_value("Content-Type"), HasSubstr("version=0.0.4"));
  EXPECT_THAT(metrics->body,
              HasSubstr("slv_http_requests_total{route=\"/v2/health/live\",code=\"200\"}"));
  EXPECT_THAT(metrics->body, HasSubstr("slv_step_duration_seconds_bucket{le=\"+Inf\"}"));
  EXPECT_FALSE(live->get_header_value("X-Request-Id").empty());
}

TEST_F(Http, ASessionFromCreationToDeletion) {
  httplib::Client c = client();
  auto created = c.Post("/v1/sessions", session_body(3).dump(), "application/json");
  ASSERT_EQ(created->status, 201) << created->body;
  const json s = body(created);
  const std::string id = s["session_id"];
  EXPECT_EQ(created->get_header_value("Location"), "/v1/sessions/" + id);
  EXPECT_EQ(s["slv"].size(), 5u);
  EXPECT_EQ(s["er"]["iterations"], 3);
  EXPECT_EQ(s["er"]["loss"].size(), 4u);
  EXPECT_EQ(s["attention_points"].size(), 6u);
  EXPECT_EQ(s["masks"]["source"], "predicted");
  EXPECT_TRUE(s["decoded_instruction"].is_string());
  for (int t = 0; t < 3; ++t) {
    auto step = c.Post("/v1/sessions/" + id + "/step", step_body().dump(), "application/json");
    ASSERT_EQ(step->status, 200) << step->body;
    EXPECT_EQ(body(step)["step"], t);
    EXPECT_EQ(body(step)["joint_targets"].size(), 4u);
  }
  auto info = c.Get("/v1/sessions/" + id);
  EXPECT_EQ(body(info)["steps"], 3);
  EXPECT_EQ(body(info)["instruction"], "Lift the red cube");
  EXPECT_EQ(c.Delete("/v1/sessions/" + id)->status, 204);
  auto gone = c.Post("/v1/sessions/" + id + "/step", step_body().dump(), "application/json");
  EXPECT_EQ(gone->status, 404);
  EXPECT_EQ(body(gone)["error"]["code"], "session_not_found");
  EXPECT_EQ(c.Get("/v1/sessions/" + id)->status, 404);
  EXPECT_EQ(c.Delete("/v1/sessions/" + id)->status, 404);
}

TEST_F(Http, MultipartCreatesTheSameSessionAsJson) {
  httplib::Client c = client();
  const httplib::MultipartFormDataItems form = {{"instruction", "Lift the red cube", "", ""},
                                                {"image", png(64, 48), "frame.png", "image/png"},
                                                {"joints", "[0.1, -0.2, 0.3, 0.02]", "", ""},
                                                {"er", R"({"iterations": 3})", "", ""}};
  auto multipart = c.Post("/v1/sessions", form);
  ASSERT_EQ(multipart->status, 201) << multipart->body;
  auto plain = c.Post("/v1/sessions", session_body(3).dump(), "application/json");
  EXPECT_EQ(body(multipart)["slv"], body(plain)["slv"]);
}

TEST_F(Http, TheStatelessFormStepsLikeASession) {
  httplib::Client c = client();
  auto regressed = c.Post("/v1/regress", session_body(3).dump(), "application/json");
  ASSERT_EQ(regressed->status, 200) << regressed->body;
  std::string state = body(regressed)["state"];
  auto session = c.Post("/v1/sessions", session_body(3).dump(), "application/json");
  const std::string id = body(session)["session_id"];
  EXPECT_EQ(body(regressed)["slv"], body(session)["slv"]);
  for (int t = 0; t < 2; ++t) {
    json request = step_body();
    request["state"] = state;
    auto stateless = c.Post("/v1/step", request.dump(), "application/json");
    ASSERT_EQ(stateless->status, 200) << stateless->body;
    auto held = c.Post("/v1/sessions/" + id + "/step", step_body().dump(), "application/json");
    EXPECT_EQ(body(stateless)["joint_targets"], body(held)["joint_targets"]) << "step " << t;
    EXPECT_EQ(body(stateless)["step"], t);
    state = body(stateless)["state"];
  }
  // A blob of another model version, authenticated with the right key: 409.
  json foreign = step_body();
  foreign["state"] = StateCodec(std::string(64, 'f'), "test-key").encode(EpisodeState{});
  auto mismatch = c.Post("/v1/step", foreign.dump(), "application/json");
  EXPECT_EQ(mismatch->status, 409);
  EXPECT_EQ(body(mismatch)["error"]["code"], "state_model_mismatch");
  foreign["state"] = state.substr(0, state.size() - 8) + "AAAAAAAA";
  auto damaged = c.Post("/v1/step", foreign.dump(), "application/json");
  EXPECT_EQ(damaged->status, 400);
  EXPECT_EQ(body(damaged)["error"]["code"], "invalid_state");
}

TEST_F(Http, TheHttpLayerRefusesWhatItMustNotReadAndKeepsAnswering) {
  const int port = server_->port();
  const auto status_and_code = [](const std::string& reply) {
    const size_t body = reply.find("\r\n\r\n");
    const json j =
        body == std::string::npos ? json() : json::parse(reply.substr(body + 4), nullptr, false);
    return std::pair{reply.substr(9, 3),
                     j.is_object() ? j["error"].value("code", std::string()) : std::string()};
  };
  EXPECT_EQ(status_and_code(raw_exchange(
                port,
                "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                "Transfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n")),
            (std::pair<std::string, std::string>{"411", "length_required"}));
  EXPECT_EQ(status_and_code(raw_exchange(
                port,
                "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                "Content-Encoding: gzip\r\nContent-Length: 4\r\n\r\nabcd")),
            (std::pair<std::string, std::string>{"415", "unsupported_encoding"}));
  EXPECT_EQ(status_and_code(raw_exchange(
                port,
                "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                "Content-Length: 100000000\r\n\r\n{}")),
            (std::pair<std::string, std::string>{"413", "payload_too_large"}));
  httplib::Client c = client();
  auto wrong_type = c.Post("/v1/sessions", session_body().dump(), "text/plain");
  EXPECT_EQ(wrong_type->status, 415);
  EXPECT_EQ(body(wrong_type)["error"]["code"], "unsupported_media_type");
  auto no_route = c.Get("/v1/nothing");
  EXPECT_EQ(no_route->status, 404);
  EXPECT_EQ(body(no_route)["error"]["code"], "not_found");
  auto bad_json = c.Post("/v1/sessions", "{\"instruction\":", "application/json");
  EXPECT_EQ(bad_json->status, 400);
  EXPECT_EQ(body(bad_json)["error"]["code"], "invalid_json");
  EXPECT_EQ(c.Get("/v2/health/live")->status, 200);
  EXPECT_EQ(c.Post("/v1/sessions", session_body().dump(), "application/json")->status, 201);
}

TEST(HttpDrain, SigtermKeepsStepsGoingRefusesNewSessionsAnswersTheRequestInFlightAndExits) {
  const std::string dir = testing::TempDir() + "/slv_http_drain_" + std::to_string(getpid());
  fs::remove_all(dir);
  LoadedBundle b = small_bundle();
  save_bundle(dir + "/bundle", *b.model, b.tokenizer, b.info, DType::F32);
  ServerProcess server(dir + "/bundle", dir + "/server.log", 1.0);
  ASSERT_TRUE(server.wait_ready());
  httplib::Client c("127.0.0.1", server.port());
  const std::string id = json::parse(
      c.Post("/v1/sessions", session_body().dump(), "application/json")->body)["session_id"];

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
  EXPECT_EQ(c.Get("/v2/health/ready")->status, 503);
  auto refused = c.Post("/v1/sessions", session_body().dump(), "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 503);
  EXPECT_EQ(json::parse(refused->body)["error"]["code"], "draining");
  EXPECT_EQ(refused->get_header_value("Retry-After"), "1");
  auto stepped = c.Post("/v1/sessions/" + id + "/step", step, "application/json");
  EXPECT_EQ(stepped->status, 200) << "steps of existing sessions go on while draining";
  c.stop();

  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // the listener has closed
  const std::string rest = step.substr(10);
  ASSERT_EQ(write(fd, rest.data(), rest.size()), ssize_t(rest.size()));
  const std::string reply = read_reply(fd);
  close(fd);
  EXPECT_THAT(reply, testing::StartsWith("HTTP/1.1 200"));
  EXPECT_EQ(exit_status.get(), 0);
  EXPECT_THAT(server.log(), HasSubstr("\"message\":\"stopped\""));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace slv::server
