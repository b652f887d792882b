// Dense float32 tensors: a shape and a contiguous row-major Eigen array.
//
// The first dimension is the batch wherever an op has one. Data are stored
// flat in an Eigen::ArrayXf and viewed as row-major matrices for GEMMs, so the
// memory layout matches PyTorch and safetensors (C order).
#pragma once

#include <Eigen/Core>
#include <initializer_list>
#include <string>
#include <vector>

namespace slv {

using Index = Eigen::Index;
using Shape = std::vector<Index>;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixView = Eigen::Map<RowMatrix>;
using ConstMatrixView = Eigen::Map<const RowMatrix>;

Index numel(const Shape& shape);
std::string to_string(const Shape& shape);

struct Tensor {
  Shape shape;
  Eigen::ArrayXf data;

  Tensor() = default;
  // A zero-filled tensor of the given shape.
  explicit Tensor(Shape shape);
  // Takes ownership of `data`; throws if its size does not match the shape.
  Tensor(Shape shape, Eigen::ArrayXf data);

  static Tensor zeros(Shape shape) { return Tensor(std::move(shape)); }
  static Tensor full(Shape shape, float value);
  static Tensor of(Shape shape, std::initializer_list<float> values);

  Index numel() const { return data.size(); }
  int rank() const { return static_cast<int>(shape.size()); }
  // Size of dimension `axis`; negative axes count from the end.
  Index dim(int axis) const;

  float* ptr() { return data.data(); }
  const float* ptr() const { return data.data(); }

  // Row-major matrix views of the flat data; rows * cols must equal numel().
  MatrixView matrix(Index rows, Index cols);
  ConstMatrixView matrix(Index rows, Index cols) const;
};

// Resolves a possibly negative axis against a rank; throws when out of range.
int normalize_axis(int axis, int rank);

}  // namespace slv
