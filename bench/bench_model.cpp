// Latency and throughput of the model's uses: the control step, the error
// regression (default size and RWKV-4-169M's shape), RWKV tokens per second
// and joint training frames per second. Weights are random: timing does not
// depend on their values.
#include <benchmark/benchmark.h>

#include <memory>

#include "slv/error_regression.h"
#include "train/trainer.h"

namespace {

using namespace slv;

// Models are built once per configuration and kept: the 169M one takes seconds.
JointModel& model_for(const RwkvConfig& rwkv) {
  static std::map<std::tuple<int, int, int>, std::unique_ptr<JointModel>> models;
  auto key = std::make_tuple(rwkv.n_layer, rwkv.n_embd, rwkv.vocab);
  auto& slot = models[key];
  if (!slot) {
    JointConfig config;
    config.rwkv = rwkv;
    Rng rng(1);
    slot = std::make_unique<JointModel>(config, rng);
    Rng values(2);
    for (Parameter* p : slot->parameters().all("slv.language_block."))
      p->value() = normal(p->value().shape, 0.1f, values);
  }
  return *slot;
}

Var frame(Rng& rng) {
  return Var(uniform({1, 3, 64, 64}, 0.1f, 0.9f, rng));
}

// range(0): 1 = also predict the next image; range(1): threads.
void BM_Step(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(1)));
  JointModel& model = model_for(RwkvConfig{});
  model.parameters().set_frozen("", true);
  Rng rng(3);
  const Var image = frame(rng), mask_b = frame(rng), mask_c = frame(rng);
  const Var joints(uniform({1, 8}, 0.1f, 0.9f, rng)), slv(normal({1, 5}, 0.5f, rng));
  auto lstm = model.satrrnn().initial_state(1);
  for (auto _ : state) {
    StepOutput out = model.step(image, mask_b, mask_c, joints, slv, lstm, state.range(0) != 0);
    benchmark::DoNotOptimize(out.joints.value().ptr());
  }
}

// range(0): 0 = the default model, 1 = an RWKV of RWKV-4-169M's shape; range(1): threads.
void BM_ErrorRegression(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(1)));
  const RwkvConfig rwkv = state.range(0) ? RwkvConfig{12, 768, 50277, 0} : RwkvConfig{};
  JointModel& model = model_for(rwkv);
  Rng rng(4);
  ErInput input{uniform({3, 64, 64}, 0.1f, 0.9f, rng),
                uniform({3, 64, 64}, 0.1f, 0.9f, rng),
                uniform({3, 64, 64}, 0.1f, 0.9f, rng),
                uniform({8}, 0.1f, 0.9f, rng),
                {}};
  for (int i = 0; i < 12; ++i) input.instruction.push_back(1 + (i * 37) % (rwkv.vocab - 1));
  ErOptions options;
  options.max_decoded_tokens = 0;  // decoding is measured by BM_RwkvDecode
  double regress_ms = 0;
  for (auto _ : state) {
    const ErResult r = error_regression(model, input, options);
    regress_ms += r.encode_ms + r.regress_ms;
    benchmark::DoNotOptimize(r.slv.ptr());
  }
  state.counters["ms_per_ER"] = regress_ms / state.iterations();
}

// Sentence mode (the ER's forward) over 12 tokens: tokens per second. range(0): threads.
void BM_RwkvSentence(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  const JointModel& model = model_for(RwkvConfig{});
  const std::vector<std::vector<int>> tokens = {{0, 5, 9, 14, 3, 7, 21, 40, 11, 2, 8, 13}};
  for (auto _ : state) benchmark::DoNotOptimize(model.rwkv().forward(tokens).value().ptr());
  state.SetItemsProcessed(state.iterations() * 12);
}

// Token-by-token decoding with a carried state: tokens per second. range(0): threads.
void BM_RwkvDecode(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  const JointModel& model = model_for(RwkvConfig{});
  RwkvState s = model.rwkv().initial_state(1);
  int token = 0;
  for (auto _ : state) {
    const Tensor logits = model.rwkv().forward({{token}}, {}, &s).value();
    token = static_cast<int>(1 + (token * 31 + 7) % (logits.numel() - 1));
  }
  state.SetItemsProcessed(state.iterations());
}

// One joint training step (full losses, backward, RAdam) on 4 sequences of
// 16 frames: frames per second. range(0): threads.
void BM_TrainStep(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  JointConfig config;
  Rng rng(5);
  JointModel model(config, rng);
  std::vector<TrainingSequence> data;
  for (int s = 0; s < 4; ++s) {
    data.push_back({uniform({16, 3, 64, 64}, 0.1f, 0.9f, rng),
                    uniform({16, 3, 64, 64}, 0.1f, 0.9f, rng),
                    uniform({16, 3, 64, 64}, 0.1f, 0.9f, rng),
                    uniform({16, 8}, 0.1f, 0.9f, rng),
                    {{3, 8, 12, 30, 2, 9}}});
  }
  TrainOptions options;
  options.batch_size = 4;
  Trainer trainer(model, data, options);
  for (auto _ : state) benchmark::DoNotOptimize(trainer.run_epoch().total);
  state.SetItemsProcessed(state.iterations() * 4 * 16);
}

BENCHMARK(BM_Step)
    ->ArgNames({"image", "threads"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ErrorRegression)
    ->ArgNames({"rwkv169m", "threads"})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RwkvSentence)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_RwkvDecode)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_TrainStep)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
