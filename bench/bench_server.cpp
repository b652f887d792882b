// Round trips and throughput of slv-server over loopback, with the project's own HTTP client
// (cpp-httplib, keep-alive): the server (Service + HttpServer, the code of the slv-server binary)
// runs in this process on an ephemeral port, the clients in threads beside it, so client and
// server share the machine's cores as a load generator on the same host would.
//
//   bench_server [--model DIR] [--seconds S] [--clients N] [--threads T]
//   bench_server --save-model DIR     writes the random model and exits (for bench/wrk_step.sh)
//
// Without --model, a model of the default architecture with random weights is built (timings do
// not depend on the weights' values). Measured:
//   - the model's own step and error regression, called in process (the compute time);
//   - a step's round trip (session form and stateless form), one client: p50, p99;
//   - the error regression's round trip (POST /v1/sessions), one client: p50, p99;
//   - steps per second with N clients each stepping a session of its own, against what the
//     compute time allows (one inference worker: 1 / the model's mean time per step, as the
//     answers of the same window report it).
// clang-format off
#include "bundle/bundle.h"
#include "scene.h"
#include "server/engine.h"
#include "text/paraphrase.h"
#include "autodiff/tape.h"
#include "server/http_server.h"
#include <httplib.h>
// clang-format on
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "bgr_png.h"
#include "io/base64.h"

namespace {

using namespace slv;
using namespace slv::server;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p / 100.0 * double(v.size())))];
}

// The default architecture with random weights and the Panda's joint ranges.
LoadedBundle random_bundle(const std::string& dir) {
  BundleInfo info;
  info.normalisation.joint_min.assign(sim::kJointLower.begin(), sim::kJointLower.end());
  info.normalisation.joint_max.assign(sim::kJointUpper.begin(), sim::kJointUpper.end());
  std::vector<std::string> corpus;
  for (const InstructionMeaning& m : all_meanings())
    for (const Paraphrase& p : generate_paraphrases(m, ParaphraseSplit::Train))
      corpus.push_back(p.text);
  // The language model's vocabulary is the tokenizer's, which the small corpus leaves short.
  const Tokenizer tokenizer = Tokenizer::train(corpus, info.config.rwkv.vocab, {"<|endoftext|>"});
  info.config.rwkv.vocab = tokenizer.vocab_size();
  Rng rng(1);
  JointModel model(info.config, rng);
  save_bundle(dir, model, tokenizer, info, DType::F32);
  return load_bundle(dir);
}

// A 64x64 camera frame with two coloured blocks, as PNG.
std::string frame_png(int seed) {
  cv::Mat image(64, 64, CV_8UC3, cv::Scalar(170, 175, 180));
  cv::rectangle(image, {10 + seed % 8, 30}, {18 + seed % 8, 38}, cv::Scalar(40, 40, 200),
                cv::FILLED);
  cv::rectangle(image, {40, 34}, {48, 42}, cv::Scalar(200, 60, 40), cv::FILLED);
  return bgr_png(image);
}

struct Bodies {
  std::string regress, step;
};

Bodies bodies(const Engine& engine) {
  const std::string image = [] {
    const std::string png = frame_png(0);
    return base64_encode(reinterpret_cast<const uint8_t*>(png.data()), png.size());
  }();
  std::vector<double> joints;
  for (int j = 0; j < engine.joints(); ++j)
    joints.push_back(0.5 * (engine.info().normalisation.joint_min[j] +
                            engine.info().normalisation.joint_max[j]));
  return {json{{"instruction", "Lift the red cube"}, {"image", image}, {"joints", joints}}.dump(),
          json{{"image", image}, {"joints", joints}}.dump()};
}

void report(const char* what, const std::vector<double>& ms) {
  std::printf("| %-44s | %8.3f | %8.3f | %6zu |\n", what, percentile(ms, 50), percentile(ms, 99),
              ms.size());
}

}  // namespace

int main(int argc, char** argv) {
  retain_freed_memory();
  std::string model_dir, save_dir;
  double seconds = 10;
  int clients = 32, compute_threads = 2;
  CLI::App app{"bench_server: round trips and throughput of slv-server over loopback"};
  app.add_option("--model", model_dir, "A model bundle (default: random default-size weights)");
  app.add_option("--save-model", save_dir, "Write the random model there and exit");
  app.add_option("--seconds", seconds, "Seconds of each timed phase")->capture_default_str();
  app.add_option("--clients", clients, "Concurrent clients of the throughput phase")
      ->capture_default_str();
  app.add_option("--threads", compute_threads, "The model's compute threads")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  set_num_threads(compute_threads);

  if (!save_dir.empty()) {
    random_bundle(save_dir);
    return 0;
  }
  const std::string scratch = std::filesystem::temp_directory_path() / "slv_bench_server_bundle";
  LoadedBundle bundle = model_dir.empty() ? random_bundle(scratch) : load_bundle(model_dir);
  auto engine = std::make_unique<Engine>(std::move(bundle));
  const Bodies body = bodies(*engine);

  // The compute time: the model called in process, as the inference worker calls it.
  const Limits limits;
  const ModelShape shape = model_shape(*engine);
  const RegressRequest regress =
      regress_request(body_from_json(body.regress, limits), shape, limits);
  const StepRequest step = step_request(body_from_json(body.step, limits), shape, limits, false);
  std::vector<double> regress_ms, step_ms;
  RegressResult regressed;
  for (int i = 0; i < 20; ++i) {
    const auto start = Clock::now();
    regressed = engine->regress(regress);
    regress_ms.push_back(ms_since(start));
  }
  EpisodeState state = regressed.state;
  for (const auto until = Clock::now() + std::chrono::duration<double>(seconds / 2);
       Clock::now() < until;) {
    const auto start = Clock::now();
    engine->step(state, step);
    step_ms.push_back(ms_since(start));
  }

  ServiceOptions options;
  options.queue_capacity = size_t(clients) * 2;
  options.max_sessions = size_t(clients) * 2;
  options.state_key = "bench";
  Service service(options);
  service.set_engine(std::move(engine));
  HttpOptions http_options;
  http_options.port = 0;
  http_options.threads = clients + 2;  // each keep-alive client holds a connection thread
  HttpServer http(service, http_options);
  if (!http.bind()) return 1;
  std::thread serving([&] { http.run(); });
  const int port = http.port();

  std::printf("| what (%d compute threads) %*s | p50 ms   | p99 ms   | n      |\n", compute_threads,
              18, "");
  std::printf("|%s|----------|----------|--------|\n", std::string(46, '-').c_str());
  report("model step, in process", step_ms);
  report("model error regression, in process", regress_ms);

  httplib::Client client("127.0.0.1", port);
  client.set_keep_alive(true);
  client.set_tcp_nodelay(true);  // else Nagle and delayed ACKs add about 40 ms to each request
  std::vector<double> er_trip;
  std::string id, blob;
  for (int i = 0; i < 20; ++i) {
    const auto start = Clock::now();
    auto r = client.Post("/v1/sessions", body.regress, "application/json");
    er_trip.push_back(ms_since(start));
    if (!r || r->status != 201) return 1;
    id = json::parse(r->body)["session_id"];
  }
  blob = json::parse(client.Post("/v1/regress", body.regress, "application/json")->body)["state"];
  report("POST /v1/sessions (error regression) round trip", er_trip);

  const auto time_steps = [&](const std::string& path, const std::function<std::string()>& make) {
    std::vector<double> trip;
    for (const auto until = Clock::now() + std::chrono::duration<double>(seconds / 2);
         Clock::now() < until;) {
      const std::string request = make();
      const auto start = Clock::now();
      auto r = client.Post(path, request, "application/json");
      trip.push_back(ms_since(start));
      if (!r || r->status != 200) std::exit(1);
      if (path == "/v1/step") blob = json::parse(r->body)["state"];
    }
    return trip;
  };
  report("POST /v1/sessions/{id}/step round trip",
         time_steps("/v1/sessions/" + id + "/step", [&] { return body.step; }));
  report("POST /v1/step (stateless) round trip", time_steps("/v1/step", [&] {
           json j = json::parse(body.step);
           j["state"] = blob;
           return j.dump();
         }));

  // Throughput: every client steps a session of its own as fast as it is answered. The sessions
  // are made first, so their error regressions stay out of the timed window.
  std::vector<std::string> paths;
  for (int c = 0; c < clients; ++c) {
    auto created = client.Post("/v1/sessions", body.regress, "application/json");
    if (!created || created->status != 201) return 1;
    paths.push_back("/v1/sessions/" + json::parse(created->body)["session_id"].get<std::string>() +
                    "/step");
  }
  // The bound is the model's own time per step during this window, as each answer reports it
  // (timings_ms.step): the in-process figure above comes from a quieter machine.
  std::atomic<long> steps{0}, failures{0};
  std::atomic<double> compute_ms{0};
  std::vector<std::thread> threads;
  const auto start = Clock::now();
  const auto until = start + std::chrono::duration<double>(seconds);
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      httplib::Client own("127.0.0.1", port);
      own.set_keep_alive(true);
      own.set_tcp_nodelay(true);
      while (Clock::now() < until) {
        auto r = own.Post(paths[c], body.step, "application/json");
        if (r && r->status == 200) {
          ++steps;
          const double ms = json::parse(r->body)["timings_ms"]["step"];
          for (double seen = compute_ms; !compute_ms.compare_exchange_weak(seen, seen + ms);) {
          }
        } else
          ++failures;
      }
    });
  for (std::thread& t : threads) t.join();
  const double elapsed = ms_since(start) / 1000;
  const double rate = double(steps) / elapsed, bound = 1000.0 * double(steps) / compute_ms;
  std::printf(
      "\n%d clients, %.1f s: %.0f steps/s (%ld failed); the engine's mean %.3f ms per step "
      "in this window allows %.0f/s on the one inference worker: %.0f %%\n",
      clients, elapsed, rate, long(failures), compute_ms / double(steps), bound,
      100 * rate / bound);
  http.stop();
  serving.join();
  std::filesystem::remove_all(scratch);
  return failures == 0 ? 0 : 1;
}
