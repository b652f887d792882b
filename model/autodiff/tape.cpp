#include "autodiff/tape.h"

#include <malloc.h>
#include <omp.h>

#include <stdexcept>

namespace slv {

namespace {
thread_local Tape* current_tape = nullptr;
}

Tensor& Node::grad_buffer() {
  if (!grad_allocated || grad.shape != value.shape) {
    grad = Tensor(value.shape);
    grad_allocated = true;
  }
  return grad;
}

Var::Var(Tensor value, bool requires_grad) : node_(std::make_shared<Node>()) {
  node_->value = std::move(value);
  node_->requires_grad = requires_grad;
}

void Tape::backward(const Var& loss) {
  if (loss.value().numel() != 1) {
    throw std::invalid_argument("backward() needs a single-value loss, got shape " +
                                to_string(loss.shape()));
  }
  backward(loss, Tensor::full(loss.shape(), 1.0f));
}

void Tape::backward(const Var& output, const Tensor& seed) {
  if (seed.shape != output.shape()) {
    throw std::invalid_argument("seed shape " + to_string(seed.shape) + " differs from output " +
                                to_string(output.shape()));
  }
  if (output.requires_grad()) {
    output.grad().data += seed.data;
    for (auto it = steps_.rbegin(); it != steps_.rend(); ++it) (*it)();
  }
  clear();
}

Recording::Recording(Tape& tape) : previous_(current_tape) {
  current_tape = &tape;
}
Recording::~Recording() {
  current_tape = previous_;
}

Tape* active_tape() {
  return current_tape;
}

void set_num_threads(int threads) {
  if (threads < 1) throw std::invalid_argument("thread count must be at least 1");
  Eigen::setNbThreads(threads);
  omp_set_num_threads(threads);
}

int num_threads() {
  // Inside a parallel region (a batch's parts running at once) each op stays on its thread.
  return omp_in_parallel() ? 1 : Eigen::nbThreads();
}

void retain_freed_memory() {
  // glibc refuses an M_MMAP_THRESHOLD above 32 MB, so the limit is lifted by turning mmap off:
  // every block comes from the heap, which is then never trimmed.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);
}

void share_one_malloc_arena() {
  mallopt(M_ARENA_MAX, 1);
}

}  // namespace slv
