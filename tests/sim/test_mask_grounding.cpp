// The mask predictor on the simulator's own frames, against ground truth from the renderer's
// geom-id view: over expert episodes of every task at the training positions and over the test
// range, with training paraphrases as instructions (colour synonyms included), the region fed to
// encoder (i-b) is the named cube and, for Stack, the one fed to (i-c) the base cube, in at least
// 99 % of the frames where that cube is visible (6 or more pixels). Prints the counts.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "cube_labels.h"
#include "episode_spec.h"
#include "runner.h"

namespace slv::sim {
namespace {

// Fewer pixels of a cube are its anti-aliased rim between the fingers, which no colour
// segmentation can tell from the table: the cube counts as hidden then.
constexpr int kVisiblePixels = 6;

// The expert, grading the mask predictor on every frame it is shown.
class GradingExpert : public ExpertPolicy {
 public:
  explicit GradingExpert(Renderer& renderer) : renderer_(renderer) {}
  void begin(const EpisodeSpec& spec, const Observation& first) override {
    goal_ = spec.goal;
    sentences_ = generate_paraphrases(instruction_meaning(spec.goal), ParaphraseSplit::Train);
    ExpertPolicy::begin(spec, first);
  }
  Joints act(const Observation& now) override {
    const std::string& instruction = sentences_[size_t(now.step * 7) % sentences_.size()].text;
    const MaskPrediction p = predict_masks(*now.image, instruction);
    last_image_ = now.image;
    const std::vector<uint8_t> labels = cube_labels(renderer_, *now.scene);
    grade(p, p.region_b, labels, goal_.cube, instruction);
    if (goal_.task == Task::Stack) grade(p, p.region_c, labels, goal_.base, instruction);
    return ExpertPolicy::act(now);
  }
  int graded = 0, right = 0, hidden = 0;
  double farthest = 0;  // the largest colour distance of a right choice

 private:
  void grade(const MaskPrediction& p, int region, const std::vector<uint8_t>& labels,
             CubeColour cube, const std::string& instruction) {
    if (count_label(labels, cube) < kVisiblePixels) {
      ++hidden;
      return;
    }
    ++graded;
    const bool ok = region >= 0 && region_is_cube(p.regions[size_t(region)].region, labels, cube);
    right += ok;
    if (ok) farthest = std::max(farthest, p.regions[size_t(region)].colour_distance);
    if (!ok) {
      std::printf("  wrong: \"%s\" (%s cube, %d pixels visible, rule %s)", instruction.c_str(),
                  colour_name(cube), count_label(labels, cube), mask_rule_name(p.rule));
      for (const RankedRegion& r : p.regions)
        std::printf(" [%d px rgb %.0f %.0f %.0f d %.1f]", r.region.pixels, r.region.mean_rgb[0],
                    r.region.mean_rgb[1], r.region.mean_rgb[2], r.colour_distance);
      std::printf("\n");
      if (std::getenv("SLV_DUMP")) {
        static int n = 0;
        write_png(*last_image_, "/tmp/wrong_" + std::to_string(n++) + ".png");
      }
    }
  }

  Renderer& renderer_;
  const Image* last_image_ = nullptr;
  TaskGoal goal_;
  std::vector<Paraphrase> sentences_;
};

TEST(MaskGrounding, TheNamedCubesAreChosenInAtLeast99PercentOfVisibleFrames) {
  Scene scene;
  Renderer renderer(scene.model());
  GradingExpert expert(renderer);
  std::mt19937_64 rng(21);
  const std::vector<Arrangement> arrangements = held_out_arrangements();
  int episode = 0;
  for (Task task : {Task::Lift, Task::Roll, Task::Stack}) {
    for (bool test_range : {false, true}) {
      EpisodeSpec spec;
      spec.goal = {task, kAllColours[size_t(episode) % 3], kAllColours[size_t(episode + 1) % 3]};
      if (task != Task::Stack) spec.goal.base = spec.goal.cube;
      spec.layout = test_range ? random_test_layout(rng)
                               : layout_at_slots(arrangements[size_t(episode * 13) % 80]);
      spec.seed = rng();
      spec.id = "grading-" + std::to_string(episode++);
      run_episode(scene, renderer, expert, spec);
    }
  }
  std::printf(
      "mask grounding: %d of %d visible named cubes right (%d hidden frames skipped); the "
      "farthest right colour lay %.1f from its word\n",
      expert.right, expert.graded, expert.hidden, expert.farthest);
  EXPECT_GE(expert.graded, 300);
  EXPECT_GE(expert.right, 0.99 * expert.graded);
}

}  // namespace
}  // namespace slv::sim
