// GEMM, conv2d and conv_transpose2d throughput at the SATrRNN shapes.
//
// Every case reports GFLOP/s counting only the multiply-adds of the
// convolution itself (2 * MACs per pass); forward+backward counts the passes
// that training runs: the weight gradient always, the input gradient except
// for the first layer, whose input is the camera image. A plain Eigen GEMM in
// the same run is the yardstick. Each case runs on 1 thread and on 2.
#include <benchmark/benchmark.h>

#include <random>

#include "autodiff/ops.h"

namespace {

using slv::Index;
using slv::Tensor;
using slv::Var;

constexpr Index kBatch = 32;  // frames per training batch

Tensor random_tensor(slv::Shape shape, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(-0.5f, 0.5f);
  Tensor t(std::move(shape));
  for (Index i = 0; i < t.numel(); ++i) t.data[i] = dist(rng);
  return t;
}

void report(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops_per_iteration / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

// Plain Eigen row-major GEMM C[M,N] = A[M,K] * B[K,N].
void BM_EigenGemm(benchmark::State& state) {
  slv::set_num_threads(static_cast<int>(state.range(3)));
  const Index m = state.range(0), k = state.range(1), n = state.range(2);
  slv::RowMatrix a = slv::RowMatrix::Random(m, k), b = slv::RowMatrix::Random(k, n), c(m, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  report(state, 2.0 * m * n * k);
}

// One convolution layer: Cin -> Cout on H x W input (conv2d), or on the
// H x W input of a transposed convolution.
struct Layer {
  Index cin, cout, height, width;
};
constexpr Index kKernel = 3;

// The SATrRNN image encoder (64x64x3 -> 58x58x6) and its decoder (58 -> 64).
constexpr Layer kEncoder[] = {{3, 18, 64, 64}, {18, 36, 62, 62}, {36, 6, 60, 60}};
constexpr Layer kDecoder[] = {{6, 18, 58, 58}, {18, 36, 60, 60}, {36, 3, 62, 62}};

double conv_macs(const Layer& l, bool transposed) {
  const Index oh = transposed ? l.height : l.height - kKernel + 1;
  const Index ow = transposed ? l.width : l.width - kKernel + 1;
  return static_cast<double>(kBatch) * l.cin * l.cout * kKernel * kKernel * oh * ow;
}

// range(0): layer index, or -1 for the whole stack; range(1): 1 = forward
// and backward, 0 = forward only; range(2): threads.
template <bool kTransposed>
void BM_Conv(benchmark::State& state) {
  slv::set_num_threads(static_cast<int>(state.range(2)));
  const Layer* stack = kTransposed ? kDecoder : kEncoder;
  const int first = state.range(0) < 0 ? 0 : static_cast<int>(state.range(0));
  const int last = state.range(0) < 0 ? 2 : first;
  const bool backward = state.range(1) != 0;
  std::vector<Var> inputs, weights, biases;
  double flops = 0.0;
  for (int i = first; i <= last; ++i) {
    const Layer& l = stack[i];
    // The stack's first input is an image (no gradient); later inputs are activations.
    const bool input_grad = backward && i > 0;
    inputs.emplace_back(random_tensor({kBatch, l.cin, l.height, l.width}, 1 + i), input_grad);
    const slv::Shape wshape = kTransposed ? slv::Shape{l.cin, l.cout, kKernel, kKernel}
                                          : slv::Shape{l.cout, l.cin, kKernel, kKernel};
    weights.emplace_back(random_tensor(wshape, 10 + i), backward);
    biases.emplace_back(random_tensor({l.cout}, 20 + i), backward);
    const double macs = conv_macs(l, kTransposed);
    flops += 2.0 * macs * (backward ? (input_grad ? 3.0 : 2.0) : 1.0);
  }
  for (auto _ : state) {
    slv::Tape tape;
    for (size_t i = 0; i < inputs.size(); ++i) {
      Var y;
      {
        slv::Recording on(tape);
        y = kTransposed ? slv::ops::conv_transpose2d(inputs[i], weights[i], biases[i])
                        : slv::ops::conv2d(inputs[i], weights[i], biases[i]);
      }
      if (backward) {
        tape.backward(y, Tensor::full(y.shape(), 1.0f));
      } else {
        tape.clear();
      }
      benchmark::DoNotOptimize(y.value().ptr());
    }
  }
  report(state, flops);
}

void conv_args(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) {
    for (int backward : {0, 1}) {
      for (int layer : {-1, 0, 1, 2}) b->Args({layer, backward, threads});
    }
  }
  b->ArgNames({"layer", "backward", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

void gemm_args(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) {
    b->Args({512, 512, 512, threads});
    // The per-image GEMMs of the encoder's second layer: forward and weight gradient.
    b->Args({36, 162, 3600, threads});
    b->Args({36, 3600, 162, threads});
  }
  b->ArgNames({"M", "K", "N", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_EigenGemm)->Apply(gemm_args);
BENCHMARK(BM_Conv<false>)->Name("BM_Conv2d")->Apply(conv_args);
BENCHMARK(BM_Conv<true>)->Name("BM_ConvTranspose2d")->Apply(conv_args);

}  // namespace
