// Runs one episode: reset the scene to the spec's layout, then at 10 Hz
// render the front camera, ask the policy for joint targets, step the physics
// and judge the task from the physics state. The episode succeeds once the
// task's check has held for `success_hold_steps` control steps in a row (so a
// cube passing through the goal does not count) and fails at the step limit
// with the last check's reason.
#pragma once

#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "episode_spec.h"
#include "policy.h"
#include "renderer.h"
#include "scene.h"

namespace slv::sim {

struct RunOptions {
  int image_size = 64;         // the model's camera image
  int success_hold_steps = 5;  // 0.5 s
  bool keep_frames = false;    // keep every front image (datasets, contact sheets)
  // Render the front camera at all: a policy that reads only the scene (the
  // scripted expert) runs about 10x faster without it.
  bool render_images = true;
  // End the episode once it has succeeded; false runs it to the step limit
  // (recording demonstrations), and success then means the task's check held
  // over the last success_hold_steps steps.
  bool stop_at_success = true;
  // Also keep every frame of the "video" camera at this size (0 x 0: none), for videos of the
  // episode; not counted in render_ms.
  int video_width = 0, video_height = 0;
};

// Where the hand went, to tell a reach that missed from a grasp that slipped. Per cube, the TCP's
// closest distance to the cube's centre over the episode; and the first control step at which the
// policy told the gripper to close (its target fell below GripperLoop::kCloseBelow; an episode
// starts with the hand open), with the TCP's offset from each cube's centre then (world frame, m):
// a Lift that closed 3 cm beside its cube reads as a miss, not as a lost grasp.
struct Reach {
  static constexpr double kNoStep = std::numeric_limits<double>::infinity();
  // Indexed by CubeColour; kNoStep (null in the JSON) if the episode took no step.
  std::array<double, kCubes> closest_m{kNoStep, kNoStep, kNoStep};
  int first_close_step = -1;  // -1: never told to close
  std::array<Eigen::Vector3d, kCubes> offset_at_first_close{
      Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

struct EpisodeResult {
  EpisodeSpec spec;  // the episode that was run
  bool success = false;
  std::string reason;
  int steps = 0;
  // Per control step, measured over the episode (ms).
  double physics_ms = 0, render_ms = 0, policy_ms = 0;
  Reach reach;
  std::vector<Joints> joints;       // measured at each control step, before acting
  std::vector<Image> frames;        // the front images, with keep_frames
  std::vector<Image> video_frames;  // the video camera's, with video_width x video_height
  nlohmann::json policy_report;
};

EpisodeResult run_episode(Scene& scene, Renderer& renderer, Policy& policy, const EpisodeSpec& spec,
                          const RunOptions& options = {});

// `"closest_m"` per colour (null without a step) and `"first_close"`: null, or the step and
// `"tcp_offset_m"` per colour, [x, y, z].
nlohmann::json reach_json(const Reach& reach);

// The result file's JSON: the episode as in a spec file, the outcome and the
// policy's report (no frames or joint trajectories).
nlohmann::json result_json(const EpisodeResult& result);

}  // namespace slv::sim
