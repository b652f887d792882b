#include "autodiff/tensor.h"

#include <stdexcept>

namespace slv {

Index numel(const Shape& shape) {
  Index n = 1;
  for (Index d : shape) {
    if (d < 0) throw std::invalid_argument("negative dimension in shape " + to_string(shape));
    n *= d;
  }
  return n;
}

std::string to_string(const Shape& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

Tensor::Tensor(Shape s) : shape(std::move(s)), data(Eigen::ArrayXf::Zero(slv::numel(shape))) {}

Tensor::Tensor(Shape s, Eigen::ArrayXf d) : shape(std::move(s)), data(std::move(d)) {
  if (data.size() != slv::numel(shape)) {
    throw std::invalid_argument("tensor data has " + std::to_string(data.size()) +
                                " values, shape " + to_string(shape) + " needs " +
                                std::to_string(slv::numel(shape)));
  }
}

Tensor Tensor::full(Shape shape, float value) {
  const Index n = slv::numel(shape);
  return Tensor(std::move(shape), Eigen::ArrayXf::Constant(n, value));
}

Tensor Tensor::of(Shape shape, std::initializer_list<float> values) {
  Eigen::ArrayXf d(static_cast<Index>(values.size()));
  Index i = 0;
  for (float v : values) d[i++] = v;
  return Tensor(std::move(shape), std::move(d));
}

int normalize_axis(int axis, int rank) {
  int a = axis < 0 ? axis + rank : axis;
  if (a < 0 || a >= rank) {
    throw std::invalid_argument("axis " + std::to_string(axis) + " out of range for rank " +
                                std::to_string(rank));
  }
  return a;
}

Index Tensor::dim(int axis) const {
  return shape[normalize_axis(axis, rank())];
}

MatrixView Tensor::matrix(Index rows, Index cols) {
  if (rows * cols != numel()) throw std::invalid_argument("matrix view does not cover tensor");
  return MatrixView(data.data(), rows, cols);
}

ConstMatrixView Tensor::matrix(Index rows, Index cols) const {
  if (rows * cols != numel()) throw std::invalid_argument("matrix view does not cover tensor");
  return ConstMatrixView(data.data(), rows, cols);
}

}  // namespace slv
