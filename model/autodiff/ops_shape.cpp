// Shape ops: reshape, concat, slice. Data are copied; the ops are cheap next
// to the GEMMs around them and copies keep every value immutable.
#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

// A tensor seen as [outer, axis, inner] around `axis`.
struct AxisSplit {
  Index outer = 1, axis = 1, inner = 1;
};

AxisSplit split_at(const Shape& shape, int axis) {
  AxisSplit s;
  for (int i = 0; i < axis; ++i) s.outer *= shape[i];
  s.axis = shape[axis];
  for (size_t i = axis + 1; i < shape.size(); ++i) s.inner *= shape[i];
  return s;
}

}  // namespace

Var reshape(const Var& x, Shape shape) {
  Index known = 1;
  int inferred = -1;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] == -1) {
      if (inferred >= 0) detail::shape_error("reshape", "more than one -1 in " + to_string(shape));
      inferred = static_cast<int>(i);
    } else if (shape[i] < 0) {
      detail::shape_error("reshape", "negative dimension in " + to_string(shape));
    } else {
      known *= shape[i];
    }
  }
  if (inferred >= 0) {
    if (known == 0 || x.value().numel() % known != 0) {
      detail::shape_error(
          "reshape", "cannot infer -1 of " + to_string(shape) + " from " + to_string(x.shape()));
    }
    shape[inferred] = x.value().numel() / known;
  }
  if (numel(shape) != x.value().numel()) {
    detail::shape_error("reshape", to_string(x.shape()) + " has " +
                                       std::to_string(x.value().numel()) + " values, " +
                                       to_string(shape) + " needs " + std::to_string(numel(shape)));
  }
  const bool rec = should_record({&x});
  Var out = make_output(Tensor(std::move(shape), x.value().data), rec);
  if (rec) {
    record_backward([x, out] {
      if (out.has_grad()) x.accumulate_grad(out.grad().data);
    });
  }
  return out;
}

Var concat(const std::vector<Var>& parts, int axis) {
  if (parts.empty()) detail::shape_error("concat", "no inputs");
  const Shape& first = parts[0].shape();
  const int ax = normalize_axis(axis, static_cast<int>(first.size()));
  Shape out_shape = first;
  out_shape[ax] = 0;
  bool rec = false;
  for (const Var& p : parts) {
    Shape s = p.shape();
    if (s.size() != first.size()) detail::shape_error("concat", "ranks differ");
    out_shape[ax] += s[ax];
    s[ax] = first[ax];
    if (s != first) {
      detail::shape_error("concat", "shapes " + to_string(first) + " and " + to_string(p.shape()) +
                                        " differ outside axis " + std::to_string(ax));
    }
    rec = rec || should_record({&p});
  }
  const AxisSplit total = split_at(out_shape, ax);
  Tensor y(out_shape);
  Index offset = 0;  // position along the axis, in units of `inner`
  for (const Var& p : parts) {
    const AxisSplit s = split_at(p.shape(), ax);
    const Index block = s.axis * s.inner;
    for (Index o = 0; o < s.outer; ++o) {
      y.data.segment(o * total.axis * total.inner + offset * total.inner, block) =
          p.value().data.segment(o * block, block);
    }
    offset += s.axis;
  }
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([parts, out, ax, total] {
      if (!out.has_grad()) return;
      const Eigen::ArrayXf& g = out.grad().data;
      Index offset = 0;
      for (const Var& p : parts) {
        const AxisSplit s = split_at(p.shape(), ax);
        const Index block = s.axis * s.inner;
        if (p.requires_grad()) {
          Eigen::ArrayXf& gp = p.grad().data;
          for (Index o = 0; o < s.outer; ++o) {
            gp.segment(o * block, block) +=
                g.segment(o * total.axis * total.inner + offset * total.inner, block);
          }
        }
        offset += s.axis;
      }
    });
  }
  return out;
}

Var slice(const Var& x, int axis, Index start, Index length) {
  const int ax = normalize_axis(axis, x.value().rank());
  const AxisSplit s = split_at(x.shape(), ax);
  if (start < 0 || length < 0 || start + length > s.axis) {
    detail::shape_error("slice", "range [" + std::to_string(start) + ", " +
                                     std::to_string(start + length) + ") outside axis " +
                                     std::to_string(ax) + " of " + to_string(x.shape()));
  }
  Shape out_shape = x.shape();
  out_shape[ax] = length;
  Tensor y(out_shape);
  const Index block = length * s.inner;
  for (Index o = 0; o < s.outer; ++o) {
    y.data.segment(o * block, block) =
        x.value().data.segment((o * s.axis + start) * s.inner, block);
  }
  const bool rec = should_record({&x});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, out, s, start, block] {
      if (!out.has_grad()) return;
      Eigen::ArrayXf& gx = x.grad().data;
      const Eigen::ArrayXf& g = out.grad().data;
      for (Index o = 0; o < s.outer; ++o) {
        gx.segment((o * s.axis + start) * s.inner, block) += g.segment(o * block, block);
      }
    });
  }
  return out;
}

}  // namespace slv::ops
