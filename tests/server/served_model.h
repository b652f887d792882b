// The small random test model served by the real slv-server binary from a folder of this test
// process, with the OpenAPI document the server itself serves (so the tests also check that the
// served document is the one in api/openapi.yaml).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "small_bundle.h"
// After every Eigen header: httplib.h pulls in <resolv.h>, whose `_res` macro breaks them.
#include "http_client.h"
#include "server_process.h"

namespace slv::server {

class ServedModel {
 public:
  // `name` tells apart the servers of one test process; `flags` go to the server.
  explicit ServedModel(const std::string& name, const std::vector<std::string>& flags = {},
                       double drain_seconds = 0.5)
      // CTest runs each test as a process of its own, in parallel: each needs its own folder.
      : dir_(testing::TempDir() + "/slv_" + name + "_" + std::to_string(getpid())) {
    std::filesystem::remove_all(dir_);
    LoadedBundle b = small_bundle();
    save_bundle(dir_ + "/bundle", *b.model, b.tokenizer, b.info, DType::F32);
    process_ = std::make_unique<ServerProcess>(dir_ + "/bundle", dir_ + "/server.log",
                                               drain_seconds, flags);
    ready_ = process_->wait_ready();
    httplib::Client c("127.0.0.1", process_->port());
    const auto document = c.Get("/openapi.yaml");
    if (ready_ && document) api_ = std::make_unique<OpenApiDocument>(document->body);
    ready_ = ready_ && api_ != nullptr;
  }
  ~ServedModel() {
    process_.reset();
    std::filesystem::remove_all(dir_);
  }
  bool ready() const { return ready_; }
  int port() const { return process_->port(); }
  ServerProcess& process() { return *process_; }
  const OpenApiDocument& api() const { return *api_; }
  CheckedClient client() const { return CheckedClient(process_->port(), *api_); }

 private:
  std::string dir_;
  std::unique_ptr<ServerProcess> process_;
  std::unique_ptr<OpenApiDocument> api_;
  bool ready_ = false;
};

}  // namespace slv::server
