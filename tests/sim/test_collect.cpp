// Recording demonstrations: which episodes the dataset holds (the split of
// arrangements between the dataset and case 1 of the evaluation, colours and
// slots covered), a small recording read back and recorded again, and its episodes as a spec.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>

#include "collect.h"
#include "scene.h"
#include "train/demonstrations.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;

int slot_of(const CubePlacement& p) {
  for (size_t s = 0; s < kTrainingSlots.size(); ++s)
    if (p.x == kTrainingSlots[s].x && p.y == kTrainingSlots[s].y) return int(s);
  return -1;
}

TEST(Arrangements, DemonstrationsAndCaseOneSplitAllOfThem) {
  const std::vector<Arrangement> shown = demonstration_arrangements(),
                                 held_out = held_out_arrangements();
  EXPECT_EQ(shown.size(), 40u);
  EXPECT_EQ(held_out.size(), 80u);
  std::set<Arrangement> all(shown.begin(), shown.end());
  for (const Arrangement& a : held_out) EXPECT_TRUE(all.insert(a).second) << "in both";
  EXPECT_EQ(all.size(), all_arrangements().size());
}

TEST(DemonstrationSpecs, FollowThePapersCountsAndCoverEverySlot) {
  const std::vector<EpisodeSpec> specs = demonstration_specs(CollectOptions{});
  ASSERT_EQ(specs.size(), 40u);
  const std::vector<Arrangement> shown = demonstration_arrangements();
  std::set<Arrangement> used;
  std::map<Task, std::set<int>> named_slots;
  std::set<std::pair<CubeColour, CubeColour>> stack_pairs;
  std::map<Task, int> count;
  std::set<uint64_t> seeds;
  for (const EpisodeSpec& s : specs) {
    Arrangement a;
    for (int c = 0; c < kCubes; ++c) a[c] = slot_of(s.layout[c]);
    EXPECT_NE(std::find(shown.begin(), shown.end(), a), shown.end()) << s.id;
    used.insert(a);
    named_slots[s.goal.task].insert(a[int(s.goal.cube)]);
    if (s.goal.task == Task::Stack) stack_pairs.insert({s.goal.cube, s.goal.base});
    EXPECT_EQ(s.instruction, canonical_instruction(s.goal));
    count[s.goal.task] += 1;
    seeds.insert(s.seed);
  }
  EXPECT_EQ(count[Task::Lift], 10);
  EXPECT_EQ(count[Task::Roll], 10);
  EXPECT_EQ(count[Task::Stack], 20);
  EXPECT_EQ(specs.front().goal.task, Task::Lift);
  EXPECT_EQ(specs.back().goal.task, Task::Stack);
  EXPECT_EQ(used.size(), 40u) << "each demonstration in its own arrangement";
  for (Task t : {Task::Lift, Task::Roll, Task::Stack})
    EXPECT_EQ(named_slots[t].size(), kTrainingSlots.size()) << task_name(t);
  EXPECT_EQ(stack_pairs.size(), 6u);
  EXPECT_EQ(seeds.size(), 40u);
}

TEST(DemonstrationSpecs, ATestShareMovesEachTasksLastOnesIntoTheTestRange) {
  CollectOptions o;
  o.lift = o.roll = 30;
  o.stack = 60;
  o.test_share = 1.0 / 3;
  const std::vector<EpisodeSpec> specs = demonstration_specs(o);
  ASSERT_EQ(specs.size(), 120u);
  std::map<Task, int> in_range, at_slots;
  std::map<Task, std::set<CubeColour>> range_colours;
  std::map<Arrangement, int> arrangement_uses;
  std::set<std::pair<CubeColour, CubeColour>> range_pairs;
  for (const EpisodeSpec& s : specs) {
    Arrangement a;
    for (int c = 0; c < kCubes; ++c) a[c] = slot_of(s.layout[c]);
    if (a[0] >= 0 && a[1] >= 0 && a[2] >= 0) {
      at_slots[s.goal.task] += 1;
      EXPECT_EQ(in_range[s.goal.task], 0) << s.id << ": the test-range ones come last";
      arrangement_uses[a] += 1;
      continue;
    }
    in_range[s.goal.task] += 1;
    range_colours[s.goal.task].insert(s.goal.cube);
    if (s.goal.task == Task::Stack) range_pairs.insert({s.goal.cube, s.goal.base});
    for (int c = 0; c < kCubes; ++c) {
      const CubePlacement& p = s.layout[c];
      EXPECT_EQ(slot_of(p), -1) << s.id;
      EXPECT_TRUE(p.x >= kTestRange.x_min && p.x <= kTestRange.x_max) << s.id;
      EXPECT_TRUE(p.y >= kTestRange.y_min && p.y <= kTestRange.y_max) << s.id;
      EXPECT_LE(std::abs(p.yaw), kTestRange.yaw_max) << s.id;
    }
  }
  EXPECT_EQ(in_range[Task::Lift], 10);
  EXPECT_EQ(in_range[Task::Roll], 10);
  EXPECT_EQ(in_range[Task::Stack], 20);
  EXPECT_EQ(at_slots[Task::Lift] + at_slots[Task::Roll] + at_slots[Task::Stack], 80);
  // The 80 at the training positions go through the dataset's 40 arrangements twice.
  EXPECT_EQ(arrangement_uses.size(), 40u);
  for (const auto& [arrangement, uses] : arrangement_uses) EXPECT_EQ(uses, 2);
  for (Task t : {Task::Lift, Task::Roll, Task::Stack}) EXPECT_EQ(range_colours[t].size(), 3u);
  EXPECT_EQ(range_pairs.size(), 6u);

  // The share moves places only: every episode keeps the variation seed and goal it has without.
  o.test_share = 0;
  const std::vector<EpisodeSpec> none = demonstration_specs(o);
  ASSERT_EQ(none.size(), specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    EXPECT_EQ(none[i].seed, specs[i].seed) << specs[i].id;
    EXPECT_EQ(none[i].instruction, specs[i].instruction) << specs[i].id;
  }
  EXPECT_EQ(episode_spec_json(none[0]), episode_spec_json(specs[0])) << "the first Lift at a slot";
  o.test_share = 1.5;
  EXPECT_THROW(demonstration_specs(o), std::invalid_argument);
}

class Collect : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    options_.lift = options_.roll = options_.stack = 1;
    options_.seed = 3;
    // CTest runs each test as a process of its own, in parallel: each needs its own folder.
    dir_ = testing::TempDir() + "/slv_collect_test_" + std::to_string(getpid());
    fs::remove_all(dir_);
    report_ = collect_demonstrations(default_scene_path(), dir_, options_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static inline CollectOptions options_;
  static inline std::string dir_;
  static inline CollectReport report_;
};

TEST_F(Collect, RecordsEveryStepOfEachDemonstration) {
  const DemonstrationSet set = read_demonstrations(dir_);
  EXPECT_EQ(set.content_sha256, report_.content_sha256);
  EXPECT_EQ(set.image_size, 64);
  EXPECT_EQ(set.joint_names.size(), size_t(kJoints));
  EXPECT_EQ(set.joint_upper.back(), kGripperOpen);
  ASSERT_EQ(set.sequences.size(), 3u);
  ASSERT_EQ(report_.tasks.size(), 3u);
  int frames = 0;
  for (size_t i = 0; i < 3; ++i) {
    const Demonstration& d = set.sequences[i];
    const EpisodeSpec spec = parse_episode_spec(d.episode, d.file);
    EXPECT_EQ(spec.goal.task, report_.tasks[i].task);
    EXPECT_EQ(spec.instruction, d.instruction);
    EXPECT_EQ(spec.step_limit, d.steps) << "the whole plan and the rest, no early stop";
    EXPECT_GE(d.steps, 40) << d.file;
    EXPECT_EQ(d.images.shape[0], d.steps + 1);
    frames += int(d.images.shape[0]);
    // The arm starts at home and moves; the gripper closes on the cube at some point.
    for (int j = 0; j < kArmJoints; ++j) EXPECT_NEAR(d.joints.data[j], kHomeArm[j], 0.02);
    float min_gripper = float(kGripperOpen);
    for (Index t = 0; t <= d.steps; ++t)
      min_gripper = std::min(min_gripper, d.joints.data[t * kJoints + kArmJoints]);
    if (spec.goal.task != Task::Roll) {
      EXPECT_LT(min_gripper, 0.025f) << d.file;
    }
    const Index frame = 64 * 64 * 3;
    const auto first = d.images.data.head(frame), last = d.images.data.tail(frame);
    EXPECT_GT((first - last).abs().mean(), 1.0f) << "the scene changed";
  }
  EXPECT_EQ(frames, report_.frames);
}

TEST_F(Collect, RecordedEpisodesAreTheDatasetsWithTheSequencesIds) {
  const std::vector<EpisodeSpec> episodes = recorded_episodes(dir_, 123);
  const DemonstrationSet set = read_demonstrations(dir_);
  ASSERT_EQ(episodes.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(episodes[i].id, "seq_00" + std::to_string(i));
    EXPECT_EQ(episodes[i].step_limit, 123);
    const EpisodeSpec recorded = parse_episode_spec(set.sequences[i].episode, "");
    EXPECT_EQ(episodes[i].instruction, recorded.instruction);
    EXPECT_EQ(episode_spec_json(episodes[i])["layout"], episode_spec_json(recorded)["layout"]);
    EXPECT_EQ(episodes[i].goal.task, recorded.goal.task);
  }
  EXPECT_THROW(recorded_episodes(dir_ + "/nowhere", 10), std::runtime_error);
}

TEST_F(Collect, TheSameSeedRecordsTheSameDataset) {
  const std::string again = dir_ + "_again";
  const CollectReport r = collect_demonstrations(default_scene_path(), again, options_);
  fs::remove_all(again);
  EXPECT_EQ(r.content_sha256, report_.content_sha256);
}

TEST_F(Collect, TargetNoiseMovesTheArmOffThePlanAndIsNamedInTheSource) {
  CollectOptions noisy = options_;
  noisy.target_noise = 0.01;
  const std::string dir = dir_ + "_noisy";
  const CollectReport r = collect_demonstrations(default_scene_path(), dir, noisy);
  const DemonstrationSet with = read_demonstrations(dir), without = read_demonstrations(dir_);
  fs::remove_all(dir);
  EXPECT_NE(r.content_sha256, report_.content_sha256);
  EXPECT_EQ(with.source.value("target_noise_rad", 0.0), 0.01);
  EXPECT_FALSE(without.source.contains("target_noise_rad"));
  ASSERT_EQ(with.sequences.size(), without.sequences.size());
  ASSERT_EQ(r.tasks.size(), with.sequences.size()) << "one sequence per task";
  int compared = 0;
  for (size_t i = 0; i < with.sequences.size(); ++i) {
    const Demonstration &a = with.sequences[i], &b = without.sequences[i];
    EXPECT_EQ(a.instruction, b.instruction);
    // A retried attempt has a seed, so a plan, of its own: only first attempts follow one path.
    if (r.tasks[i].retries > 0 || report_.tasks[i].retries > 0) continue;
    ++compared;
    // The first frame is the home pose in both; ten steps on the arm is off the noiseless path
    // by about the noise, not by a different plan.
    for (int j = 0; j < kArmJoints; ++j) EXPECT_EQ(a.joints.data[j], b.joints.data[j]);
    float largest = 0;
    for (int j = 0; j < kArmJoints; ++j)
      largest = std::max(
          largest, std::abs(a.joints.data[10 * kJoints + j] - b.joints.data[10 * kJoints + j]));
    EXPECT_GT(largest, 0.002f) << a.file;
    EXPECT_LT(largest, 0.1f) << a.file;
  }
  EXPECT_GE(compared, 1);
  noisy.target_noise = -1;
  EXPECT_THROW(demonstration_specs(noisy), std::invalid_argument);
}

}  // namespace
}  // namespace slv::sim
