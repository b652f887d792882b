#include "local_policy.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "io/files.h"
#include "server/service.h"

namespace slv::sim {

LocalPolicy::LocalPolicy(const std::string& bundle_dir, LocalPolicyOptions options)
    : options_(options), engine_(std::make_unique<server::Engine>(load_bundle(bundle_dir))) {
  if (engine_->joints() != kJoints)
    throw BundleError(bundle_dir + ": the model has " + std::to_string(engine_->joints()) +
                      " joints, the simulator " + std::to_string(kJoints));
  if (!options_.training_slvs) return;
  const std::string path = (std::filesystem::path(bundle_dir) / "training_slvs.json").string();
  try {
    const nlohmann::json file = nlohmann::json::parse(read_file_bytes(path));
    for (const nlohmann::json& s : file.at("sequences")) {
      std::vector<float> slv = s.at("slv").get<std::vector<float>>();
      if (int(slv.size()) != engine_->slv_dim())
        throw BundleError(path + ": an SLV of " + std::to_string(slv.size()) + " values, not " +
                          std::to_string(engine_->slv_dim()));
      training_slvs_[s.at("id").get<std::string>()] = std::move(slv);
    }
  } catch (const nlohmann::json::exception& e) {
    throw BundleError(path + ": " + e.what());
  }
}

void LocalPolicy::begin(const EpisodeSpec& spec, const Observation& first) {
  server::RegressRequest request;
  request.instruction = spec.instruction;
  request.image = *first.image;
  const Joints joints = within_joint_limits(first.joints);  // as HttpPolicy sends them
  request.joints.assign(joints.begin(), joints.end());
  request.er = engine_->info().er;
  if (options_.er_iterations >= 0) request.er.iterations = options_.er_iterations;
  // Nothing of the previous episode survives a regression that fails.
  regression_ = {};
  steps_.clear();
  step_ms_.clear();
  gripper_.reset();
  regression_ = engine_->regress(request);
  state_ = regression_.state;
  if (options_.training_slvs) {
    const auto it = training_slvs_.find(spec.id);
    if (it == training_slvs_.end())
      throw std::invalid_argument("episode \"" + spec.id +
                                  "\" names no training sequence of the model");
    state_.slv = it->second;
  }
}

Joints LocalPolicy::act(const Observation& now) {
  const Joints joints = within_joint_limits(gripper_.model_input(now.joints));
  const server::StepRequest request{*now.image, {joints.begin(), joints.end()}, {}};
  TracedStep traced;
  traced.result = engine_->step(state_, request, options_.trace ? &traced.internals : nullptr);
  step_ms_.push_back(traced.result.ms);
  Joints out;
  std::copy_n(traced.result.joint_targets.begin(), kJoints, out.begin());
  if (options_.trace) {
    traced.joints = now.joints;
    traced.lstm_h = state_.lstm_h.back();
    steps_.push_back(std::move(traced));
  }
  return gripper_.targets(out);
}

nlohmann::json LocalPolicy::report() const {
  // Through text and back as the server sends it, so that a decoded instruction that is not valid
  // UTF-8 (a model can decode any bytes) reads as HttpPolicy would see it, with U+FFFD.
  const nlohmann::json regression =
      nlohmann::json::parse(server::regression_json(regression_, engine_->model_version())
                                .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  nlohmann::json r = {{"regression", regression}};
  if (!step_ms_.empty()) r["step_ms"] = step_times_json(step_ms_);
  return r;
}

}  // namespace slv::sim
