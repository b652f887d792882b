// The mask predictor on the simulator's own frames, against ground truth from the renderer's
// geom-id view: over expert episodes of every task at the training positions and over the test
// range, with training paraphrases as instructions (colour synonyms included), the region fed to
// encoder (i-b) is the named cube and, for Stack, the one fed to (i-c) the base cube, in at least
// 99 % of the frames where that cube is visible (6 or more pixels). Prints the counts.
#include <gtest/gtest.h>

#include <cstdio>

#include "cube_labels.h"
#include "episode_spec.h"
#include "runner.h"

namespace slv::sim {
namespace {

// Fewer pixels of a cube are its anti-aliased rim between the fingers, which no colour
// segmentation can tell from the table: the cube counts as hidden then.
constexpr int kVisiblePixels = 6;

struct Grades {
  int graded = 0, right = 0, hidden = 0;
  double farthest = 0;  // the largest colour distance of a right choice

  void grade(const MaskPrediction& p, int region, const LabelledFrame& frame, CubeColour cube,
             const std::string& instruction) {
    if (count_label(frame.labels, cube) < kVisiblePixels) {
      ++hidden;
      return;
    }
    ++graded;
    const bool ok =
        region >= 0 && region_is_cube(p.regions[size_t(region)].region, frame.labels, cube);
    right += ok;
    if (ok) farthest = std::max(farthest, p.regions[size_t(region)].colour_distance);
    if (!ok) {
      std::printf("  wrong: \"%s\" (%s cube, %d pixels visible, rule %s)", instruction.c_str(),
                  colour_name(cube), count_label(frame.labels, cube), mask_rule_name(p.rule));
      for (const RankedRegion& r : p.regions)
        std::printf(" [%d px rgb %.0f %.0f %.0f d %.1f]", r.region.pixels, r.region.mean_rgb[0],
                    r.region.mean_rgb[1], r.region.mean_rgb[2], r.colour_distance);
      std::printf("\n");
    }
  }
};

TEST(MaskGrounding, TheNamedCubesAreChosenInAtLeast99PercentOfVisibleFrames) {
  Scene scene;
  Renderer renderer(scene.model());
  std::mt19937_64 rng(21);
  const std::vector<Arrangement> arrangements = held_out_arrangements();
  Grades grades;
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
      const std::vector<Paraphrase> sentences =
          generate_paraphrases(instruction_meaning(spec.goal), ParaphraseSplit::Train);
      const std::vector<LabelledFrame> frames = labelled_episode(scene, renderer, spec);
      for (size_t f = 0; f < frames.size(); ++f) {
        const std::string& instruction = sentences[f * 7 % sentences.size()].text;
        const MaskPrediction p = predict_masks(frames[f].image, instruction);
        grades.grade(p, p.region_b, frames[f], spec.goal.cube, instruction);
        if (task == Task::Stack)
          grades.grade(p, p.region_c, frames[f], spec.goal.base, instruction);
      }
    }
  }
  std::printf(
      "mask grounding: %d of %d visible named cubes right (%d hidden frames skipped); the "
      "farthest right colour lay %.1f from its word\n",
      grades.right, grades.graded, grades.hidden, grades.farthest);
  EXPECT_GE(grades.graded, 300);
  EXPECT_GE(grades.right, 0.99 * grades.graded);
}

}  // namespace
}  // namespace slv::sim
