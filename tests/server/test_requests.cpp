// Request bodies into engine requests: good JSON and multipart bodies give the same request, and
// each bad body of the table is refused with its exact status and error code.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io/base64.h"
#include "perception/image.h"
#include "server/requests.h"

namespace slv::server {
namespace {

using json = nlohmann::json;

std::string png(int width, int height, uint8_t value = 120) {
  const std::vector<uint8_t> bytes =
      encode_png(Image{width, height, std::vector<uint8_t>(size_t(3) * width * height, value)});
  return {bytes.begin(), bytes.end()};
}

std::string b64(const std::string& bytes) {
  return base64_encode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

ModelShape shape() {
  ModelShape m;
  m.image_size = 16;
  m.joint_min = {-1, -2, 0};
  m.joint_max = {1, 2, 0.04f};
  return m;
}

json good_session() {
  return {{"instruction", "Lift the red cube"},
          {"image", b64(png(32, 24))},
          {"joints", {0.5, -1.0, 0.02}},
          {"er", {{"iterations", 5}, {"learning_rate", 0.02}}}};
}

TEST(Requests, JsonAndMultipartGiveTheSameRequest) {
  const Limits limits;
  const RegressRequest a =
      regress_request(body_from_json(good_session().dump(), limits), shape(), limits);
  EXPECT_EQ(a.instruction, "Lift the red cube");
  EXPECT_EQ(a.image.width, 32);
  EXPECT_EQ(a.joints, (std::vector<double>{0.5, -1.0, 0.02}));
  EXPECT_EQ(a.er.iterations, 5);
  EXPECT_EQ(a.er.learning_rate, 0.02);
  EXPECT_FALSE(a.masks.has_value());
  const RegressRequest b = regress_request(
      body_from_multipart({{"instruction", "Lift the red cube", "", ""},
                           {"image", png(32, 24), "image/png", "frame.png"},
                           {"joints", "[0.5, -1.0, 0.02]", "", ""},
                           {"er", R"({"iterations": 5, "learning_rate": 0.02})", "", ""}},
                          limits),
      shape(), limits);
  EXPECT_EQ(b.instruction, a.instruction);
  EXPECT_EQ(b.image.rgb, a.image.rgb);
  EXPECT_EQ(b.joints, a.joints);
  EXPECT_EQ(b.er.iterations, a.er.iterations);
}

TEST(Requests, ErStartsAndTokenCapOverrideTheModelsDefaults) {
  const Limits limits;
  ModelShape m = shape();
  m.er_defaults.starts = {{1, 1, 1, 1, 1}};
  m.er_defaults.token_loss_cap = 6;
  json body = good_session();
  EXPECT_EQ(regress_request(body_from_json(body.dump(), limits), m, limits).er.starts,
            m.er_defaults.starts);
  body["er"] = {{"starts", {{0.5, -1, 0, 2, 100}, {0, 0, 0, 0, -100}}}, {"token_loss_cap", 0}};
  const RegressRequest r = regress_request(body_from_json(body.dump(), limits), m, limits);
  EXPECT_EQ(r.er.starts,
            (std::vector<std::vector<float>>{{0.5f, -1, 0, 2, 100}, {0, 0, 0, 0, -100}}));
  EXPECT_EQ(r.er.token_loss_cap, 0);
  body["er"] = {{"iterations", 33}, {"starts", {{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}}};
  EXPECT_EQ(regress_request(body_from_json(body.dump(), limits), m, limits).er.iterations, 33);
  body["er"] = {{"starts", json::array()}};  // the paper's regression, from zero only
  EXPECT_TRUE(regress_request(body_from_json(body.dump(), limits), m, limits).er.starts.empty());
}

TEST(Requests, ClientMasksAreThresholdedAtTheModelsSize) {
  const Limits limits;
  json body = good_session();
  body["mask_b"] = b64(png(64, 64, 255));
  body["mask_c"] = b64(png(8, 8, 0));
  const RegressRequest r = regress_request(body_from_json(body.dump(), limits), shape(), limits);
  ASSERT_TRUE(r.masks.has_value());
  EXPECT_EQ(r.masks->b, std::vector<uint8_t>(256, 1));
  EXPECT_EQ(r.masks->c, std::vector<uint8_t>(256, 0));
}

struct Bad {
  const char* name;
  std::function<std::string()> body;  // JSON text
  int status;
  const char* code;
};

std::string with(const std::function<void(json&)>& edit) {
  json j = good_session();
  edit(j);
  return j.dump();
}

TEST(Requests, EveryBadBodyGetsItsStatusAndCode) {
  Limits limits;
  limits.max_image_pixels = 100 * 100;
  const Bad table[] = {
      {"not JSON", [] { return std::string("{\"instruction\": "); }, 400, "invalid_json"},
      {"not an object", [] { return std::string("[1, 2]"); }, 400, "invalid_json"},
      {"nested 100000 deep",
       [] { return "{\"joints\": " + std::string(100000, '[') + std::string(100000, ']') + "}"; },
       400, "invalid_json"},
      {"a number too large", [] { return std::string("{\"joints\": [1e999]}"); }, 400,
       "invalid_json"},
      {"invalid UTF-8", [] { return std::string("{\"instruction\": \"\xff\"}"); }, 400,
       "invalid_json"},
      {"no instruction", [] { return with([](json& j) { j.erase("instruction"); }); }, 400,
       "missing_field"},
      {"instruction a number", [] { return with([](json& j) { j["instruction"] = 7; }); }, 400,
       "invalid_field"},
      {"empty instruction", [] { return with([](json& j) { j["instruction"] = ""; }); }, 400,
       "invalid_field"},
      {"long instruction",
       [] { return with([](json& j) { j["instruction"] = std::string(501, 'a'); }); }, 400,
       "invalid_field"},
      {"no image", [] { return with([](json& j) { j.erase("image"); }); }, 400, "missing_field"},
      {"image a number", [] { return with([](json& j) { j["image"] = 1; }); }, 400,
       "invalid_field"},
      {"bad base64", [] { return with([](json& j) { j["image"] = "***"; }); }, 400,
       "invalid_base64"},
      {"not an image", [] { return with([](json& j) { j["image"] = b64("hello, world"); }); }, 400,
       "invalid_image"},
      {"empty image", [] { return with([](json& j) { j["image"] = ""; }); }, 400, "invalid_image"},
      {"truncated PNG",
       [] { return with([](json& j) { j["image"] = b64(png(32, 32).substr(0, 40)); }); }, 400,
       "invalid_image"},
      {"image over the pixel limit",
       [] { return with([](json& j) { j["image"] = b64(png(101, 100)); }); }, 413,
       "image_too_large"},
      {"no joints", [] { return with([](json& j) { j.erase("joints"); }); }, 400, "missing_field"},
      {"joints not an array", [] { return with([](json& j) { j["joints"] = "0,0,0"; }); }, 400,
       "invalid_field"},
      {"too few joints", [] { return with([](json& j) {
                                j["joints"] = {0, 0};
                              }); }, 400,
       "invalid_field"},
      {"a joint as text", [] { return with([](json& j) {
                                 j["joints"] = {0, "1", 0};
                               }); }, 400,
       "invalid_field"},
      {"a joint out of range",
       [] {
         return with([](json& j) {
           j["joints"] = {3.1, 0, 0};  // range [-1, 1]
         });
       },
       400, "invalid_field"},
      {"a huge joint", [] { return with([](json& j) {
                              j["joints"] = {1e300, 0, 0};
                            }); }, 400,
       "invalid_field"},
      {"a null joint", [] { return with([](json& j) {
                              j["joints"] = {nullptr, 0, 0};
                            }); }, 400,
       "invalid_field"},
      {"one mask only", [] { return with([](json& j) { j["mask_b"] = b64(png(16, 16)); }); }, 400,
       "invalid_field"},
      {"a mask not an image",
       [] {
         return with([](json& j) {
           j["mask_b"] = b64("x");
           j["mask_c"] = b64("x");
         });
       },
       400, "invalid_image"},
      {"er not an object", [] { return with([](json& j) { j["er"] = 10; }); }, 400,
       "invalid_field"},
      {"er iterations negative",
       [] { return with([](json& j) {
              j["er"] = {{"iterations", -1}};
            }); }, 400, "invalid_field"},
      {"er iterations too many",
       [] { return with([](json& j) {
              j["er"] = {{"iterations", 101}};
            }); }, 400, "invalid_field"},
      {"er iterations fractional",
       [] { return with([](json& j) {
              j["er"] = {{"iterations", 2.5}};
            }); }, 400, "invalid_field"},
      {"er learning rate zero",
       [] { return with([](json& j) {
              j["er"] = {{"learning_rate", 0}};
            }); }, 400,
       "invalid_field"},
      {"er starts not a list of SLVs",
       [] { return with([](json& j) {
              j["er"] = {{"starts", {1, 2}}};
            }); }, 400, "invalid_field"},
      {"er start of the wrong size",
       [] { return with([](json& j) {
              j["er"] = {{"starts", {{0, 0, 0, 0}}}};
            }); }, 400,
       "invalid_field"},
      {"er start out of range",
       [] { return with([](json& j) {
              j["er"] = {{"starts", {{0, 0, 0, 0, 101}}}};
            }); }, 400,
       "invalid_field"},
      {"er starts too many",
       [] {
         return with([](json& j) {
           j["er"] = {{"starts", json::array()}};
           for (int i = 0; i < 5; ++i) j["er"]["starts"].push_back({0, 0, 0, 0, 0});
         });
       },
       400, "invalid_field"},
      {"er iterations times the starts too many",
       [] {
         return with([](json& j) {
           j["er"] = {{"iterations", 34}, {"starts", {{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}}};
         });
       },
       400, "invalid_field"},
      {"er token loss cap negative",
       [] { return with([](json& j) {
              j["er"] = {{"token_loss_cap", -1}};
            }); }, 400,
       "invalid_field"},
      {"er unknown option", [] { return with([](json& j) {
                                   j["er"] = {{"momentum", 0.9}};
                                 }); },
       400, "unknown_field"},
      {"an unknown field", [] { return with([](json& j) { j["speed"] = 2; }); }, 400,
       "unknown_field"},
  };
  for (const Bad& b : table) {
    try {
      regress_request(body_from_json(b.body(), limits), shape(), limits);
      ADD_FAILURE() << b.name << ": accepted";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status, b.status) << b.name << ": " << e.what();
      EXPECT_EQ(e.code, b.code) << b.name << ": " << e.what();
      EXPECT_FALSE(std::string(e.what()).empty()) << b.name;
    }
  }
}

TEST(Requests, StepBodiesAllowTheStateOnlyWhenStateless) {
  const Limits limits;
  json step = {{"image", b64(png(16, 16))}, {"joints", {0, 0, 0}}};
  EXPECT_NO_THROW(step_request(body_from_json(step.dump(), limits), shape(), limits, false));
  step["state"] = "abc";
  const RequestBody body = body_from_json(step.dump(), limits);
  EXPECT_NO_THROW(step_request(body, shape(), limits, true));
  EXPECT_EQ(state_field(body), "abc");
  try {
    step_request(body, shape(), limits, false);
    ADD_FAILURE() << "a session step took a state";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.code, "unknown_field");
  }
  step.erase("state");
  try {
    state_field(body_from_json(step.dump(), limits));
    ADD_FAILURE() << "no state accepted";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.code, "missing_field");
  }
}

TEST(Requests, MultipartRefusesTwiceTheSameFieldAndInvalidText) {
  const Limits limits;
  EXPECT_THROW(body_from_multipart({{"joints", "[1]", "", ""}, {"joints", "[2]", "", ""}}, limits),
               ApiError);
  EXPECT_THROW(body_from_multipart({{"instruction", "\xc3\x28", "", ""}}, limits), ApiError);
  EXPECT_THROW(body_from_multipart({{"joints", "[1,", "", ""}}, limits), ApiError);
}

// A field name is quoted as JSON in the message, so a NUL does not cut it short and bytes that are
// not UTF-8 do not reach the error body.
TEST(Requests, AnUnknownMultipartFieldIsNamedWholeInTheMessage) {
  const Limits limits;
  const std::string nul("sp\0eed", 6), not_utf8 = std::string("sp\xff") + "eed";
  const std::string replaced = std::string("\"sp\xef\xbf\xbd") + "eed\"";  // U+FFFD
  const std::string long_name(60, 'x');  // not cut short as a value's text is
  for (const auto& [name, shown] :
       {std::pair{nul, std::string("\"sp\\u0000eed\"")}, std::pair{not_utf8, replaced},
        std::pair{long_name, "\"" + long_name + "\""}}) {
    const RequestBody body = body_from_multipart(
        {{"image", png(16, 16), "", ""}, {"joints", "[0, 0, 0]", "", ""}, {name, "2", "", ""}},
        limits);
    try {
      step_request(body, shape(), limits, false);
      ADD_FAILURE() << "an unknown field was accepted";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.code, "unknown_field");
      EXPECT_EQ(std::string(e.what()), "unknown field " + shown);
    }
  }
}

}  // namespace
}  // namespace slv::server
