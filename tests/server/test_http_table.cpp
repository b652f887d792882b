// Bad requests against the real slv-server: each of a table of more than 40 gets its exact status
// and error code, every answer agrees with api/openapi.yaml, the server still answers after each,
// and a healthy session stepping beside the table all along gets the very answers it gets alone.
// The API key, when set, guards the model routes only.
#include "served_model.h"
// clang-format off
#include <gmock/gmock.h>
// clang-format on

#include <atomic>
#include <functional>
#include <thread>

#include "server/state_blob.h"

namespace slv::server {
namespace {

using json = nlohmann::json;

// What the table's requests may refer to: a live session, a deleted one, a valid state blob.
struct Context {
  std::string session, deleted, state, model_version;
};

struct BadRequest {
  std::string name;
  std::function<std::string(const Context&)> request;  // the whole HTTP request
  int status;
  std::string code;
  bool documented = true;  // the path and method are in the document (else: only the Error body)
};

std::string http(const std::string& method, const std::string& path, const std::string& type,
                 const std::string& body, const std::string& headers = "") {
  std::string r = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!type.empty()) r += "Content-Type: " + type + "\r\n";
  if (method == "POST" || method == "PUT")
    r += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  return r + headers + "\r\n" + body;
}

// A POST of JSON text.
std::function<std::string(const Context&)> post_json(const std::string& path, std::string text) {
  return [=](const Context&) { return http("POST", path, "application/json", text); };
}

// A POST of a good body edited by `edit`, to a path made from the context.
std::function<std::string(const Context&)> post_edited(
    std::function<std::string(const Context&)> path, json good,
    std::function<void(json&, const Context&)> edit) {
  return [=](const Context& c) {
    json body = good;
    edit(body, c);
    return http("POST", path(c), "application/json", body.dump());
  };
}

std::function<std::string(const Context&)> sessions(std::function<void(json&)> edit) {
  return post_edited([](const Context&) { return "/v1/sessions"; }, session_body(),
                     [=](json& j, const Context&) { edit(j); });
}

std::function<std::string(const Context&)> session_step(
    std::function<void(json&, const Context&)> edit) {
  return post_edited([](const Context& c) { return "/v1/sessions/" + c.session + "/step"; },
                     step_body(), edit);
}

std::function<std::string(const Context&)> stateless_step(
    std::function<void(json&, const Context&)> edit) {
  return post_edited([](const Context&) { return "/v1/step"; }, step_body(),
                     [=](json& j, const Context& c) {
                       j["state"] = c.state;
                       edit(j, c);
                     });
}

std::string multipart(const std::string& path, const std::vector<std::array<std::string, 2>>& parts,
                      const std::string& boundary = "slvboundary") {
  std::string body;
  for (const auto& [name, value] : parts)
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"\r\n\r\n" +
            value + "\r\n";
  body += "--" + boundary + "--\r\n";
  return http("POST", path, "multipart/form-data; boundary=" + boundary, body);
}

// A PNG whose header promises `width` x `height`: the rest of the file is never read.
std::string png_claiming(uint32_t width, uint32_t height) {
  std::string bytes = png(8, 8);
  for (int i = 0; i < 4; ++i) {
    bytes[16 + i] = char(width >> (24 - 8 * i));
    bytes[20 + i] = char(height >> (24 - 8 * i));
  }
  return bytes;
}

// 20 megapixels of one colour: about 60 kB as PNG, 60 MB decoded.
std::string decompression_bomb() {
  const std::vector<uint8_t> bytes =
      encode_png(Image{5000, 4000, std::vector<uint8_t>(60'000'000)});
  return {bytes.begin(), bytes.end()};
}

std::vector<BadRequest> table() {
  const std::string bomb = b64(decompression_bomb());
  std::vector<BadRequest> t = {
      // The body as JSON.
      {"truncated JSON", post_json("/v1/sessions", "{\"instruction\":"), 400, "invalid_json"},
      {"JSON nested 200000 deep",
       post_json("/v1/sessions",
                 "{\"x\": " + std::string(200000, '[') + std::string(200000, ']') + "}"),
       400, "invalid_json"},
      {"multipart joints nested 200000 deep",
       [](const Context&) {
         return multipart("/v1/sessions",
                          {{"joints", std::string(200000, '[') + std::string(200000, ']')}});
       },
       400, "invalid_json"},
      {"a JSON array", post_json("/v1/sessions", "[1, 2]"), 400, "invalid_json"},
      {"an empty body", post_json("/v1/sessions", ""), 400, "invalid_json"},
      {"binary garbage", post_json("/v1/sessions", "\x89PNG\r\n\x1a\n\xff"), 400, "invalid_json"},
      {"NaN", post_json("/v1/sessions", R"({"instruction": "Lift", "joints": [NaN, 0, 0, 0]})"),
       400, "invalid_json"},
      {"a number beyond double",
       post_json("/v1/sessions", R"({"instruction": "Lift", "joints": [1e999, 0, 0, 0]})"), 400,
       "invalid_json"},
      {"invalid UTF-8 in a string", post_json("/v1/sessions", "{\"instruction\": \"\xc3\x28\"}"),
       400, "invalid_json"},
      // Fields.
      {"no instruction", sessions([](json& j) { j.erase("instruction"); }), 400, "missing_field"},
      {"instruction a number", sessions([](json& j) { j["instruction"] = 3; }), 400,
       "invalid_field"},
      {"empty instruction", sessions([](json& j) { j["instruction"] = ""; }), 400, "invalid_field"},
      {"instruction of 501 bytes",
       sessions([](json& j) { j["instruction"] = std::string(501, 'x'); }), 400, "invalid_field"},
      {"no image", sessions([](json& j) { j.erase("image"); }), 400, "missing_field"},
      {"image an object", sessions([](json& j) { j["image"] = json::object(); }), 400,
       "invalid_field"},
      {"bad base64", sessions([](json& j) { j["image"] = "@@@@"; }), 400, "invalid_base64"},
      {"base64 of text", sessions([](json& j) { j["image"] = b64("not an image at all"); }), 400,
       "invalid_image"},
      {"zero bytes of image", sessions([](json& j) { j["image"] = ""; }), 400, "invalid_image"},
      {"a 0x0 PNG", sessions([](json& j) { j["image"] = b64(png_claiming(0, 0)); }), 400,
       "invalid_image"},
      {"a truncated PNG", sessions([](json& j) { j["image"] = b64(png(64, 48).substr(0, 60)); }),
       400, "invalid_image"},
      {"a JPEG that stops after its start",
       sessions([](json& j) { j["image"] = b64("\xff\xd8\xff\xe0\x00\x10JFIF"); }), 400,
       "invalid_image"},
      {"a PNG header of 100000x100000",
       sessions([](json& j) { j["image"] = b64(png_claiming(100000, 100000)); }), 413,
       "image_too_large"},
      {"a decompression bomb", sessions([bomb](json& j) { j["image"] = bomb; }), 413,
       "image_too_large"},
      {"no joints", sessions([](json& j) { j.erase("joints"); }), 400, "missing_field"},
      {"joints as text", sessions([](json& j) { j["joints"] = "0 0 0 0"; }), 400, "invalid_field"},
      {"three joints", sessions([](json& j) {
         j["joints"] = {0, 0, 0};
       }),
       400, "invalid_field"},
      {"a joint as a string", sessions([](json& j) {
         j["joints"] = {0, "0", 0, 0};
       }),
       400, "invalid_field"},
      {"a null joint", sessions([](json& j) {
         j["joints"] = {0, nullptr, 0, 0};
       }),
       400, "invalid_field"},
      {"a joint out of range", sessions([](json& j) {
         j["joints"] = {0, 0, 0, 1.0};
       }),
       400, "invalid_field"},
      {"a huge joint", sessions([](json& j) {
         j["joints"] = {1e308, 0, 0, 0};
       }),
       400, "invalid_field"},
      {"an unknown field", sessions([](json& j) { j["speed"] = 2; }), 400, "unknown_field"},
      {"one mask of two", sessions([](json& j) { j["mask_b"] = b64(png(16, 16)); }), 400,
       "invalid_field"},
      {"masks not images", sessions([](json& j) { j["mask_b"] = j["mask_c"] = b64("mask"); }), 400,
       "invalid_image"},
      {"er not an object", sessions([](json& j) { j["er"] = 5; }), 400, "invalid_field"},
      {"er iterations -1", sessions([](json& j) {
         j["er"] = {{"iterations", -1}};
       }),
       400, "invalid_field"},
      {"er iterations 2^40", sessions([](json& j) {
         j["er"] = {{"iterations", int64_t(1) << 40}};
       }),
       400, "invalid_field"},
      {"er iterations 2.5", sessions([](json& j) {
         j["er"] = {{"iterations", 2.5}};
       }),
       400, "invalid_field"},
      {"er learning rate 0", sessions([](json& j) {
         j["er"] = {{"learning_rate", 0}};
       }),
       400, "invalid_field"},
      {"er unknown option", sessions([](json& j) {
         j["er"] = {{"momentum", 0.9}};
       }),
       400, "unknown_field"},
      // Multipart bodies.
      {"multipart joints not JSON",
       [](const Context&) {
         return multipart(
             "/v1/sessions",
             {{"instruction", "Lift the red cube"}, {"image", png(32, 32)}, {"joints", "[0,"}});
       },
       400, "invalid_json"},
      {"multipart field twice",
       [](const Context&) {
         return multipart("/v1/sessions", {{"instruction", "Lift"}, {"instruction", "Roll"}});
       },
       400, "invalid_field"},
      {"multipart image not an image",
       [](const Context&) {
         return multipart("/v1/sessions", {{"instruction", "Lift the red cube"},
                                           {"image", "GIF89a"},
                                           {"joints", "[0.1, -0.2, 0.3, 0.02]"}});
       },
       400, "invalid_image"},
      {"multipart instruction not UTF-8",
       [](const Context&) {
         return multipart("/v1/sessions", {{"instruction", "\xff\xfe"}});
       },
       400, "invalid_field"},
      // The HTTP layer.
      {"text/plain",
       [](const Context&) {
         return http("POST", "/v1/sessions", "text/plain", session_body().dump());
       },
       415, "unsupported_media_type"},
      {"no Content-Type",
       [](const Context&) { return http("POST", "/v1/sessions", "", session_body().dump()); }, 415,
       "unsupported_media_type"},
      {"a chunked body",
       [](const Context&) {
         return "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n";
       },
       411, "length_required"},
      {"a POST without Content-Length",
       [](const Context&) {
         return std::string(
             "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\r\n");
       },
       411, "length_required"},
      {"a gzip body",
       [](const Context&) {
         return http("POST", "/v1/sessions", "application/json", "{}",
                     "Content-Encoding: gzip\r\n");
       },
       415, "unsupported_encoding"},
      {"Content-Length not a number",
       [](const Context&) {
         return std::string(
             "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
             "Content-Length: 1e3\r\n\r\n{}");
       },
       400, "bad_request"},
      {"a body declared over the limit",
       [](const Context&) {
         return std::string(
             "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
             "Content-Length: 9000000\r\n\r\n{}");
       },
       413, "payload_too_large"},
      // Sessions.
      {"step of an unknown session",
       post_edited([](const Context&) { return "/v1/sessions/" + std::string(32, 'a') + "/step"; },
                   step_body(), [](json&, const Context&) {}),
       404, "session_not_found"},
      {"step of a deleted session",
       post_edited([](const Context& c) { return "/v1/sessions/" + c.deleted + "/step"; },
                   step_body(), [](json&, const Context&) {}),
       404, "session_not_found"},
      {"GET of a deleted session",
       [](const Context& c) { return http("GET", "/v1/sessions/" + c.deleted, "", ""); }, 404,
       "session_not_found"},
      {"DELETE of a deleted session",
       [](const Context& c) { return http("DELETE", "/v1/sessions/" + c.deleted, "", ""); }, 404,
       "session_not_found"},
      {"a session id that is no id",
       [](const Context&) { return http("GET", "/v1/sessions/ZZZ", "", ""); }, 404,
       "session_not_found", false},
      {"a path that climbs out",
       [](const Context&) { return http("GET", "/v1/sessions/..%2F..%2Fetc%2Fpasswd", "", ""); },
       404, "not_found", false},
      {"a session step with an instruction",
       session_step([](json& j, const Context&) { j["instruction"] = "Roll"; }), 400,
       "unknown_field"},
      {"a session step without image",
       session_step([](json& j, const Context&) { j.erase("image"); }), 400, "missing_field"},
      {"a session step with a NaN joint",
       [](const Context& c) {
         return http("POST", "/v1/sessions/" + c.session + "/step", "application/json",
                     R"({"image": ")" + b64(png(8, 8)) + R"(", "joints": [0, NaN, 0, 0]})");
       },
       400, "invalid_json"},
      // The stateless form.
      {"a stateless step without state",
       stateless_step([](json& j, const Context&) { j.erase("state"); }), 400, "missing_field"},
      {"a state not a string", stateless_step([](json& j, const Context&) {
         j["state"] = {1, 2};
       }),
       400, "invalid_field"},
      {"a state of garbage",
       stateless_step([](json& j, const Context&) { j["state"] = "garbage"; }), 400,
       "invalid_state"},
      {"a tampered state", stateless_step([](json& j, const Context& c) {
         std::string s = c.state;
         s[s.size() / 2] = s[s.size() / 2] == 'A' ? 'B' : 'A';
         j["state"] = s;
       }),
       400, "invalid_state"},
      {"a state of another model", stateless_step([](json& j, const Context&) {
         j["state"] = StateCodec(std::string(64, 'f'), "test-key").encode(EpisodeState{});
       }),
       409, "state_model_mismatch"},
      {"a state signed with another key", stateless_step([](json& j, const Context& c) {
         j["state"] = StateCodec(c.model_version, "other-key").encode(EpisodeState{});
       }),
       400, "invalid_state"},
      // Routes.
      {"an unknown route", [](const Context&) { return http("GET", "/v1/nothing", "", ""); }, 404,
       "not_found", false},
      {"PUT on sessions",
       [](const Context&) { return http("PUT", "/v1/sessions", "application/json", "{}"); }, 404,
       "not_found", false},
      {"an unknown model", [](const Context&) { return http("GET", "/v2/models/gpt", "", ""); },
       404, "model_not_found"},
      {"a request line of garbage", [](const Context&) { return std::string("GARBAGE\r\n\r\n"); },
       400, "bad_request", false},
  };
  return t;
}

TEST(HttpBadRequests, EachGetsItsStatusAndCodeTheServerAnswersAndAHealthySessionIsUnaffected) {
  ServedModel served("http_table");
  ASSERT_TRUE(served.ready());
  CheckedClient client = served.client();
  Context context;
  context.session = client.post("/v1/sessions", session_body()).json()["session_id"];
  context.deleted = client.post("/v1/sessions", session_body()).json()["session_id"];
  ASSERT_EQ(client.del("/v1/sessions/" + context.deleted).status, 204);
  context.state = client.post("/v1/regress", session_body()).json()["state"];
  context.model_version = client.get("/v2/models/slv").json()["versions"][0];

  // A healthy session steps beside the table all along, on its own connection.
  const std::string healthy = client.post("/v1/sessions", session_body(3, 5)).json()["session_id"];
  std::atomic<bool> table_done{false};
  std::vector<json> healthy_targets;
  std::thread beside([&] {
    CheckedClient own = served.client();
    for (int t = 0; !table_done || t < 3; ++t) {
      const Reply r = own.post("/v1/sessions/" + healthy + "/step", step_body(t));
      if (r.status != 200) {
        ADD_FAILURE() << "the healthy session's step " << t << " got " << r.status << " " << r.body;
        return;
      }
      healthy_targets.push_back(r.json()["joint_targets"]);
    }
  });

  const std::vector<BadRequest> requests = table();
  EXPECT_GE(requests.size(), 40u);
  for (const BadRequest& b : requests) {
    const std::string raw = b.request(context);
    const Reply r = b.documented ? client.raw(raw) : parse_reply(raw_exchange(served.port(), raw));
    EXPECT_EQ(r.status, b.status) << b.name << ": " << r.body;
    EXPECT_EQ(r.error_code(), b.code) << b.name << ": " << r.body;
    if (!b.documented)
      for (const std::string& problem :
           served.api().check_value("#/components/schemas/Error", r.json()))
        ADD_FAILURE() << b.name << ": " << problem;
    EXPECT_EQ(client.get("/v2/health/live").status, 200) << "after " << b.name;
  }
  table_done = true;
  beside.join();

  // The same session alone, now: the same targets step by step.
  const std::string alone = client.post("/v1/sessions", session_body(3, 5)).json()["session_id"];
  for (size_t t = 0; t < healthy_targets.size(); ++t)
    EXPECT_EQ(
        client.post("/v1/sessions/" + alone + "/step", step_body(int(t))).json()["joint_targets"],
        healthy_targets[t])
        << "step " << t;
  EXPECT_EQ(client.post("/v1/sessions/" + context.session + "/step", step_body()).json()["step"], 0)
      << "the session the table stepped badly has taken no step";
  EXPECT_THAT(served.process().log(), testing::Not(testing::HasSubstr("\"level\":\"error\"")));
}

TEST(HttpApiKey, GuardsTheModelRoutesOnly) {
  ServedModel served("http_api_key", {"--api-key", "s3cret"});
  ASSERT_TRUE(served.ready());
  CheckedClient client = served.client();
  const Reply refused = client.post("/v1/sessions", session_body());
  EXPECT_EQ(refused.status, 401);
  EXPECT_EQ(refused.error_code(), "unauthorized");
  client.library().set_default_headers({{"Authorization", "Bearer s3cres"}});
  EXPECT_EQ(client.post("/v1/regress", session_body()).status, 401);
  client.library().set_default_headers({{"Authorization", "Bearer s3cret"}});
  EXPECT_EQ(client.post("/v1/sessions", session_body()).status, 201);
  client.library().set_default_headers({});
  EXPECT_EQ(client.get("/v2/health/ready").status, 200);
  EXPECT_EQ(client.get("/v2/models/slv").status, 200);
  EXPECT_EQ(client.get("/metrics").status, 200);
}

}  // namespace
}  // namespace slv::server
