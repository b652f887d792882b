#include "trace.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "server/service.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// [heads, tokens, tokens] -> [head][row][column].
json attention_json(const Tensor& layer) {
  const Index heads = layer.shape.at(0), tokens = layer.shape.at(1);
  json out = json::array();
  for (Index h = 0; h < heads; ++h) {
    json rows = json::array();
    for (Index i = 0; i < tokens; ++i) {
      const float* row = layer.data.data() + (h * tokens + i) * tokens;
      rows.push_back(std::vector<float>(row, row + tokens));
    }
    out.push_back(std::move(rows));
  }
  return out;
}

std::vector<std::string> token_names(Index points) {
  std::vector<std::string> names = {"ja"};
  for (Index p = 1; p <= points; ++p) names.push_back("pt" + std::to_string(p));
  return names;
}

void write_frames(const std::vector<Image>& frames, const fs::path& dir) {
  fs::create_directories(dir);
  for (size_t i = 0; i < frames.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.png", i);
    write_png(frames[i], (dir / name).string());
  }
}

json size_json(const std::vector<Image>& frames) {
  if (frames.empty()) return nullptr;
  return {frames.front().width, frames.front().height};
}

}  // namespace

std::pair<int, int> parse_video_size(const std::string& text) {
  int width = 0, height = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &width, &x, &height, &rest) != 3 || x != 'x' ||
      width < 1 || height < 1)
    throw std::invalid_argument("--video-size must be WIDTHxHEIGHT, for example 320x240, not \"" +
                                text + "\"");
  return {width, height};
}

json trace_json(const EpisodeResult& r, const LocalPolicy& policy) {
  const server::Engine& engine = policy.engine();
  const SatrrnnConfig& c = engine.info().config.satrrnn;
  json steps = json::array();
  for (const TracedStep& s : policy.steps()) {
    json attention = json::array();
    for (const Tensor& layer : s.internals.attention) attention.push_back(attention_json(layer));
    steps.push_back({{"step", s.result.step},
                     {"joints", std::vector<double>(s.joints.begin(), s.joints.end())},
                     {"joint_targets", s.result.joint_targets},
                     {"encoded_points", server::points_json(s.result.encoded_points)},
                     {"predicted_points", server::points_json(s.result.predicted_points)},
                     {"lstm_top_h", s.lstm_h},
                     {"attention", std::move(attention)}});
  }
  return {{"format", "slv-trace"},
          {"version", 1},
          {"episode", episode_spec_json(r.spec)},
          {"success", r.success},
          {"reason", r.reason},
          {"reach", reach_json(r.reach)},
          {"model",
           {{"model_version", engine.model_version()},
            {"image_size", engine.image_size()},
            {"joints", engine.joints()},
            {"lstm_hidden", c.lstm_hidden},
            {"transformer_layers", c.transformer_layers},
            {"heads", c.transformer_heads},
            {"tokens", token_names(c.points())}}},
          {"regression", policy.report().at("regression")},
          // What the steps ran on: the regression's SLV, or (--training-slvs) the sequence's.
          {"slv_used",
           {{"source", policy.options().training_slvs ? "training" : "regression"},
            {"slv", policy.episode_slv()}}},
          {"frames",
           {{"count", r.frames.size()},
            {"model", "frames"},
            {"model_size", size_json(r.frames)},
            {"video", r.video_frames.empty() ? json(nullptr) : json("video")},
            {"video_size", size_json(r.video_frames)}}},
          {"steps", std::move(steps)}};
}

std::vector<TracedEpisode> trace_episodes(const std::vector<EpisodeSpec>& episodes,
                                          const TraceOptions& options, Scene& scene,
                                          Renderer& renderer,
                                          const std::function<void(const std::string&)>& progress) {
  LocalPolicyOptions policy_options;
  policy_options.er_iterations = options.er_iterations;
  policy_options.trace = true;
  policy_options.training_slvs = options.training_slvs;
  if (options.video_width > renderer.max_width() || options.video_height > renderer.max_height())
    throw std::invalid_argument("the video size is at most " +
                                std::to_string(renderer.max_width()) + "x" +
                                std::to_string(renderer.max_height()));
  LocalPolicy policy(options.model, policy_options);
  RunOptions run;
  run.image_size = policy.engine().image_size();
  run.keep_frames = true;
  run.video_width = options.video_width;
  run.video_height = options.video_height;

  std::vector<TracedEpisode> out;
  for (const EpisodeSpec& spec : episodes) {
    if (spec.id == "." || spec.id == "..")
      throw std::invalid_argument("episode id \"" + spec.id + "\" cannot name a folder");
    TracedEpisode t{(fs::path(options.out) / spec.id).string(),
                    run_episode(scene, renderer, policy, spec, run)};
    fs::remove_all(t.dir);
    write_frames(t.result.frames, fs::path(t.dir) / "frames");
    if (!t.result.video_frames.empty())
      write_frames(t.result.video_frames, fs::path(t.dir) / "video");
    const std::string file = (fs::path(t.dir) / "trace.json").string();
    std::ofstream json_file(file);
    json_file << trace_json(t.result, policy).dump(-1, ' ', false, json::error_handler_t::replace)
              << "\n";
    if (!json_file.flush()) throw std::runtime_error("cannot write " + file);
    t.result.frames.clear();  // on disk now; a long spec file would otherwise pile them up
    t.result.video_frames.clear();
    if (progress)
      progress("[" + std::to_string(out.size() + 1) + "/" + std::to_string(episodes.size()) + "] " +
               spec.id + ": " + (t.result.success ? "success" : "failure") + " after " +
               std::to_string(t.result.steps) + " steps -> " + t.dir);
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace slv::sim
