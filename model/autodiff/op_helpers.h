// Shared plumbing for op implementations (not part of the public API).
#pragma once

#include <initializer_list>
#include <stdexcept>
#include <string>

#include "autodiff/tape.h"

namespace slv::detail {

// True when the op must record a backward: a tape is recording and at least
// one of the defined inputs requires a gradient.
inline bool should_record(std::initializer_list<const Var*> inputs) {
  if (active_tape() == nullptr) return false;
  for (const Var* v : inputs) {
    if (v->requires_grad()) return true;
  }
  return false;
}

// The op's output node; it requires a gradient exactly when the op records.
inline Var make_output(Tensor value, bool record) {
  return Var(std::move(value), record);
}

inline void record_backward(Tape::Backward backward) {
  active_tape()->record(std::move(backward));
}

[[noreturn]] inline void shape_error(const std::string& op, const std::string& what) {
  throw std::invalid_argument(op + ": " + what);
}

inline void expect_rank(const std::string& op, const Var& v, int rank, const char* name) {
  if (!v.defined()) shape_error(op, std::string(name) + " is undefined");
  if (v.value().rank() != rank) {
    shape_error(op, std::string(name) + " must have rank " + std::to_string(rank) + ", got " +
                        to_string(v.shape()));
  }
}

inline void expect_shape(const std::string& op, const Var& v, const Shape& shape,
                         const char* name) {
  if (!v.defined()) shape_error(op, std::string(name) + " is undefined");
  if (v.shape() != shape) {
    shape_error(op, std::string(name) + " must have shape " + to_string(shape) + ", got " +
                        to_string(v.shape()));
  }
}

}  // namespace slv::detail
