// The simulator's HTTP policy against the real slv-server with a random model of the default
// architecture: an episode of each task runs end to end in the session form and in the stateless
// form, the result carries the server's regression (SLV, loss per iteration, decoded instruction)
// and the steps' round trips, a server that is not there is a clear error, and one that is busy
// is asked again after its Retry-After. The README's curl examples run against the same server.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "bundle/bundle.h"
#include "exit_status.h"
#include "http_policy.h"
#include "runner.h"
#include "sim/served_sim_model.h"
#include "text/paraphrase.h"
// Last: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "server/server_process.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class HttpPolicyEpisodes : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs each test as a process of its own, in parallel: each needs its own folder.
    dir_ = testing::TempDir() + "/slv_http_policy_" + std::to_string(getpid());
    fs::remove_all(dir_);
    write_sim_bundle(dir_ + "/bundle");
    server_ = std::make_unique<server::ServerProcess>(dir_ + "/bundle", dir_ + "/server.log");
    ASSERT_TRUE(server_->wait_ready());
  }
  static void TearDownTestSuite() {
    server_.reset();
    fs::remove_all(dir_);
  }
  static EpisodeSpec spec(Task task) {
    EpisodeSpec s;
    s.goal = {task, CubeColour::Red, task == Task::Stack ? CubeColour::Blue : CubeColour::Red};
    s.layout = layout_at_slots(held_out_arrangements()[7]);
    s.instruction = canonical_instruction(s.goal);
    s.step_limit = 4;
    s.id = task_name(task);
    return s;
  }

  static inline std::string dir_;
  static inline std::unique_ptr<server::ServerProcess> server_;
};

TEST_F(HttpPolicyEpisodes, AnEpisodeOfEachTaskRunsInBothForms) {
  Scene scene;
  Renderer renderer(scene.model());
  for (bool stateless : {false, true}) {
    HttpPolicyOptions options;
    options.server = "http://127.0.0.1:" + std::to_string(server_->port());
    options.stateless = stateless;
    HttpPolicy policy(options);
    for (Task task : {Task::Lift, Task::Roll, Task::Stack}) {
      const EpisodeResult r = run_episode(scene, renderer, policy, spec(task));
      EXPECT_EQ(r.steps, 4) << task_name(task);
      const json report = result_json(r)["policy"];
      EXPECT_EQ(report["regression"]["slv"].size(), 5u);
      EXPECT_EQ(report["regression"]["er"]["loss"].size(), 4u);
      EXPECT_TRUE(report["regression"]["decoded_instruction"].is_string());
      EXPECT_EQ(report["regression"]["masks"]["rule"],
                task == Task::Stack ? "named colours" : "single region");
      EXPECT_EQ(report["step_round_trip_ms"]["steps"], 4);
      EXPECT_EQ(report["stateless"], stateless);
      EXPECT_EQ(report["retries"], 0);
    }
  }
}

// The README's server examples, run as written with the server's port in place of 8080: every
// command succeeds, no answer is an error, and the answers say what the comments promise.
TEST_F(HttpPolicyEpisodes, TheReadmeServerExamplesRunAsWritten) {
  std::ifstream in(std::string(SLV_SOURCE_DIR) + "/README.md");
  const std::string readme{std::istreambuf_iterator<char>(in), {}};
  const size_t marker = readme.find("<!-- server-examples");
  ASSERT_NE(marker, std::string::npos);
  const size_t begin = readme.find("```sh\n", marker) + 6;
  std::string script = readme.substr(begin, readme.find("```\n", begin) - begin);
  const std::string url = "SLV=http://127.0.0.1:8080";
  ASSERT_EQ(script.rfind(url, 0), 0u) << "the examples start by naming the server";
  script.replace(0, url.size(), "SLV=http://127.0.0.1:" + std::to_string(server_->port()));
  std::ofstream(dir_ + "/examples.sh") << "set -eu -o pipefail\n" << script;

  const std::string command =
      "cd " SLV_SOURCE_DIR " && bash " + dir_ + "/examples.sh > " + dir_ + "/examples.out 2>&1";
  const int status = test::exit_status(command);
  std::ifstream out_file(dir_ + "/examples.out");
  const std::string out{std::istreambuf_iterator<char>(out_file), {}};
  EXPECT_EQ(status, 0) << out;
  EXPECT_EQ(out.find("\"error\""), std::string::npos) << out;
  for (const char* expected :
       {"200\n200\n", "\"name\": \"slv-server\"", "\"image_size\": 64", "slv_sessions",
        "openapi: 3.0.3", "\"decoded_instruction\"", "\"joint_targets\"", "\n1\n204\n"})
    EXPECT_NE(out.find(expected), std::string::npos) << expected << " not in:\n" << out;
}

TEST(HttpPolicy, AServerThatIsNotThereIsAClearError) {
  HttpPolicyOptions options;
  options.server = "http://127.0.0.1:1";
  options.timeout_seconds = 1;
  HttpPolicy policy(options);
  Scene scene;
  Renderer renderer(scene.model());
  EpisodeSpec s;
  s.goal = {Task::Lift, CubeColour::Red, CubeColour::Red};
  s.layout = layout_at_slots(held_out_arrangements()[0]);
  s.instruction = "Lift the red cube";
  s.step_limit = 2;
  try {
    run_episode(scene, renderer, policy, s);
    FAIL() << "no error";
  } catch (const HttpPolicyError& e) {
    EXPECT_NE(std::string(e.what()).find("/v1/sessions"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:1"), std::string::npos) << e.what();
  }
}

// A stand-in server that refuses the first `refusals` requests as slv-server does when its queue
// is full (503, Retry-After), then opens the session.
class BusyServer {
 public:
  explicit BusyServer(int refusals) : refusals_(refusals) {
    server_.Post("/v1/sessions", [this](const httplib::Request&, httplib::Response& res) {
      if (requests_++ < refusals_) {
        res.status = 503;
        res.set_header("Retry-After", "0");
        res.set_content(R"({"error": {"code": "overloaded", "message": "busy"}})",
                        "application/json");
        return;
      }
      res.set_content(R"({"session_id": "s1"})", "application/json");
    });
    port_ = server_.bind_to_any_port("127.0.0.1");  // listening from here; the thread accepts
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~BusyServer() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  int requests() const { return requests_; }

 private:
  int refusals_;
  std::atomic<int> requests_{0};
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
};

TEST(HttpPolicy, AnOverloadedServerIsAskedAgainAfterItsRetryAfter) {
  Scene scene;
  Renderer renderer(scene.model());
  const Image image = renderer.render(scene.data(), "front", 64, 64);
  const Observation first{0, scene.joints(), &image, &scene};
  EpisodeSpec s;
  s.instruction = "Lift the red cube";
  {
    BusyServer server(2);
    HttpPolicyOptions options;
    options.server = server.url();
    HttpPolicy policy(options);
    policy.begin(s, first);  // the session form, which retries nothing else
    EXPECT_EQ(server.requests(), 3);
    EXPECT_EQ(policy.report()["retries"], 2);
  }
  BusyServer server(100);
  HttpPolicyOptions options;
  options.server = server.url();
  options.retries = 2;
  HttpPolicy policy(options);
  try {
    policy.begin(s, first);
    FAIL() << "no error";
  } catch (const HttpPolicyError& e) {
    EXPECT_EQ(e.status, 503);
    EXPECT_NE(std::string(e.what()).find("overloaded"), std::string::npos) << e.what();
  }
  EXPECT_EQ(server.requests(), 3) << "the first try and two more";
}

}  // namespace
}  // namespace slv::sim
