// Where the three cubes stand at the start of an episode. The paper places
// them at a few fixed training positions to collect demonstrations and tests
// at random positions over a wider range (its Fig. 4). Both are fixed here, in
// the world frame of sim_client/assets/panda_scene.xml: the table top is at
// z = 0 and the robot's base at the origin, facing +x.
//
//   training positions   six slots, x in {0.45, 0.57} m, y in {-0.15, 0, 0.15} m,
//                        cubes square to the robot (yaw 0)
//   test range           x in [0.40, 0.62] m, y in [-0.20, 0.20] m, yaw in
//                        [-30, 30] degrees, centres at least 9 cm apart
//
// Case 1 of the evaluation uses training positions in arrangements (slots and
// colours) that no demonstration used; case 2 draws positions from the test range.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace slv::sim {

enum class CubeColour { Red = 0, Green = 1, Blue = 2 };
constexpr int kCubes = 3;
constexpr std::array<CubeColour, kCubes> kAllColours = {CubeColour::Red, CubeColour::Green,
                                                        CubeColour::Blue};
const char* colour_name(CubeColour c);             // "red", "green", "blue"
CubeColour parse_colour(const std::string& name);  // throws std::invalid_argument

struct CubePlacement {
  double x = 0, y = 0;  // centre on the table, m
  double yaw = 0;       // rotation about the vertical, rad
};

// The start of an episode: one placement per colour, indexed by CubeColour.
using Layout = std::array<CubePlacement, kCubes>;

struct Slot {
  double x, y;
};
constexpr std::array<Slot, 6> kTrainingSlots = {
    {{0.45, -0.15}, {0.45, 0.0}, {0.45, 0.15}, {0.57, -0.15}, {0.57, 0.0}, {0.57, 0.15}}};

struct TestRange {
  double x_min = 0.40, x_max = 0.62, y_min = -0.20, y_max = 0.20;
  double yaw_max = 0.5235987755982988;  // 30 degrees
  double min_distance = 0.09;           // between cube centres, so a gripper fits between
};
constexpr TestRange kTestRange{};

// An arrangement at the training positions: the slot index of each colour.
using Arrangement = std::array<int, kCubes>;

// Every arrangement of three colours over the six slots (120), in a fixed order.
std::vector<Arrangement> all_arrangements();
// The split between the dataset and case 1 of the evaluation: demonstrations
// use every third of all_arrangements() (40, each colour on every slot six or
// seven times), case 1 draws from the other 80.
std::vector<Arrangement> demonstration_arrangements();
std::vector<Arrangement> held_out_arrangements();
Layout layout_at_slots(const Arrangement& slots);

// Positions drawn uniformly from the test range until the centres are far
// enough apart (a fixed number of tries; throws if the range cannot hold them).
Layout random_test_layout(std::mt19937_64& rng);

// The layout of an evaluation case: "training", the training positions in a held-out arrangement
// drawn uniformly (case 1); "test", random_test_layout (case 2). Throws std::invalid_argument
// for other names.
Layout random_layout(const std::string& positions, std::mt19937_64& rng);

}  // namespace slv::sim
