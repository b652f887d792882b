// Ground truth for the perception tests: which cube each pixel of the front camera shows, from the
// renderer's geom-id view (0 none, 1 + CubeColour for a cube), and expert episodes recorded with
// it frame by frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "perception/mask_predictor.h"
#include "policy.h"
#include "renderer.h"
#include "runner.h"
#include "scene.h"

namespace slv::sim {

inline std::vector<uint8_t> cube_labels(Renderer& renderer, const Scene& scene, int size = 64) {
  int geom_of[kCubes];
  for (CubeColour c : kAllColours)
    geom_of[int(c)] =
        mj_name2id(scene.model(), mjOBJ_GEOM, (std::string(colour_name(c)) + "_cube_geom").c_str());
  const std::vector<int> ids = renderer.render_geom_ids(scene.data(), "front", size, size);
  std::vector<uint8_t> labels(ids.size(), 0);
  for (size_t i = 0; i < ids.size(); ++i)
    for (int c = 0; c < kCubes; ++c)
      if (ids[i] == geom_of[c]) labels[i] = uint8_t(1 + c);
  return labels;
}

inline int count_label(const std::vector<uint8_t>& labels, CubeColour c) {
  int n = 0;
  for (uint8_t l : labels) n += l == 1 + int(c);
  return n;
}

// Whether a region is mostly (at least half its pixels) the cube of colour `c`.
inline bool region_is_cube(const Region& region, const std::vector<uint8_t>& labels, CubeColour c) {
  int on = 0;
  for (size_t i = 0; i < labels.size(); ++i) on += region.mask[i] && labels[i] == 1 + int(c);
  return 2 * on >= region.pixels;
}

struct LabelledFrame {
  Image image;
  std::vector<uint8_t> labels;
};

// The scripted expert, keeping every front image it is shown with its ground-truth labels.
class LabellingExpert : public ExpertPolicy {
 public:
  explicit LabellingExpert(Renderer& renderer) : renderer_(renderer) {}
  Joints act(const Observation& now) override {
    frames.push_back({*now.image, cube_labels(renderer_, *now.scene)});
    return ExpertPolicy::act(now);
  }
  std::vector<LabelledFrame> frames;

 private:
  Renderer& renderer_;
};

// Runs one expert episode and returns its frames with labels.
inline std::vector<LabelledFrame> labelled_episode(Scene& scene, Renderer& renderer,
                                                   const EpisodeSpec& spec) {
  LabellingExpert expert(renderer);
  run_episode(scene, renderer, expert, spec);
  return std::move(expert.frames);
}

}  // namespace slv::sim
