// The episode's reach record (runner.h): where the hand was when it was first told to close and
// how near it came to each cube, for the scripted expert, which grasps its cube, and for a hand
// that stays where it starts.
#include <gtest/gtest.h>

#include "collect.h"
#include "runner.h"

namespace slv::sim {
namespace {

using json = nlohmann::json;

EpisodeSpec lift_spec(int step_limit) {
  EpisodeSpec s;
  s.goal = {Task::Lift, CubeColour::Green, CubeColour::Green};
  s.layout = layout_at_slots(demonstration_arrangements()[0]);
  s.instruction = canonical_instruction(s.goal);
  s.step_limit = step_limit;
  s.seed = 5;
  s.id = "reach";
  return s;
}

// Holds the joints it measured first: the hand stays open above the table.
class StayPolicy : public Policy {
 public:
  void begin(const EpisodeSpec&, const Observation& first) override { start_ = first.joints; }
  Joints act(const Observation&) override { return start_; }

 private:
  Joints start_{};
};

RunOptions without_images() {
  RunOptions o;
  o.render_images = false;
  return o;
}

TEST(Reach, TheExpertIsToldToCloseAtItsCubeAndComesNearerToItThanToTheOthers) {
  Scene scene;
  Renderer renderer(scene.model());
  ExpertPolicy expert;
  const EpisodeResult r = run_episode(scene, renderer, expert, lift_spec(300), without_images());
  ASSERT_TRUE(r.success) << r.reason;
  ASSERT_GT(r.reach.first_close_step, 0);
  const auto green = static_cast<size_t>(CubeColour::Green);
  EXPECT_LT(r.reach.offset_at_first_close[green].norm(), 0.01);
  EXPECT_LT(r.reach.closest_m[green], 0.01);
  for (CubeColour other : {CubeColour::Red, CubeColour::Blue}) {
    EXPECT_GT(r.reach.offset_at_first_close[size_t(other)].norm(), 0.05) << colour_name(other);
    EXPECT_GT(r.reach.closest_m[size_t(other)], 0.05) << colour_name(other);
  }
  const json reach = result_json(r)["reach"];
  EXPECT_EQ(reach["first_close"]["step"], r.reach.first_close_step);
  EXPECT_EQ(reach["first_close"]["tcp_offset_m"]["green"].size(), 3u);
  EXPECT_DOUBLE_EQ(reach["closest_m"]["green"].get<double>(), r.reach.closest_m[green]);
}

TEST(Reach, AHandThatStaysOpenHasNoFirstCloseAndKeepsItsDistance) {
  Scene scene;
  Renderer renderer(scene.model());
  StayPolicy stay;
  const EpisodeResult r = run_episode(scene, renderer, stay, lift_spec(20), without_images());
  EXPECT_EQ(r.reach.first_close_step, -1);
  const json reach = result_json(r)["reach"];
  EXPECT_TRUE(reach["first_close"].is_null());
  for (CubeColour c : kAllColours) EXPECT_GT(r.reach.closest_m[size_t(c)], 0.1) << colour_name(c);

  const EpisodeResult none = run_episode(scene, renderer, stay, lift_spec(0), without_images());
  EXPECT_TRUE(result_json(none)["reach"]["closest_m"]["green"].is_null());
}

}  // namespace
}  // namespace slv::sim
