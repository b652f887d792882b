#include "collect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include "io/files.h"
#include "io/sha256.h"
#include "policy.h"
#include "runner.h"
#include "target_noise.h"
#include "train/demonstrations.h"

namespace slv::sim {
namespace {

constexpr size_t kArrangementStride = 23;  // coprime with 40: visits every arrangement once
const char* const kJointNames[kJoints] = {"joint1", "joint2", "joint3", "joint4",
                                          "joint5", "joint6", "joint7", "gripper"};

Tensor joints_tensor(const std::vector<Joints>& joints) {
  Tensor t(Shape{Index(joints.size()), kJoints});
  for (size_t i = 0; i < joints.size(); ++i)
    for (int j = 0; j < kJoints; ++j) t.data[Index(i) * kJoints + j] = float(joints[i][j]);
  return t;
}

}  // namespace

std::vector<EpisodeSpec> demonstration_specs(const CollectOptions& o) {
  const std::vector<Arrangement> arrangements = demonstration_arrangements();
  const std::pair<CubeColour, CubeColour> kPairs[] = {
      {CubeColour::Red, CubeColour::Green}, {CubeColour::Red, CubeColour::Blue},
      {CubeColour::Green, CubeColour::Red}, {CubeColour::Green, CubeColour::Blue},
      {CubeColour::Blue, CubeColour::Red},  {CubeColour::Blue, CubeColour::Green}};
  if (!(o.test_share >= 0 && o.test_share <= 1))
    throw std::invalid_argument("test_share must lie in [0, 1]");
  if (!(o.target_noise >= 0)) throw std::invalid_argument("target_noise must not be negative");
  std::mt19937_64 rng(o.seed);
  // A stream of its own, so that each episode's variation seed is the one it has without a share.
  std::mt19937_64 test_places(o.seed ^ 0x7465737452616e67ull);
  std::vector<EpisodeSpec> out;
  size_t at_slots = 0;
  for (const auto& [task, count] :
       {std::pair{Task::Lift, o.lift}, {Task::Roll, o.roll}, {Task::Stack, o.stack}}) {
    const int first_in_test_range = count - int(std::lround(count * o.test_share));
    for (int i = 0; i < count; ++i) {
      EpisodeSpec s;
      const CubeColour colour = kAllColours[size_t(i) % kCubes];
      s.goal = task == Task::Stack ? TaskGoal{task, kPairs[i % 6].first, kPairs[i % 6].second}
                                   : TaskGoal{task, colour, colour};
      s.layout = i >= first_in_test_range
                     ? random_test_layout(test_places)
                     : layout_at_slots(
                           arrangements[at_slots++ * kArrangementStride % arrangements.size()]);
      s.instruction = canonical_instruction(s.goal);
      s.seed = rng();
      s.id = std::string(task_name(task)) + "-" + std::to_string(i);
      out.push_back(s);
    }
  }
  return out;
}

CollectReport collect_demonstrations(const std::string& scene_path, const std::string& dir,
                                     const CollectOptions& o,
                                     const std::function<void(const std::string&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  Scene scene(scene_path);
  Renderer renderer(scene.model());
  ExpertPolicy expert;
  NoisyTargetsPolicy noisy_expert(expert, o.target_noise);
  Policy& recorder = o.target_noise > 0 ? static_cast<Policy&>(noisy_expert) : expert;
  RunOptions run;
  run.image_size = o.image_size;
  run.keep_frames = true;
  run.stop_at_success = false;

  DemonstrationSet set;
  set.image_size = o.image_size;
  set.joint_names.assign(std::begin(kJointNames), std::end(kJointNames));
  set.joint_lower.assign(kJointLower.begin(), kJointLower.end());
  set.joint_upper.assign(kJointUpper.begin(), kJointUpper.end());
  const std::string scene_text = read_file_bytes(scene_path);
  CollectReport report;
  std::mt19937_64 retry_seeds(o.seed ^ 0x9e3779b97f4a7c15ull);
  for (EpisodeSpec spec : demonstration_specs(o)) {
    EpisodeResult result;
    int attempt = 0;
    for (;; ++attempt) {
      if (attempt == o.max_attempts)
        throw std::runtime_error("demonstration " + spec.id + " failed " +
                                 std::to_string(o.max_attempts) + " times: " + result.reason);
      if (attempt > 0) spec.seed = retry_seeds();
      scene.reset(spec.layout);
      spec.step_limit = Demonstrator(scene, spec.goal, spec.seed).planned_steps() + o.rest_steps;
      result = run_episode(scene, renderer, recorder, spec, run);
      if (result.success) break;
    }
    if (report.tasks.empty() || report.tasks.back().task != spec.goal.task)
      report.tasks.push_back({spec.goal.task, 0, 0, result.steps, result.steps, 0});
    TaskSummary& t = report.tasks.back();
    t.sequences += 1;
    t.retries += attempt;
    t.min_steps = std::min(t.min_steps, result.steps);
    t.max_steps = std::max(t.max_steps, result.steps);
    t.mean_steps += (result.steps - t.mean_steps) / t.sequences;
    report.frames += int(result.frames.size());

    Demonstration d;
    d.instruction = spec.instruction;
    d.episode = episode_spec_json(spec);
    d.joints = joints_tensor(result.joints);
    d.images = frames_tensor(result.frames);
    set.sequences.push_back(std::move(d));
    if (progress)
      progress(spec.id + ": " + std::to_string(result.steps) + " steps" +
               (attempt ? " (" + std::to_string(attempt) + " retries)" : ""));
  }
  set.source = {{"recorder", "slv-sim collect"},
                {"seed", o.seed},
                {"rest_steps", o.rest_steps},
                {"scene_sha256", sha256_hex(scene_text)}};
  // Each only when set, so that the paper's kind of dataset keeps the content hash it always had.
  if (o.test_share > 0) set.source["test_share"] = o.test_share;
  if (o.target_noise > 0) set.source["target_noise_rad"] = o.target_noise;
  report.content_sha256 = write_demonstrations(dir, set);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::vector<EpisodeSpec> recorded_episodes(const std::string& dir, int step_limit) {
  const std::string manifest = (std::filesystem::path(dir) / "manifest.json").string();
  const DemonstrationSet set = parse_demonstration_manifest(read_file_bytes(manifest));
  std::vector<EpisodeSpec> out;
  for (const Demonstration& d : set.sequences) {
    EpisodeSpec s = parse_episode_spec(d.episode, d.file + ": episode");
    s.id = std::filesystem::path(d.file).stem().string();
    s.step_limit = step_limit;
    out.push_back(s);
  }
  return out;
}

}  // namespace slv::sim
