// slv-sim: the simulated Panda on the command line (DESIGN §6).
//
//   render  a PNG of a layout from the model's front camera or the video camera
//   specs   write an episode spec file of random goals at training or test positions
//   run     run the episodes of a spec file with a policy, one JSON result per episode
//
// Every failure ends with a one-line message on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "autodiff/tape.h"
#include "episode_spec.h"
#include "layout.h"
#include "renderer.h"
#include "runner.h"
#include "scene.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;

// Every subcommand loads the scene from here.
std::string scene_path = default_scene_path();

struct RenderArgs {
  std::string positions = "training";
  uint64_t seed = 0;
  std::string camera = "front";
  int width = 64, height = 64;
  std::string out = "scene.png";
};

struct SpecArgs {
  std::string task = "lift";
  std::string positions = "training";
  int count = 20;
  uint64_t seed = 0;
  int step_limit = kDefaultStepLimit;
  std::string out = "episodes.json";
};

struct RunArgs {
  std::string spec;
  std::string policy = "expert";
  std::string out = "results";
  bool no_images = false;
};

Layout random_layout(const std::string& positions, std::mt19937_64& rng) {
  if (positions == "test") return random_test_layout(rng);
  const std::vector<Arrangement> all = all_arrangements();
  return layout_at_slots(all[std::uniform_int_distribution<size_t>(0, all.size() - 1)(rng)]);
}

void render(const RenderArgs& a) {
  Scene scene(scene_path);
  std::mt19937_64 rng(a.seed);
  scene.reset(random_layout(a.positions, rng));
  Renderer renderer(scene.model());
  write_png(renderer.render(scene.data(), a.camera, a.width, a.height), a.out);
  std::cout << "wrote " << a.out << " (" << a.width << "x" << a.height << ", camera " << a.camera
            << ", " << renderer.gl_renderer() << ")\n";
}

void specs(const SpecArgs& a) {
  const Task task = parse_task(a.task);
  std::mt19937_64 rng(a.seed);
  std::vector<EpisodeSpec> out;
  for (int i = 0; i < a.count; ++i) {
    EpisodeSpec s;
    std::array<CubeColour, kCubes> order = kAllColours;
    std::shuffle(order.begin(), order.end(), rng);
    s.goal = {task, order[0], task == Task::Stack ? order[1] : order[0]};
    s.layout = random_layout(a.positions, rng);
    s.instruction = canonical_instruction(s.goal);
    s.seed = rng();
    s.step_limit = a.step_limit;
    s.id = std::string(task_name(task)) + "-" + a.positions + "-" + std::to_string(i);
    out.push_back(s);
  }
  std::ofstream file(a.out);
  file << episode_specs_json(out) << "\n";
  if (!file) throw std::runtime_error("cannot write " + a.out);
  std::cout << "wrote " << out.size() << " episodes to " << a.out << "\n";
}

std::unique_ptr<Policy> make_policy(const std::string& name) {
  if (name == "expert") return std::make_unique<ExpertPolicy>();
  throw std::invalid_argument("unknown policy \"" + name + "\" (expert)");
}

void run(const RunArgs& a) {
  const std::vector<EpisodeSpec> episodes = load_episode_specs(a.spec);
  std::unique_ptr<Policy> policy = make_policy(a.policy);
  fs::create_directories(a.out);
  Scene scene(scene_path);
  Renderer renderer(scene.model());
  int successes = 0;
  double physics = 0, render = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    RunOptions options;
    options.render_images = !a.no_images;
    const EpisodeResult r = run_episode(scene, renderer, *policy, episodes[i], options);
    successes += r.success;
    physics += r.physics_ms;
    render += r.render_ms;
    std::ofstream(fs::path(a.out) / (r.id + ".json")) << result_json(r).dump(2) << "\n";
    std::cout << "[" << i + 1 << "/" << episodes.size() << "] " << r.id << ": "
              << (r.success ? "success" : "failure") << " after " << r.steps << " steps, "
              << r.reason << "\n";
  }
  const double n = static_cast<double>(episodes.size());
  std::cout << successes << " of " << episodes.size() << " succeeded; per control step "
            << physics / n << " ms physics, " << render / n << " ms rendering\n";
}

int run_cli(int argc, char** argv) {
  CLI::App app{"slv-sim: the simulated Panda, its tasks and episodes"};
  app.require_subcommand(1);
  app.add_option("--scene", scene_path, "the MJCF scene")->check(CLI::ExistingFile);

  RenderArgs render_args;
  CLI::App* r = app.add_subcommand("render", "write a PNG of a cube layout");
  r->add_option("--positions", render_args.positions, "training or test")
      ->check(CLI::IsMember({"training", "test"}));
  r->add_option("--seed", render_args.seed, "draws the layout");
  r->add_option("--camera", render_args.camera, "front (the model's) or video");
  r->add_option("--width", render_args.width)->check(CLI::Range(1, 640));
  r->add_option("--height", render_args.height)->check(CLI::Range(1, 480));
  r->add_option("--out", render_args.out, "PNG file");

  SpecArgs spec_args;
  CLI::App* s = app.add_subcommand("specs", "write random episodes of one task to a spec file");
  s->add_option("--task", spec_args.task)->check(CLI::IsMember({"lift", "roll", "stack"}));
  s->add_option("--positions", spec_args.positions, "training or test")
      ->check(CLI::IsMember({"training", "test"}));
  s->add_option("--count", spec_args.count)->check(CLI::Range(1, 10000));
  s->add_option("--seed", spec_args.seed);
  s->add_option("--step-limit", spec_args.step_limit)->check(CLI::Range(1, kMaxStepLimit));
  s->add_option("--out", spec_args.out, "JSON file");

  RunArgs run_args;
  CLI::App* u = app.add_subcommand("run", "run the episodes of a spec file");
  u->add_option("--spec", run_args.spec, "episode spec JSON")->required();
  u->add_option("--policy", run_args.policy, "expert (the scripted demonstrator)");
  u->add_option("--out", run_args.out, "folder for one JSON result per episode");
  u->add_flag("--no-images", run_args.no_images,
              "do not render the camera (for the expert, which does not look)");

  CLI11_PARSE(app, argc, argv);
  if (*r) render(render_args);
  if (*s) specs(spec_args);
  if (*u) run(run_args);
  return 0;
}

}  // namespace
}  // namespace slv::sim

int main(int argc, char** argv) {
  slv::retain_freed_memory();
  try {
    return slv::sim::run_cli(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "slv-sim: " << e.what() << "\n";
    return 1;
  }
}
