// Traces of in-process episodes, for the analysis of the model as in the paper's §V-B
// (`slv-sim trace`, then scripts/report.py; docs/report.md). Each episode of a spec file runs with
// a tracing LocalPolicy and is written to <out>/<id>/:
//
//   trace.json       {"format": "slv-trace", "version": 1,
//                     "episode": the episode as in a spec file, "success", "reason",
//                     "model": {"model_version", "image_size", "joints", "lstm_hidden",
//                               "transformer_layers", "heads",
//                               "tokens": ["ja", "pt1", ..., "pt6"]},
//                     "regression": the server's answer to the regression (slv, er.loss per
//                                   iteration, decoded_instruction, attention_points, masks, ...),
//                     "frames": {"count": n, "model": "frames", "model_size": [w, h],
//                                "video": "video" or null, "video_size": [w, h] or null},
//                     "steps": [{"step", "joints" (measured), "joint_targets" (the model's; the
//                                gripper's command is GripperLoop's, policy.h),
//                                "encoded_points" and "predicted_points" ([x, y] pixels of the
//                                model's image, 6 each), "lstm_top_h" (the LSTM's top layer after
//                                the step), "attention" ([layer][head][token][token], row i: how
//                                token i attends to each token)}, ...]}
//   frames/NNNN.png  the model's camera image at each control step: step i saw frame i, and the
//                    last frame is the state after the last step (count: steps + 1)
//   video/NNNN.png   the same instants from the "video" camera, with a video size
//
// Tokens: "ja" is the joint token, "pt1".."pt3" the points of encoder (i-b), "pt4".."pt6" those
// of encoder (i-c) (Satrrnn::attend).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "episode_spec.h"
#include "local_policy.h"
#include "renderer.h"
#include "runner.h"
#include "scene.h"

namespace slv::sim {

struct TraceOptions {
  std::string model;                      // the bundle folder
  std::string out;                        // one folder per episode is made in here
  int er_iterations = -1;                 // -1: the bundle's default; 0: no error regression
  int video_width = 0, video_height = 0;  // video/ frames at this size (0: none)
  bool training_slvs = false;             // LocalPolicyOptions::training_slvs
};

struct TracedEpisode {
  std::string dir;  // <out>/<id>
  EpisodeResult result;
};

// "WxH", for example "320x240": the video size of --video-size. Throws std::invalid_argument.
std::pair<int, int> parse_video_size(const std::string& text);

// trace.json's content for an episode `policy` (tracing on) has just run.
nlohmann::json trace_json(const EpisodeResult& result, const LocalPolicy& policy);

// Runs every episode and writes its folder (replacing one already there); reports each finished
// episode on `progress` as "[1/3] lift-0: success after 57 steps -> out/lift-0". Throws
// BundleError for a bad bundle, std::invalid_argument for a video size the renderer cannot make,
// std::runtime_error when a file cannot be written.
std::vector<TracedEpisode> trace_episodes(
    const std::vector<EpisodeSpec>& episodes, const TraceOptions& options, Scene& scene,
    Renderer& renderer, const std::function<void(const std::string&)>& progress = {});

}  // namespace slv::sim
