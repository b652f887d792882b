// slv-server: the REST inference server (DESIGN §7). It listens at once, loads the model in the
// background (/v2/health/ready answers 503 until it is loaded), and on SIGTERM or SIGINT drains:
// readiness turns 503, new sessions are refused, requests in flight finish, then it exits.
//
// Every flag has an environment variable (SLV_PORT, SLV_MODEL, ...); `slv-server --help` lists
// them. `slv-server --healthcheck` asks a running server on the same host and port whether it is
// live (with --ready: ready), for container health checks without curl.
// First: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "server/http_server.h"
// clang-format off
#include <httplib.h>
// clang-format on

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "autodiff/tape.h"

namespace {

using namespace slv::server;

struct Flags {
  HttpOptions http;
  ServiceOptions service;
  std::string model = "models/default";
  int compute_threads = 2;
  double drain_seconds = 2;
  int session_ttl_seconds = 600;
  bool healthcheck = false;
  bool ready = false;  // the health check asks for readiness, not liveness
};

int healthcheck(const Flags& f) {
  httplib::Client client(f.http.host == "0.0.0.0" ? "127.0.0.1" : f.http.host, f.http.port);
  client.set_connection_timeout(2, 0);
  client.set_read_timeout(2, 0);
  const auto res = client.Get(f.ready ? "/v2/health/ready" : "/v2/health/live");
  return res && res->status == 200 ? 0 : 1;
}

int serve(Flags f) {
  // Signals go to the waiting thread below only: block them before any thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  slv::set_num_threads(f.compute_threads);
  f.service.session_ttl = std::chrono::seconds(f.session_ttl_seconds);
  f.service.limits.max_body_bytes = f.http.max_body_bytes;
  f.service.log_internal_error = [](const std::string& what) {
    log_line("error", {{"exception", what}});
  };
  Service service(f.service);
  HttpServer http(service, f.http);
  if (!http.bind()) {
    log_line("fatal",
             {{"message", "cannot listen on " + f.http.host + ":" + std::to_string(f.http.port)}});
    return 1;
  }
  log_line("info", {{"message", "listening"}, {"host", f.http.host}, {"port", http.port()}});

  std::thread loader([&] {
    try {
      const auto start = std::chrono::steady_clock::now();
      auto engine = std::make_unique<Engine>(slv::load_bundle(f.model));
      const std::string version = engine->model_version();
      service.set_engine(std::move(engine));
      log_line("info",
               {{"message", "model loaded"},
                {"model", f.model},
                {"version", version},
                {"seconds",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
    } catch (const std::exception& e) {
      log_line("fatal",
               {{"message", "cannot load the model"}, {"model", f.model}, {"error", e.what()}});
      std::exit(1);
    }
  });
  std::thread waiter([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    log_line("info", {{"message", "draining"}, {"signal", signal}});
    service.start_draining();
    // Load balancers take a moment to see readiness fall; then stop taking connections.
    std::this_thread::sleep_for(std::chrono::duration<double>(f.drain_seconds));
    http.stop();
  });
  http.run();  // returns once stopped and the requests in flight are answered
  waiter.join();
  loader.join();
  log_line("info", {{"message", "stopped"}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  slv::retain_freed_memory();
  Flags f;
  CLI::App app{"slv-server: the REST inference server of the slv model"};
  app.option_defaults()->always_capture_default();
  app.add_option("--model", f.model, "Model bundle folder")->envname("SLV_MODEL");
  app.add_option("--host", f.http.host, "Address to listen on (0.0.0.0 for every interface)")
      ->envname("SLV_HOST");
  app.add_option("--port", f.http.port, "Port (0: any free port)")
      ->envname("SLV_PORT")
      ->check(CLI::Range(0, 65535));
  app.add_option("--threads", f.compute_threads, "Compute threads of the model")
      ->envname("SLV_THREADS")
      ->check(CLI::Range(1, 256));
  app.add_option("--http-threads", f.http.threads,
                 "Connections served at once (each keep-alive client holds one)")
      ->envname("SLV_HTTP_THREADS")
      ->check(CLI::Range(1, 1024));
  app.add_option("--queue", f.service.queue_capacity,
                 "Model calls that may wait; beyond it requests get 503")
      ->envname("SLV_QUEUE")
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-sessions", f.service.max_sessions, "Server-held sessions at most")
      ->envname("SLV_MAX_SESSIONS")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--session-ttl", f.session_ttl_seconds, "Seconds an idle session is kept")
      ->envname("SLV_SESSION_TTL")
      ->check(CLI::Range(1, 86400 * 7));
  app.add_option("--max-body", f.http.max_body_bytes, "Largest request body in bytes")
      ->envname("SLV_MAX_BODY")
      ->check(CLI::Range(size_t(1024), size_t(1) << 30));
  app.add_option("--max-image-pixels", f.service.limits.max_image_pixels,
                 "Largest decoded image in pixels (against decompression bombs)")
      ->envname("SLV_MAX_IMAGE_PIXELS");
  app.add_option("--read-timeout", f.http.read_timeout_seconds, "Seconds")
      ->envname("SLV_READ_TIMEOUT")
      ->check(CLI::Range(1, 600));
  app.add_option("--write-timeout", f.http.write_timeout_seconds, "Seconds")
      ->envname("SLV_WRITE_TIMEOUT")
      ->check(CLI::Range(1, 600));
  app.add_option("--api-key", f.service.api_key,
                 "If set, the /v1 routes need \"Authorization: Bearer <key>\"")
      ->envname("SLV_API_KEY");
  app.add_option("--state-key", f.service.state_key,
                 "Secret that authenticates the stateless API's state blobs; replicas share it")
      ->envname("SLV_STATE_KEY");
  app.add_option("--model-name", f.service.model_name, "The model's name under /v2/models")
      ->envname("SLV_MODEL_NAME");
  app.add_option("--drain-seconds", f.drain_seconds,
                 "After SIGTERM: seconds of refusing new sessions before the listener closes")
      ->envname("SLV_DRAIN_SECONDS")
      ->check(CLI::Range(0.0, 300.0));
  app.add_flag("--healthcheck", f.healthcheck,
               "Ask the server at --host:--port whether it is live; exit 0 if so, 1 if not");
  app.add_flag("--ready", f.ready,
               "With --healthcheck: ask whether it is ready (the model loaded, not draining)");
  CLI11_PARSE(app, argc, argv);
  if (f.healthcheck) return healthcheck(f);
  return serve(f);
}
