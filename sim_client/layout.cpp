#include "layout.h"

#include <cmath>
#include <stdexcept>

namespace slv::sim {

namespace {
constexpr const char* kColourNames[kCubes] = {"red", "green", "blue"};  // by CubeColour
}  // namespace

const char* colour_name(CubeColour c) {
  const int i = static_cast<int>(c);
  if (i < 0 || i >= kCubes) throw std::invalid_argument("unknown cube colour");
  return kColourNames[i];
}

CubeColour parse_colour(const std::string& name) {
  for (int i = 0; i < kCubes; ++i)
    if (name == kColourNames[i]) return static_cast<CubeColour>(i);
  throw std::invalid_argument("unknown cube colour \"" + name + "\" (red, green or blue)");
}

std::vector<Arrangement> all_arrangements() {
  std::vector<Arrangement> out;
  const int slots = static_cast<int>(kTrainingSlots.size());
  for (int r = 0; r < slots; ++r)
    for (int g = 0; g < slots; ++g)
      for (int b = 0; b < slots; ++b)
        if (r != g && g != b && r != b) out.push_back({r, g, b});
  return out;
}

namespace {
// Demonstrations take the arrangements whose index in all_arrangements() is a multiple of 3.
std::vector<Arrangement> split_arrangements(bool demonstrations) {
  const std::vector<Arrangement> all = all_arrangements();
  std::vector<Arrangement> out;
  for (size_t i = 0; i < all.size(); ++i)
    if ((i % 3 == 0) == demonstrations) out.push_back(all[i]);
  return out;
}
}  // namespace

std::vector<Arrangement> demonstration_arrangements() {
  return split_arrangements(true);
}
std::vector<Arrangement> held_out_arrangements() {
  return split_arrangements(false);
}

Layout layout_at_slots(const Arrangement& slots) {
  Layout layout;
  for (int c = 0; c < kCubes; ++c) {
    if (slots[c] < 0 || slots[c] >= static_cast<int>(kTrainingSlots.size()))
      throw std::invalid_argument("training slot out of range");
    layout[c] = {kTrainingSlots[slots[c]].x, kTrainingSlots[slots[c]].y, 0.0};
  }
  return layout;
}

Layout random_test_layout(std::mt19937_64& rng) {
  const TestRange& r = kTestRange;
  std::uniform_real_distribution<double> x(r.x_min, r.x_max), y(r.y_min, r.y_max),
      yaw(-r.yaw_max, r.yaw_max);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    Layout layout;
    for (CubePlacement& p : layout) p = {x(rng), y(rng), yaw(rng)};
    bool apart = true;
    for (int a = 0; a < kCubes; ++a)
      for (int b = a + 1; b < kCubes; ++b)
        apart = apart &&
                std::hypot(layout[a].x - layout[b].x, layout[a].y - layout[b].y) >= r.min_distance;
    if (apart) return layout;
  }
  throw std::runtime_error("the test range cannot hold three cubes this far apart");
}

Layout random_layout(const std::string& positions, std::mt19937_64& rng) {
  if (positions == "test") return random_test_layout(rng);
  if (positions != "training")
    throw std::invalid_argument("unknown positions \"" + positions + "\" (training or test)");
  const std::vector<Arrangement> unseen = held_out_arrangements();
  return layout_at_slots(unseen[std::uniform_int_distribution<size_t>(0, unseen.size() - 1)(rng)]);
}

}  // namespace slv::sim
