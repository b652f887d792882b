// Reverse-mode automatic differentiation on a tape.
//
// A Var is a handle to a Node: a value and, once something flows back into it,
// a gradient of the same shape. Ops (ops.h) compute their value at once. When
// a Tape is recording on this thread and at least one input requires a
// gradient, the op also pushes its backward kernel onto the tape; otherwise
// nothing is recorded and nothing is kept alive (the inference path).
//
//   Tape tape;
//   Var loss;
//   { Recording on(tape); loss = ops::mse(model(x), y); }
//   tape.backward(loss);   // gradients land in the parameters' grad()
//
// A frozen Parameter does not require a gradient, so the ops skip computing
// its weight gradient entirely; activation gradients still flow through it.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "autodiff/tensor.h"

namespace slv {

struct Node {
  Tensor value;
  Tensor grad;  // allocated when the first gradient arrives
  bool requires_grad = false;
  bool grad_allocated = false;

  bool has_grad() const { return grad_allocated; }
  // The gradient buffer, zero-filled on first use.
  Tensor& grad_buffer();
};

class Var {
 public:
  Var() = default;
  // A leaf holding `value`; `requires_grad` makes it a differentiable input.
  explicit Var(Tensor value, bool requires_grad = false);

  bool defined() const { return node_ != nullptr; }
  const Tensor& value() const { return node_->value; }
  // Mutable access for leaves (parameters, inputs); never change a value that
  // a recorded op still needs for its backward pass.
  Tensor& mutable_value() { return node_->value; }
  const Shape& shape() const { return node_->value.shape; }
  bool requires_grad() const { return node_ && node_->requires_grad; }
  bool has_grad() const { return node_ && node_->has_grad(); }
  // The accumulated gradient (zero-filled on first access).
  Tensor& grad() const { return node_->grad_buffer(); }
  // Adds `g`, an Eigen array expression of the value's size, to the gradient. The first
  // gradient to arrive is written into a new buffer instead of added to a zero-filled one (the
  // same values: 0 + g is g), which spares a pass over memory as large as the value.
  template <typename Expr>
  void accumulate_grad(const Expr& g) const {
    Node& n = *node_;
    if (n.grad_allocated && n.grad.shape == n.value.shape) {
      n.grad.data += g;
    } else {
      n.grad = Tensor(n.value.shape, Eigen::ArrayXf(g));
      n.grad_allocated = true;
    }
  }
  void zero_grad() const {
    node_->grad = Tensor();
    node_->grad_allocated = false;
  }
  void set_requires_grad(bool on) { node_->requires_grad = on; }

 private:
  std::shared_ptr<Node> node_;
};

class Tape {
 public:
  using Backward = std::function<void()>;

  void record(Backward backward) { steps_.push_back(std::move(backward)); }
  // Seeds d(loss)/d(loss) = 1 (loss must hold one value) and runs the
  // recorded backward kernels newest first. The tape is cleared afterwards.
  void backward(const Var& loss);
  // As above with an explicit seed gradient of the output's shape.
  void backward(const Var& output, const Tensor& seed);
  void clear() { steps_.clear(); }
  size_t size() const { return steps_.size(); }

 private:
  std::vector<Backward> steps_;
};

// While alive, ops on this thread record onto `tape`. Nests; restores the
// previously active tape when it ends.
class Recording {
 public:
  explicit Recording(Tape& tape);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

 private:
  Tape* previous_;
};

// The tape recording on this thread, or nullptr.
Tape* active_tape();

// A named trainable tensor. Frozen parameters take part in the forward pass as
// constants: no op computes their gradient.
class Parameter {
 public:
  Parameter() = default;
  Parameter(std::string name, Tensor value)
      : name_(std::move(name)), var_(std::move(value), true) {}

  const std::string& name() const { return name_; }
  const Var& var() const { return var_; }
  Var& var() { return var_; }
  Tensor& value() { return var_.mutable_value(); }
  const Tensor& value() const { return var_.value(); }
  bool frozen() const { return !var_.requires_grad(); }
  void set_frozen(bool frozen) { var_.set_requires_grad(!frozen); }

 private:
  std::string name_;
  Var var_;
};

// Threads used by GEMMs (Eigen) and by the ops' own parallel loops (OpenMP); num_threads() is 1
// inside a parallel region, where Eigen's GEMMs also run on the calling thread.
void set_num_threads(int threads);
int num_threads();

// Asks glibc's malloc to keep every freed buffer for reuse instead of handing
// it back to the kernel. Every training or ER step allocates and frees
// activations of several MB (a training batch of whole demonstrations: GB);
// with malloc's defaults each one is a fresh mapping that costs a page fault
// per 4 KiB page on first touch, which halved the convolution throughput
// (docs/benchmarks.md) and took two thirds of a full-size training epoch.
// A process keeps its peak footprint. Programs (not the library) call this
// once at start-up.
void retain_freed_memory();

// Puts every thread's allocations in the one arena that retain_freed_memory keeps. A thread's
// own arena lives in mapped heaps of at most 64 MB, which glibc unmaps as soon as one is empty,
// whatever the trim threshold: the joint training's second thread, which allocates a whole
// sequence's activations, spent 14 % of its time in the kernel faulting pages back in. Not for
// the server: its many threads allocating at once then wait on the arena's lock (bench_server,
// 32 clients: 2032 and 1820 steps/s with it, 2130 and 2078 without).
void share_one_malloc_arena();

}  // namespace slv
