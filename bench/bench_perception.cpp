// The mask predictor's cost per frame (target: 0.2 ms for a 64x64 frame): on the rendered fixtures
// of the tests, with a one-colour and a two-colour instruction, and on a 640x480 frame, which is
// resized first. One thread: the server runs one prediction per request.
#include <benchmark/benchmark.h>

#include <string>

#include "perception/mask_predictor.h"

namespace {

slv::Image fixture(const std::string& name) {
  return slv::read_image(std::string(SLV_MASK_FIXTURES_DIR) + "/" + name + ".png");
}

void BM_PredictMasks(benchmark::State& state, const std::string& name, const char* instruction,
                     int size) {
  slv::Image image = fixture(name);
  if (size != image.width) image = slv::resize_image(image, size, size * 3 / 4);
  for (auto _ : state) benchmark::DoNotOptimize(slv::predict_masks(image, instruction));
}

BENCHMARK_CAPTURE(BM_PredictMasks, lift_64, "training_0", "Lift the red cube", 64)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PredictMasks, stack_64, "stack_stacked", "Put the red block on the navy one",
                  64)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PredictMasks, stack_640x480, "stack_stacked", "Stack the red cube to the blue",
                  640)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
