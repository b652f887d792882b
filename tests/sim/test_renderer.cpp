// The headless renderer on a tiny scene: a grey floor, a red box above a blue box, both in front of
// a fixed camera. Where each box lands in the image is computed by projecting its centre through
// the camera, so the colour checks also prove the vertical flip and the row layout.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "renderer.h"

namespace slv::sim {
namespace {

// Materials without specular highlights, so a face's colour stays its own under the lights.
const char kSceneXml[] = R"(
<mujoco model="renderer_test">
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <material name="grey" rgba="0.5 0.5 0.5 1" specular="0"/>
    <material name="red" rgba="1 0 0 1" specular="0"/>
    <material name="blue" rgba="0 0 1 1" specular="0"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="grey"/>
    <camera name="front" pos="0 -2 0.5" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <body name="red_box" pos="0 0 0.9">
      <geom type="box" size="0.15 0.15 0.15" material="red"/>
    </body>
    <body name="blue_box" pos="0 0 0.2">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.15 0.15 0.15" material="blue"/>
    </body>
  </worldbody>
</mujoco>
)";

mjModel* load_scene(const std::string& xml = kSceneXml) {
  auto vfs = std::make_unique<mjVFS>();  // about 2 MB: too big for the stack
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(xml.size());
  if (mj_makeEmptyFileVFS(vfs.get(), "scene.xml", size) != 0) return nullptr;
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "scene.xml")], xml.data(), size);
  char error[1000] = "";
  mjModel* model = mj_loadXML("scene.xml", vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (model == nullptr) ADD_FAILURE() << "MJCF: " << error;
  return model;
}

struct Pixel {
  int row, col;
};

// Pinhole projection of a world point through a MuJoCo camera (looking along its -z, y up, fovy
// the vertical field of view) into an image of width x height, rows top first.
Pixel project(const mjModel* m, const mjData* d, int camera, const mjtNum* point, int width,
              int height) {
  const mjtNum* pos = d->cam_xpos + 3 * camera;
  const mjtNum* rot = d->cam_xmat + 9 * camera;  // columns are the camera's axes
  mjtNum local[3] = {0, 0, 0};
  for (int axis = 0; axis < 3; ++axis) {
    for (int i = 0; i < 3; ++i) local[axis] += rot[3 * i + axis] * (point[i] - pos[i]);
  }
  const double focal = 0.5 * height / std::tan(0.5 * m->cam_fovy[camera] * M_PI / 180.0);
  const double depth = -local[2];
  return {static_cast<int>(std::floor(0.5 * height - focal * local[1] / depth)),
          static_cast<int>(std::floor(0.5 * width + focal * local[0] / depth))};
}

const uint8_t* at(const Image& image, Pixel p) {
  return image.rgb.data() + 3 * (static_cast<size_t>(p.row) * image.width + p.col);
}

bool dominated_by(const Image& image, Pixel p, int channel) {
  const uint8_t* rgb = at(image, p);
  for (int c = 0; c < 3; ++c) {
    if (c != channel && rgb[channel] <= 2 * rgb[c] + 20) return false;
  }
  return true;
}

double mean_of_row(const Image& image, int row) {
  double sum = 0;
  for (int i = 0; i < 3 * image.width; ++i) sum += image.rgb[3 * row * image.width + i];
  return sum / (3 * image.width);
}

// One Renderer for the whole suite: creating one costs far more than a frame.
class RendererTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = load_scene();
    ASSERT_NE(model_, nullptr);
    data_ = mj_makeData(model_);
    renderer_ = new Renderer(model_);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  void SetUp() override {
    ASSERT_NE(renderer_, nullptr);
    mj_resetData(model_, data_);
    mj_forward(model_, data_);
  }

  Pixel centre_of(const char* body, int width, int height) const {
    const int camera = mj_name2id(model_, mjOBJ_CAMERA, "front");
    const int id = mj_name2id(model_, mjOBJ_BODY, body);
    return project(model_, data_, camera, data_->xpos + 3 * id, width, height);
  }

  static mjModel* model_;
  static mjData* data_;
  static Renderer* renderer_;
};

mjModel* RendererTest::model_ = nullptr;
mjData* RendererTest::data_ = nullptr;
Renderer* RendererTest::renderer_ = nullptr;

TEST_F(RendererTest, ImagesHaveTheAskedSize) {
  for (auto [width, height] : {std::pair{64, 64}, {320, 240}, {640, 480}, {33, 17}}) {
    const Image image = renderer_->render(data_, "front", width, height);
    EXPECT_EQ(image.width, width);
    EXPECT_EQ(image.height, height);
    EXPECT_EQ(image.rgb.size(), 3u * width * height);
  }
  EXPECT_EQ(renderer_->max_width(), 640);
  EXPECT_EQ(renderer_->max_height(), 480);
}

// Odd sizes catch row-stride (pack alignment) mistakes; the red box is above the blue one in the
// scene, so both colours in the right place also mean the rows are flipped the right way.
TEST_F(RendererTest, BoxesAppearWhereTheyProject) {
  for (auto [width, height] : {std::pair{64, 64}, {320, 240}, {33, 17}}) {
    SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height));
    const Image image = renderer_->render(data_, "front", width, height);
    const Pixel red = centre_of("red_box", width, height);
    const Pixel blue = centre_of("blue_box", width, height);
    ASSERT_LT(red.row, blue.row);  // the scene is as this test means it
    EXPECT_TRUE(dominated_by(image, red, 0));
    EXPECT_TRUE(dominated_by(image, blue, 2));
  }
}

// Above the horizon there is only the black background, below it the lit floor.
TEST_F(RendererTest, TopRowIsTheTopOfTheScene) {
  const Image image = renderer_->render(data_, "front", 64, 64);
  EXPECT_LT(mean_of_row(image, 0) + 20, mean_of_row(image, 63));
}

TEST_F(RendererTest, SameStateGivesTheSameImage) {
  const Image first = renderer_->render(data_, "front", 64, 64);
  const Image second = renderer_->render(data_, "front", 64, 64);
  EXPECT_EQ(first.rgb, second.rgb);
}

TEST_F(RendererTest, MovingABodyChangesTheImage) {
  const Image before = renderer_->render(data_, "front", 64, 64);
  const Pixel old_blue = centre_of("blue_box", 64, 64);
  data_->qpos[0] = 0.5;  // slide the blue box to the right
  mj_forward(model_, data_);
  const Image after = renderer_->render(data_, "front", 64, 64);
  EXPECT_NE(before.rgb, after.rgb);
  EXPECT_FALSE(dominated_by(after, old_blue, 2));
  EXPECT_TRUE(dominated_by(after, centre_of("blue_box", 64, 64), 2));
}

TEST_F(RendererTest, RejectsUnknownCameraAndBadSizes) {
  EXPECT_THROW(renderer_->render(data_, "no_such_camera", 64, 64), std::invalid_argument);
  EXPECT_THROW(renderer_->render(data_, "front", 641, 480), std::invalid_argument);
  EXPECT_THROW(renderer_->render(data_, "front", 640, 481), std::invalid_argument);
  EXPECT_THROW(renderer_->render(data_, "front", 0, 64), std::invalid_argument);
  try {
    renderer_->render(data_, "no_such_camera", 64, 64);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"front\""), std::string::npos) << e.what();
  }
}

TEST_F(RendererTest, OtherThreadsAreRefused) {
  bool refused = false;
  std::string message;
  std::thread other([&] {
    try {
      renderer_->render(data_, "front", 64, 64);
    } catch (const std::logic_error& e) {
      refused = true;
      message = e.what();
    }
  });
  other.join();
  EXPECT_TRUE(refused);
  EXPECT_NE(message.find("thread"), std::string::npos) << message;
  // The owner still renders afterwards.
  EXPECT_EQ(renderer_->render(data_, "front", 64, 64).width, 64);
}

// A thread can own its own Renderer while another thread's Renderer lives on.
TEST_F(RendererTest, EachThreadCanOwnARenderer) {
  const Image reference = renderer_->render(data_, "front", 64, 64);
  Image from_worker;
  std::string error;
  std::thread worker([&] {
    try {
      Renderer own(model_);
      from_worker = own.render(data_, "front", 64, 64);
    } catch (const std::exception& e) {
      error = e.what();  // an exception escaping a thread would abort the whole test binary
    }
  });
  worker.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(from_worker.rgb, reference.rgb);
  EXPECT_EQ(renderer_->render(data_, "front", 64, 64).rgb, reference.rgb);
}

// EGL gives both the same display; each must keep its own context current when it draws, and
// destroying one must leave the other working.
TEST_F(RendererTest, TwoRenderersOnOneThread) {
  const Image reference = renderer_->render(data_, "front", 64, 64);
  {
    Renderer second(model_);
    EXPECT_EQ(second.render(data_, "front", 64, 64).rgb, reference.rgb);
    EXPECT_EQ(renderer_->render(data_, "front", 64, 64).rgb, reference.rgb);
    EXPECT_EQ(second.render(data_, "front", 64, 64).rgb, reference.rgb);
  }
  EXPECT_EQ(renderer_->render(data_, "front", 64, 64).rgb, reference.rgb);
}

TEST_F(RendererTest, PngRoundTrip) {
  const Image image = renderer_->render(data_, "front", 320, 240);
  const std::string path = testing::TempDir() + "slv_renderer_test.png";
  write_png(image, path);
  const Image read = read_image(path);
  std::remove(path.c_str());
  ASSERT_EQ(read.width, 320);
  ASSERT_EQ(read.height, 240);
  EXPECT_EQ(read.rgb, image.rgb);
}

// An offscreen buffer wider than any OpenGL implementation allows makes mjr_makeContext fail
// (without allocating much); that must be an exception naming the step, not MuJoCo's exit().
TEST(RendererSetUp, MujocoFailureIsAnException) {
  std::string xml = kSceneXml;
  const std::string size = R"(offwidth="640")";
  xml.replace(xml.find(size), size.size(), R"(offwidth="100000")");
  mjModel* model = load_scene(xml);
  ASSERT_NE(model, nullptr);
  try {
    Renderer renderer(model);
    ADD_FAILURE() << "no exception";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("mjr_makeContext"), std::string::npos) << e.what();
  }
  mj_deleteModel(model);
}

}  // namespace
}  // namespace slv::sim
