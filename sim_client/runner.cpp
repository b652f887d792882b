#include "runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace slv::sim {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Updates the reach with the state before the control step `step` acts with `targets`.
void track_reach(Reach& reach, const Scene& scene, int step, const Joints& targets) {
  const Eigen::Vector3d tcp = scene.tcp_position();
  const bool first_close =
      reach.first_close_step < 0 && targets[kArmJoints] < GripperLoop::kCloseBelow;
  if (first_close) reach.first_close_step = step;
  for (CubeColour c : kAllColours) {
    const Eigen::Vector3d offset = tcp - scene.cube_position(c);
    const auto i = static_cast<size_t>(c);
    reach.closest_m[i] = std::min(reach.closest_m[i], offset.norm());
    if (first_close) reach.offset_at_first_close[i] = offset;
  }
}

}  // namespace

EpisodeResult run_episode(Scene& scene, Renderer& renderer, Policy& policy, const EpisodeSpec& spec,
                          const RunOptions& options) {
  EpisodeResult result;
  result.spec = spec;
  scene.reset(spec.layout);
  const WorldState start = scene.world_state();

  double physics = 0, render = 0, act = 0;
  const auto look = [&] {
    const auto t0 = Clock::now();
    Image image = options.render_images ? renderer.render(scene.data(), "front", options.image_size,
                                                          options.image_size)
                                        : Image{};
    render += ms_between(t0, Clock::now());
    return image;
  };
  const auto record = [&](const Image& image) {
    result.joints.push_back(scene.joints());
    if (options.keep_frames && options.render_images) result.frames.push_back(image);
    if (options.video_width > 0 && options.video_height > 0)
      result.video_frames.push_back(
          renderer.render(scene.data(), "video", options.video_width, options.video_height));
  };
  int held = 0;
  Verdict verdict{false, "the episode ran no step"};
  for (int step = 0; step <= spec.step_limit; ++step) {
    const Image image = look();
    record(image);
    if (step == spec.step_limit) break;  // the last frame is recorded, not acted on
    const Observation now{step, scene.joints(), &image, &scene};

    const auto t0 = Clock::now();
    if (step == 0) policy.begin(spec, now);
    const Joints targets = policy.act(now);
    scene.set_targets(targets);
    const auto t1 = Clock::now();
    track_reach(result.reach, scene, step, targets);
    scene.step_control();
    act += ms_between(t0, t1);
    physics += ms_between(t1, Clock::now());
    result.steps = step + 1;

    verdict = judge(spec.goal, start, scene.world_state());
    held = verdict.success ? held + 1 : 0;
    if (options.stop_at_success && held >= options.success_hold_steps) {
      record(look());  // the frame the success was judged on
      break;
    }
  }
  result.success = held >= options.success_hold_steps;
  result.reason = verdict.reason;
  if (!result.success && result.steps >= spec.step_limit)
    result.reason = "step limit reached: " + verdict.reason;
  const double n = std::max(1, result.steps);
  result.physics_ms = physics / n;
  result.render_ms = render / double(result.joints.size());
  result.policy_ms = act / n;
  result.policy_report = policy.report();
  return result;
}

nlohmann::json reach_json(const Reach& reach) {
  nlohmann::json closest, first_close = nullptr;
  for (CubeColour c : kAllColours) {
    const double d = reach.closest_m[static_cast<size_t>(c)];
    closest[colour_name(c)] = std::isfinite(d) ? nlohmann::json(d) : nullptr;
  }
  if (reach.first_close_step >= 0) {
    nlohmann::json offsets;
    for (CubeColour c : kAllColours) {
      const Eigen::Vector3d& o = reach.offset_at_first_close[static_cast<size_t>(c)];
      offsets[colour_name(c)] = {o.x(), o.y(), o.z()};
    }
    first_close = {{"step", reach.first_close_step}, {"tcp_offset_m", offsets}};
  }
  return {{"closest_m", closest}, {"first_close", first_close}};
}

nlohmann::json result_json(const EpisodeResult& r) {
  return {{"episode", episode_spec_json(r.spec)},
          {"success", r.success},
          {"reason", r.reason},
          {"steps", r.steps},
          {"ms_per_step",
           {{"physics", r.physics_ms}, {"render", r.render_ms}, {"policy", r.policy_ms}}},
          {"reach", reach_json(r.reach)},
          {"policy", r.policy_report}};
}

}  // namespace slv::sim
