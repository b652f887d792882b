// Writes the rendered fixtures of the mask predictor's tests (tests/perception/fixtures/): for each
// scene a 64x64 front image NAME.png and its ground truth NAME_labels.png (grey 0 for no cube, 80,
// 160, 240 for the red, green and blue cube, from the renderer's geom-id view).
//
//   build/tests/make_mask_fixtures tests/perception/fixtures
//
// The scenes: six arrangements at the training positions that put every colour on every slot,
// six layouts from the test range, and frames of expert episodes: a cube partly covered by the
// closing gripper, a cube held in the air, a cube being pushed over, a rolled cube, a cube carried
// above another and two stacked cubes.
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "autodiff/tape.h"
#include "cube_labels.h"

namespace slv::sim {
namespace {

void write_fixture(const std::string& dir, const std::string& name, const LabelledFrame& f) {
  write_png(f.image, dir + "/" + name + ".png");
  Image labels{f.image.width, f.image.height, std::vector<uint8_t>(f.image.rgb.size())};
  for (size_t i = 0; i < f.labels.size(); ++i)
    for (size_t c = 0; c < 3; ++c) labels.rgb[3 * i + c] = uint8_t(80 * f.labels[i]);
  write_png(labels, dir + "/" + name + "_labels.png");
  std::printf("%s\n", name.c_str());
}

// The first frame from `from` on where the named cube shows between 6 and 14 pixels.
size_t partly_covered(const std::vector<LabelledFrame>& frames, CubeColour c, size_t from) {
  for (size_t f = from; f < frames.size(); ++f) {
    const int n = count_label(frames[f].labels, c);
    if (n >= 6 && n <= 14) return f;
  }
  throw std::runtime_error("no frame with the cube partly covered");
}

void make(const std::string& dir) {
  std::filesystem::create_directories(dir);
  Scene scene;
  Renderer renderer(scene.model());
  const auto still = [&](const Layout& layout) {
    scene.reset(layout);
    return LabelledFrame{renderer.render(scene.data(), "front", 64, 64),
                         cube_labels(renderer, scene)};
  };
  for (int k = 0; k < 6; ++k)
    write_fixture(dir, "training_" + std::to_string(k),
                  still(layout_at_slots({k, (k + 2) % 6, (k + 4) % 6})));
  std::mt19937_64 rng(5);
  for (int k = 0; k < 6; ++k)
    write_fixture(dir, "test_range_" + std::to_string(k), still(random_test_layout(rng)));

  const auto episode = [&](Task task, CubeColour cube, CubeColour base, const Arrangement& at) {
    EpisodeSpec spec;
    spec.goal = {task, cube, base};
    spec.layout = layout_at_slots(at);
    spec.seed = 1;
    return labelled_episode(scene, renderer, spec);
  };
  const std::vector<LabelledFrame> lift =
      episode(Task::Lift, CubeColour::Green, CubeColour::Green, {3, 1, 5});
  write_fixture(dir, "lift_grasping", lift[partly_covered(lift, CubeColour::Green, 10)]);
  write_fixture(dir, "lift_held", lift.back());
  const std::vector<LabelledFrame> roll =
      episode(Task::Roll, CubeColour::Blue, CubeColour::Blue, {0, 2, 4});
  write_fixture(dir, "roll_pushing", roll[roll.size() / 2]);
  write_fixture(dir, "roll_rolled", roll.back());
  const std::vector<LabelledFrame> stack =
      episode(Task::Stack, CubeColour::Red, CubeColour::Blue, {1, 3, 5});
  write_fixture(dir, "stack_carrying", stack[stack.size() / 2]);
  write_fixture(dir, "stack_stacked", stack.back());
}

}  // namespace
}  // namespace slv::sim

int main(int argc, char** argv) {
  slv::retain_freed_memory();
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_mask_fixtures DIR\n");
    return 2;
  }
  try {
    slv::sim::make(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_mask_fixtures: %s\n", e.what());
    return 1;
  }
}
