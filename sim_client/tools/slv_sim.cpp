// slv-sim: the simulated Panda on the command line (DESIGN §6).
//
//   render  a PNG of a layout from the model's front camera or the video camera
//   specs   write an episode spec file of random goals at training or test positions, or of
//           the episodes a demonstration dataset recorded
//   run     run the episodes of a spec file with a policy, one JSON result per episode
//   eval    the paper's Table II through slv-server, without and with the error regression
//   collect record the demonstration dataset with the scripted expert
//   show    write a contact sheet PNG of one recorded demonstration
//   masks   show what the mask predictor makes of an image and an instruction
//   trace   run episodes with the model in process, writing what it saw and did (docs/report.md)
//
// Every failure ends with a one-line message on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "autodiff/tape.h"
#include "collect.h"
#include "contact_sheet.h"
#include "episode_spec.h"
#include "evaluation.h"
#include "http_policy.h"
#include "io/files.h"
#include "layout.h"
#include "renderer.h"
#include "runner.h"
#include "scene.h"
#include "trace.h"
#include "train/demonstrations.h"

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
  std::string demonstrations;  // instead of random episodes: those a dataset recorded
  std::string out = "episodes.json";
};

struct RunArgs {
  std::string spec;
  std::string policy = "expert";
  HttpPolicyOptions http;
  std::string out = "results";
  bool no_images = false;
  bool sheets = false;
};

struct EvalArgs {
  HttpPolicyOptions http;
  std::string out = "evaluation";
  std::string spec;
  TableSpecOptions table;
  std::string conditions = "no-er,er";
  int er_iterations = -1;
  bool resume = false;
};

struct ShowArgs {
  std::string dataset = "data/demonstrations";
  int sequence = 0;
  SheetOptions sheet;
  std::string out = "sheet.png";
};

std::string sheet_title(const EpisodeSpec& spec, int steps) {
  return spec.id + ": \"" + spec.instruction + "\", " + std::to_string(steps) + " steps";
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
  if (!a.demonstrations.empty()) out = recorded_episodes(a.demonstrations, a.step_limit);
  for (int i = 0; a.demonstrations.empty() && i < a.count; ++i) {
    EpisodeSpec s;
    s.goal = random_goal(task, rng);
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

std::unique_ptr<Policy> make_policy(const RunArgs& a) {
  if (a.policy == "expert") return std::make_unique<ExpertPolicy>();
  if (a.policy == "http") return std::make_unique<HttpPolicy>(a.http);
  throw std::invalid_argument("unknown policy \"" + a.policy + "\" (expert or http)");
}

void run(const RunArgs& a) {
  if (a.no_images && a.policy != "expert")
    throw std::invalid_argument("--no-images: only the expert runs without the camera; the " +
                                a.policy + " policy sends camera images to the model");
  const std::vector<EpisodeSpec> episodes = load_episode_specs(a.spec);
  std::unique_ptr<Policy> policy = make_policy(a);
  fs::create_directories(a.out);
  Scene scene(scene_path);
  Renderer renderer(scene.model());
  int successes = 0;
  double physics = 0, render = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    RunOptions options;
    options.render_images = !a.no_images;
    options.keep_frames = a.sheets;
    const EpisodeResult r = run_episode(scene, renderer, *policy, episodes[i], options);
    if (a.sheets) {
      SheetOptions sheet;
      sheet.title = sheet_title(r.spec, r.steps) + (r.success ? ", success" : ", failure");
      write_png(contact_sheet(r.frames, sheet), (fs::path(a.out) / (r.spec.id + ".png")).string());
    }
    successes += r.success;
    physics += r.physics_ms;
    render += r.render_ms;
    std::ofstream(fs::path(a.out) / (r.spec.id + ".json")) << result_json(r).dump(2) << "\n";
    std::cout << "[" << i + 1 << "/" << episodes.size() << "] " << r.spec.id << ": "
              << (r.success ? "success" : "failure") << " after " << r.steps << " steps, "
              << r.reason << "\n";
  }
  const double n = static_cast<double>(episodes.size());
  std::cout << successes << " of " << episodes.size() << " succeeded; per control step "
            << physics / n << " ms physics, " << render / n << " ms rendering\n";
}

void eval(const EvalArgs& a) {
  const std::vector<EpisodeSpec> episodes =
      a.spec.empty() ? table_ii_episodes(a.table) : load_episode_specs(a.spec);
  EvalOptions options;
  options.out = a.out;
  options.conditions = parse_conditions(a.conditions, a.er_iterations);
  options.resume = a.resume;
  options.info = {a.http.server, 0, a.table.seed, !a.spec.empty()};
  check_server_ready(a.http);
  Scene scene(scene_path);
  Renderer renderer(scene.model());
  const EvalReport report = run_evaluation(
      episodes, options, scene, renderer,
      [&](const Condition& c) {
        HttpPolicyOptions http = a.http;
        http.er_iterations = c.er_iterations;
        return std::make_unique<HttpPolicy>(http);
      },
      std::cerr);
  std::cerr << "ran " << report.ran << " and kept " << report.kept << " episode results in "
            << a.out << "\n";
  std::cout << report.table;
}

void collect(const CollectOptions& o, const std::string& out) {
  std::cout << "recording " << o.lift << " Lift, " << o.roll << " Roll and " << o.stack
            << " Stack demonstrations into " << out << "\n";
  const int total = o.lift + o.roll + o.stack;
  int done = 0;
  const CollectReport r = collect_demonstrations(scene_path, out, o, [&](const std::string& line) {
    std::cout << "[" << ++done << "/" << total << "] " << line << std::endl;
  });
  std::printf("%-6s %9s %10s %9s %9s %8s\n", "task", "sequences", "mean steps", "min", "max",
              "retries");
  for (const TaskSummary& t : r.tasks)
    std::printf("%-6s %9d %10.1f %9d %9d %8d\n", task_name(t.task), t.sequences, t.mean_steps,
                t.min_steps, t.max_steps, t.retries);
  std::printf("%d frames in %.0f s; content sha256 %s\n", r.frames, r.seconds,
              r.content_sha256.c_str());
}

void show(const ShowArgs& a) {
  const DemonstrationSet set = read_demonstrations(a.dataset);
  if (a.sequence < 0 || a.sequence >= int(set.sequences.size()))
    throw std::invalid_argument("--sequence must be 0.." +
                                std::to_string(set.sequences.size() - 1));
  const Demonstration& d = set.sequences[size_t(a.sequence)];
  const EpisodeSpec spec = parse_episode_spec(d.episode, d.file + ": episode");
  std::vector<Image> frames;
  for (Index f = 0; f < d.images.shape[0]; ++f) frames.push_back(tensor_frame(d.images, f));
  SheetOptions sheet = a.sheet;
  if (sheet.title.empty()) sheet.title = sheet_title(spec, d.steps);
  write_png(contact_sheet(frames, sheet), a.out);
  std::cout << "wrote " << a.out << " (" << d.file << ", " << frames.size() << " frames)\n";
}

struct MasksArgs {
  std::string image;
  std::string instruction;
  int scale = 3;
  std::string out = "masks.png";
  MaskOptions options;
};

void masks(const MasksArgs& a) {
  const MaskPrediction p = predict_masks(read_image(a.image), a.instruction, a.options);
  write_png(mask_sheet(p, a.scale, "\"" + a.instruction + "\": " + mask_rule_name(p.rule)), a.out);
  std::cout << "wrote " << a.out << ": rule " << mask_rule_name(p.rule) << "\n";
  for (size_t r = 0; r < p.regions.size(); ++r) {
    const RankedRegion& rr = p.regions[r];
    std::printf("  region %zu: %d px at (%.1f, %.1f), rgb %.0f %.0f %.0f, colour distance %.1f%s\n",
                r, rr.region.pixels, rr.region.x, rr.region.y, rr.region.mean_rgb[0],
                rr.region.mean_rgb[1], rr.region.mean_rgb[2], rr.colour_distance,
                int(r) == p.region_b   ? (int(r) == p.region_c ? ", (i-b) and (i-c)" : ", (i-b)")
                : int(r) == p.region_c ? ", (i-c)"
                                       : "");
  }
}

void trace(const std::string& spec, const std::string& video_size, TraceOptions o) {
  if (!video_size.empty()) std::tie(o.video_width, o.video_height) = parse_video_size(video_size);
  Scene scene(scene_path);
  Renderer renderer(scene.model());
  trace_episodes(load_episode_specs(spec), o, scene, renderer,
                 [](const std::string& line) { std::cout << line << std::endl; });
}

int run_cli(int argc, char** argv) {
  CLI::App app{"slv-sim: the simulated Panda, its tasks and episodes"};
  app.require_subcommand(1);
  app.add_option("--scene", scene_path, "the MJCF scene")->check(CLI::ExistingFile);

  RenderArgs render_args;
  CLI::App* r = app.add_subcommand("render", "write a PNG of a cube layout");
  r->add_option("--positions", render_args.positions,
                "training (held-out arrangements, case 1) or test (case 2)")
      ->check(CLI::IsMember({"training", "test"}));
  r->add_option("--seed", render_args.seed, "draws the layout");
  r->add_option("--camera", render_args.camera, "front (the model's) or video");
  r->add_option("--width", render_args.width)->check(CLI::Range(1, 640));
  r->add_option("--height", render_args.height)->check(CLI::Range(1, 480));
  r->add_option("--out", render_args.out, "PNG file");

  SpecArgs spec_args;
  CLI::App* s = app.add_subcommand("specs", "write random episodes of one task to a spec file");
  s->add_option("--task", spec_args.task)->check(CLI::IsMember({"lift", "roll", "stack"}));
  s->add_option("--positions", spec_args.positions,
                "training (held-out arrangements, case 1) or test (case 2)")
      ->check(CLI::IsMember({"training", "test"}));
  s->add_option("--count", spec_args.count)->check(CLI::Range(1, 10000));
  s->add_option("--seed", spec_args.seed);
  s->add_option("--step-limit", spec_args.step_limit)->check(CLI::Range(1, kMaxStepLimit));
  s->add_option("--demonstrations", spec_args.demonstrations,
                "instead: the episodes this dataset recorded, with its sequences' ids")
      ->check(CLI::ExistingDirectory)
      ->excludes("--task", "--positions", "--count", "--seed");
  s->add_option("--out", spec_args.out, "JSON file");

  RunArgs run_args;
  CLI::App* u = app.add_subcommand("run", "run the episodes of a spec file");
  u->add_option("--spec", run_args.spec, "episode spec JSON")->required();
  u->add_option("--policy", run_args.policy,
                "expert (the scripted demonstrator) or http (slv-server at --server)")
      ->check(CLI::IsMember({"expert", "http"}));
  u->add_option("--server", run_args.http.server, "slv-server's URL, for --policy http")
      ->envname("SLV_SERVER");
  u->add_flag("--stateless", run_args.http.stateless,
              "use /v1/regress and /v1/step (the client carries the state) instead of a session");
  u->add_option("--api-key", run_args.http.api_key)->envname("SLV_API_KEY");
  u->add_option("--er-iterations", run_args.http.er_iterations,
                "error regression iterations (default: the model's)")
      ->check(CLI::Range(0, 100));
  u->add_option("--out", run_args.out, "folder for one JSON result per episode");
  u->add_flag("--no-images", run_args.no_images,
              "do not render the camera (for the expert, which does not look)");
  u->add_flag("--sheets", run_args.sheets, "also write a contact sheet PNG per episode")
      ->excludes("--no-images");

  EvalArgs eval_args;
  CLI::App* e = app.add_subcommand(
      "eval", "Table II through slv-server: each episode without and with the error regression");
  e->add_option("--server", eval_args.http.server, "slv-server's URL")->envname("SLV_SERVER");
  e->add_option("--out", eval_args.out,
                "folder for spec.json, episodes/<condition>/<id>.json, summary.json, table.md");
  CLI::Option* spec_option =
      e->add_option("--spec", eval_args.spec,
                    "run these episodes instead of Table II's (case from the id, evaluation.h)")
          ->check(CLI::ExistingFile);
  e->add_option("--seed", eval_args.table.seed, "draws Table II's episodes")->excludes(spec_option);
  e->add_option("--episodes", eval_args.table.episodes, "per task and case")
      ->check(CLI::Range(1, 1000))
      ->excludes(spec_option);
  e->add_option("--step-limit", eval_args.table.step_limit, "control steps per episode")
      ->check(CLI::Range(1, kMaxStepLimit))
      ->excludes(spec_option);
  e->add_option("--conditions", eval_args.conditions, "no-er, er or both, comma-separated");
  e->add_option("--er-iterations", eval_args.er_iterations,
                "error regression iterations with ER (default: the model's)")
      ->check(CLI::Range(1, 100));
  e->add_flag("--resume", eval_args.resume,
              "keep the results already in --out for the same episode and condition");
  e->add_flag("--stateless", eval_args.http.stateless,
              "use /v1/regress and /v1/step instead of a session");
  e->add_option("--api-key", eval_args.http.api_key)->envname("SLV_API_KEY");

  CollectOptions collect_options;
  std::string collect_out = "data/demonstrations";
  CLI::App* c = app.add_subcommand("collect", "record the demonstration dataset with the expert");
  c->add_option("--out", collect_out, "dataset folder (manifest.json and one file per sequence)");
  c->add_option("--lift", collect_options.lift, "Lift demonstrations")->check(CLI::Range(0, 1000));
  c->add_option("--roll", collect_options.roll, "Roll demonstrations")->check(CLI::Range(0, 1000));
  c->add_option("--stack", collect_options.stack, "Stack demonstrations")
      ->check(CLI::Range(0, 1000));
  c->add_option("--test-share", collect_options.test_share,
                "share of each task's demonstrations at random test-range places (0: none)")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--target-noise", collect_options.target_noise,
                "std (rad) of the correlated noise on the expert's arm targets (0: none)")
      ->check(CLI::Range(0.0, 0.5));
  c->add_option("--seed", collect_options.seed, "draws each demonstration's variation");

  ShowArgs show_args;
  CLI::App* w = app.add_subcommand("show", "write a contact sheet of a recorded demonstration");
  w->add_option("--dataset", show_args.dataset, "dataset folder written by collect");
  w->add_option("--sequence", show_args.sequence, "index in the manifest (0 = the first Lift)");
  w->add_option("--every", show_args.sheet.every, "every n-th frame")->check(CLI::Range(1, 1000));
  w->add_option("--columns", show_args.sheet.columns)->check(CLI::Range(1, 1000));
  w->add_option("--scale", show_args.sheet.scale, "pixel size")->check(CLI::Range(1, 16));
  w->add_option("--out", show_args.out, "PNG file");

  MasksArgs masks_args;
  CLI::App* m = app.add_subcommand("masks", "show the mask predictor's choice for an image");
  m->add_option("--image", masks_args.image, "PNG or JPEG, any size")->required();
  m->add_option("--instruction", masks_args.instruction)->required();
  m->add_option("--scale", masks_args.scale, "pixel size")->check(CLI::Range(1, 16));
  m->add_flag("--own-cube-only", masks_args.options.own_cube_only,
              "each encoder only its own cube (MaskOptions::own_cube_only)");
  m->add_option("--out", masks_args.out, "PNG file");

  TraceOptions trace_options;
  std::string trace_spec, video_size;
  CLI::App* t =
      app.add_subcommand("trace", "run episodes with the model in process and write traces");
  t->add_option("--model", trace_options.model, "model bundle folder")->required();
  t->add_option("--spec", trace_spec, "episode spec JSON")->required();
  t->add_option("--out", trace_options.out, "folder for one trace folder per episode")->required();
  t->add_option("--er-iterations", trace_options.er_iterations,
                "error regression iterations (default: the model's; 0: none)")
      ->check(CLI::Range(0, 100));
  t->add_option("--video-size", video_size, "also keep the video camera's frames, WxH");
  t->add_flag("--training-slvs", trace_options.training_slvs,
              "run each episode on its training sequence's SLV (ids from specs --demonstrations)");

  CLI11_PARSE(app, argc, argv);
  if (*r) render(render_args);
  if (*s) specs(spec_args);
  if (*u) run(run_args);
  if (*e) eval(eval_args);
  if (*c) collect(collect_options, collect_out);
  if (*w) show(show_args);
  if (*m) masks(masks_args);
  if (*t) trace(trace_spec, video_size, trace_options);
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
