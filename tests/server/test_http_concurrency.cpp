// Concurrency against the real slv-server: 16 clients, each with an episode of its own (8 in the
// session form, 8 in the stateless form, different instructions, images and joints), stepping at
// once give exactly the answers the same episodes give one after another. Every answer agrees
// with api/openapi.yaml.
#include <thread>

#include "served_model.h"

namespace slv::server {
namespace {

using json = nlohmann::json;

constexpr int kClients = 16, kSteps = 8;

// One client's episode: the regression, then each step's answer without its timings.
std::vector<json> run_episode(CheckedClient& client, int index) {
  const bool stateless = index % 2 == 1;
  json request = session_body(2, index);
  const char* instructions[] = {"Lift the red cube", "Roll the blue cube",
                                "Stack the green cube on the red cube"};
  request["instruction"] = instructions[index % 3];
  const Reply created = client.post(stateless ? "/v1/regress" : "/v1/sessions", request);
  if (created.status != (stateless ? 200 : 201)) {
    ADD_FAILURE() << "client " << index << ": " << created.status << " " << created.body;
    return {};
  }
  json regression = created.json();
  std::vector<json> answers = {regression["slv"], regression["er"]["loss"]};
  std::string state = stateless ? regression["state"].get<std::string>() : "";
  const std::string id = stateless ? "" : regression["session_id"].get<std::string>();
  for (int t = 0; t < kSteps; ++t) {
    json step = step_body(index + 3 * t);
    if (stateless) step["state"] = state;
    const Reply r = client.post(stateless ? "/v1/step" : "/v1/sessions/" + id + "/step", step);
    if (r.status != 200) {
      ADD_FAILURE() << "client " << index << " step " << t << ": " << r.status << " " << r.body;
      return answers;
    }
    json answer = r.json();
    if (stateless) state = answer["state"];  // kept in the answer: it must match too
    answer.erase("timings_ms");
    answer.erase("session_id");  // differs between the runs
    answers.push_back(answer);
  }
  return answers;
}

TEST(HttpConcurrency, SixteenClientsAtOnceGetWhatTheyGetOneAfterAnother) {
  ServedModel served("http_concurrency", {"--http-threads", std::to_string(kClients + 1)});
  ASSERT_TRUE(served.ready());

  std::vector<std::vector<json>> sequential(kClients), concurrent(kClients);
  {
    CheckedClient client = served.client();
    for (int i = 0; i < kClients; ++i) sequential[i] = run_episode(client, i);
  }
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i)
    clients.emplace_back([&, i] {
      CheckedClient client = served.client();
      concurrent[i] = run_episode(client, i);
    });
  for (std::thread& c : clients) c.join();

  for (int i = 0; i < kClients; ++i) {
    ASSERT_EQ(sequential[i].size(), size_t(2 + kSteps)) << "client " << i;
    EXPECT_EQ(concurrent[i], sequential[i]) << "client " << i;
  }
  // The episodes differ from each other, so a mix-up between them would show.
  EXPECT_NE(sequential[0][2]["joint_targets"], sequential[2][2]["joint_targets"]);
  EXPECT_NE(sequential[0][0], sequential[1][0]);
}

}  // namespace
}  // namespace slv::server
