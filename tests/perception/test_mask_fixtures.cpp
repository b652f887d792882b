// The mask predictor on rendered scenes committed as fixtures (tests/perception/fixtures/, written
// by tests/sim/make_mask_fixtures.cpp): every colour on every training slot, layouts from the test
// range, a cube partly covered by the gripper, held in the air, pushed over, rolled, carried above
// another and stacked. For every fixture and each of the 12 task meanings, phrased by training and
// held-out paraphrases, the region fed to (i-b) is the named cube and, for Stack, the one fed to
// (i-c) the base, wherever that cube shows 6 pixels or more in the ground truth.
#include <gtest/gtest.h>

#include <filesystem>

#include "perception/mask_predictor.h"
#include "text/paraphrase.h"

namespace slv {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  std::string name;
  Image image;
  std::vector<uint8_t> labels;  // 0 none, 1 + colour index (red, green, blue)
};

std::vector<Fixture> load_fixtures() {
  std::vector<Fixture> out;
  for (const auto& entry : fs::directory_iterator(SLV_MASK_FIXTURES_DIR)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() != ".png" ||
        (stem.size() > 7 && stem.substr(stem.size() - 7) == "_labels"))
      continue;
    Fixture f{stem, read_image(entry.path().string()), {}};
    const Image labels =
        read_image(std::string(SLV_MASK_FIXTURES_DIR) + "/" + stem + "_labels.png");
    for (size_t i = 0; i < labels.rgb.size(); i += 3)
      f.labels.push_back(uint8_t(labels.rgb[i] / 80));
    out.push_back(std::move(f));
  }
  std::sort(out.begin(), out.end(),
            [](const Fixture& a, const Fixture& b) { return a.name < b.name; });
  return out;
}

int colour_index(const std::string& name) {
  return name == "red" ? 0 : name == "green" ? 1 : 2;
}

int visible(const Fixture& f, int colour) {
  return int(std::count(f.labels.begin(), f.labels.end(), uint8_t(1 + colour)));
}

bool is_cube(const Region& r, const Fixture& f, int colour) {
  int on = 0;
  for (size_t i = 0; i < f.labels.size(); ++i) on += r.mask[i] && f.labels[i] == 1 + colour;
  return 2 * on >= r.pixels;
}

// Every pixel of the region is on the cube or next to it: the anti-aliased rim of a cube, which
// the geom-id view gives to the table, belongs to the cube.
bool at_cube(const Region& r, const Fixture& f, int colour) {
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      if (!r.mask[size_t(y * 64 + x)]) continue;
      bool near = false;
      for (int yy = std::max(0, y - 1); yy <= std::min(63, y + 1); ++yy)
        for (int xx = std::max(0, x - 1); xx <= std::min(63, x + 1); ++xx)
          near = near || f.labels[size_t(yy * 64 + xx)] == 1 + colour;
      if (!near) return false;
    }
  }
  return true;
}

TEST(MaskFixtures, TheNamedCubesFeedTheEncodersInEveryFixture) {
  const std::vector<Fixture> fixtures = load_fixtures();
  ASSERT_EQ(fixtures.size(), 18u);
  int checked = 0;
  for (const Fixture& f : fixtures) {
    ASSERT_EQ(f.labels.size(), 64u * 64u) << f.name;
    for (const InstructionMeaning& m : all_meanings()) {
      std::vector<std::string> sentences;
      for (ParaphraseSplit split : {ParaphraseSplit::Train, ParaphraseSplit::Test}) {
        const std::vector<Paraphrase> all = generate_paraphrases(m, split);
        for (size_t i = 0; i < all.size(); i += all.size() / 5) sentences.push_back(all[i].text);
      }
      for (const std::string& text : sentences) {
        const MaskPrediction p = predict_masks(f.image, text);
        const auto expect = [&](int region, const std::string& colour, const char* encoder) {
          if (visible(f, colour_index(colour)) < 6) return;
          ++checked;
          EXPECT_TRUE(region >= 0 &&
                      is_cube(p.regions[size_t(region)].region, f, colour_index(colour)))
              << f.name << ": \"" << text << "\" should feed the " << colour << " cube to "
              << encoder << " (rule " << mask_rule_name(p.rule) << ")";
        };
        expect(p.region_b, m.cube, "(i-b)");
        if (m.task == InstructionTask::Stack) expect(p.region_c, m.base, "(i-c)");
      }
    }
  }
  std::printf("checked %d choices over %zu fixtures\n", checked, fixtures.size());
  EXPECT_GT(checked, 1000);
}

TEST(MaskFixtures, EachVisibleCubeIsOneRegionAndEveryRegionIsAtACube) {
  for (const Fixture& f : load_fixtures()) {
    const std::vector<Region> regions = propose_regions(f.image);
    for (const Region& r : regions) {
      bool some_cube = false;
      for (int c = 0; c < 3; ++c) some_cube = some_cube || at_cube(r, f, c);
      EXPECT_TRUE(some_cube) << f.name << ": a region of " << r.pixels << " pixels at (" << r.x
                             << ", " << r.y << ") is no cube";
    }
    for (int c = 0; c < 3; ++c) {
      if (visible(f, c) < 10) continue;
      const int covering = int(std::count_if(regions.begin(), regions.end(), [&](const Region& r) {
        return is_cube(r, f, c) && r.pixels >= 0.5 * visible(f, c);
      }));
      EXPECT_EQ(covering, 1) << f.name << ": colour " << c << " (" << visible(f, c) << " pixels)";
    }
  }
}

}  // namespace
}  // namespace slv
