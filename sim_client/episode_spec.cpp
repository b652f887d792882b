#include "episode_spec.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace slv::sim {
namespace {

using nlohmann::json;

// Where a cube may stand: on the table and within the arm's reach, in front
// of the robot; centres far enough apart that two cubes never overlap
// (a 4 cm cube turned by 45 degrees reaches 2.9 cm from its centre).
constexpr double kPlaceXMin = 0.25, kPlaceXMax = 0.80, kPlaceYMax = 0.35;
constexpr double kMinCentreDistance = 0.06;

constexpr const char* kColourChoices = "red, green or blue";
[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw SpecError(where + ": " + what);
}

// JSON text for an error message, cut short so a huge value cannot make a huge message.
std::string brief(const json& v) {
  std::string s = v.dump(-1, ' ', true, json::error_handler_t::replace);
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

double number(const json& v, const std::string& where, double lo, double hi) {
  if (!v.is_number()) fail(where, "must be a number, got " + brief(v));
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) {
    std::ostringstream range;
    range << "must lie in [" << lo << ", " << hi << "], got " << brief(v);
    fail(where, range.str());
  }
  return x;
}

std::string text(const json& v, const std::string& where) {
  if (!v.is_string()) fail(where, "must be a string, got " + brief(v));
  return v.get<std::string>();
}

// A task or colour name; `choices` lists the accepted ones for the message.
template <typename Parse>
auto named(const json& v, const std::string& where, Parse parse, const char* choices) {
  try {
    return parse(text(v, where));
  } catch (const std::invalid_argument&) {
    fail(where, "must be " + std::string(choices) + ", got " + brief(v));
  }
}

Layout parse_layout(const json& v, const std::string& where) {
  if (!v.is_object()) fail(where, "must be an object with red, green and blue");
  for (const auto& [key, value] : v.items()) {
    (void)value;
    if (key != "red" && key != "green" && key != "blue") fail(where, "unknown cube " + brief(key));
  }
  Layout layout;
  for (CubeColour c : kAllColours) {
    const std::string at = where + "." + colour_name(c);
    if (!v.contains(colour_name(c))) fail(at, "is missing");
    const json& p = v.at(colour_name(c));
    if (!p.is_array() || p.size() != 3) fail(at, "must be [x, y, yaw]");
    layout[static_cast<int>(c)] = {number(p[0], at + "[0]", kPlaceXMin, kPlaceXMax),
                                   number(p[1], at + "[1]", -kPlaceYMax, kPlaceYMax),
                                   number(p[2], at + "[2]", -M_PI, M_PI)};
  }
  for (int a = 0; a < kCubes; ++a) {
    for (int b = a + 1; b < kCubes; ++b) {
      if (std::hypot(layout[a].x - layout[b].x, layout[a].y - layout[b].y) < kMinCentreDistance) {
        fail(where, std::string("the ") + colour_name(kAllColours[a]) + " and " +
                        colour_name(kAllColours[b]) + " cubes overlap (centres under 6 cm apart)");
      }
    }
  }
  return layout;
}

}  // namespace

EpisodeSpec parse_episode_spec(const json& v, const std::string& where, size_t index) {
  if (!v.is_object()) fail(where, "must be an object");
  static const char* const kKeys[] = {"id",     "task",        "cube", "base",
                                      "layout", "instruction", "seed", "step_limit"};
  for (const auto& [key, value] : v.items()) {
    (void)value;
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys))
      fail(where, "unknown key " + brief(key));
  }
  for (const char* required : {"task", "cube", "layout"})
    if (!v.contains(required)) fail(where + "." + required, "is missing");
  EpisodeSpec s;
  s.id = v.contains("id") ? text(v["id"], where + ".id") : "episode-" + std::to_string(index);
  if (s.id.empty() || s.id.size() > 100) fail(where + ".id", "must have 1 to 100 characters");
  for (char ch : s.id) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.')
      fail(where + ".id", "may hold only letters, digits, '-', '_' and '.' (it names files)");
  }
  s.goal.task = named(v["task"], where + ".task", parse_task, "lift, roll or stack");
  s.goal.cube = named(v["cube"], where + ".cube", parse_colour, kColourChoices);
  if (s.goal.task == Task::Stack) {
    if (!v.contains("base")) fail(where + ".base", "is missing (stack needs the cube to stack on)");
    s.goal.base = named(v["base"], where + ".base", parse_colour, kColourChoices);
    if (s.goal.base == s.goal.cube) fail(where + ".base", "must differ from cube");
  } else {
    if (v.contains("base")) fail(where + ".base", "is only for stack");
    s.goal.base = s.goal.cube;
  }
  s.layout = parse_layout(v["layout"], where + ".layout");
  s.instruction = v.contains("instruction") ? text(v["instruction"], where + ".instruction")
                                            : canonical_instruction(s.goal);
  if (s.instruction.empty() || s.instruction.size() > kMaxInstructionBytes)
    fail(where + ".instruction", "must have 1 to 500 bytes");
  if (v.contains("seed")) {
    const json& seed = v["seed"];
    if (!seed.is_number_unsigned()) fail(where + ".seed", "must be a non-negative integer");
    s.seed = seed.get<uint64_t>();
  }
  if (v.contains("step_limit")) {
    const json& limit = v["step_limit"];
    if (!limit.is_number_integer() || limit.get<int64_t>() < 1 ||
        limit.get<int64_t>() > kMaxStepLimit)
      fail(where + ".step_limit", "must be an integer from 1 to " + std::to_string(kMaxStepLimit));
    s.step_limit = static_cast<int>(limit.get<int64_t>());
  }
  return s;
}

std::vector<EpisodeSpec> parse_episode_specs(const std::string& json_text) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    // Not e.what(): it quotes input bytes, which need not be valid UTF-8.
    throw SpecError("not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception&) {  // a number too large for a double, found by fuzzing
    throw SpecError("not valid JSON (a number out of range)");
  }
  if (!doc.is_object() || doc.size() != 1 || !doc.contains("episodes") ||
      !doc["episodes"].is_array())
    throw SpecError("the spec must be an object {\"episodes\": [...]}");
  const json& episodes = doc["episodes"];
  if (episodes.empty()) throw SpecError("episodes: the list is empty");
  std::vector<EpisodeSpec> out;
  for (size_t i = 0; i < episodes.size(); ++i)
    out.push_back(parse_episode_spec(episodes[i], "episodes[" + std::to_string(i) + "]", i));
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (out[i].id == out[j].id)
        throw SpecError("episodes[" + std::to_string(i) + "].id: " + brief(out[i].id) +
                        " is used twice");
  return out;
}

std::vector<EpisodeSpec> load_episode_specs(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError("cannot open episode spec " + path);
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_episode_specs(text.str());
  } catch (const SpecError& e) {
    throw SpecError(path + ": " + e.what());
  }
}

json episode_spec_json(const EpisodeSpec& s) {
  json layout;
  for (CubeColour c : kAllColours) {
    const CubePlacement& p = s.layout[static_cast<int>(c)];
    layout[colour_name(c)] = {p.x, p.y, p.yaw};
  }
  json e = {{"id", s.id},
            {"task", task_name(s.goal.task)},
            {"cube", colour_name(s.goal.cube)},
            {"layout", layout},
            {"instruction", s.instruction},
            {"seed", s.seed},
            {"step_limit", s.step_limit}};
  if (s.goal.task == Task::Stack) e["base"] = colour_name(s.goal.base);
  return e;
}

std::string episode_specs_json(const std::vector<EpisodeSpec>& specs) {
  json episodes = json::array();
  for (const EpisodeSpec& s : specs) episodes.push_back(episode_spec_json(s));
  return json{{"episodes", episodes}}.dump(2);
}

}  // namespace slv::sim
