// Elementwise ops: broadcasting binary ops, unary activations, reductions.
#include <algorithm>
#include <cmath>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

// How two shapes broadcast: the output shape and, for each output element,
// the flat offsets into a and b. The offsets are only built for the general
// case; equal shapes and "b is a suffix of a" are handled without them.
struct Broadcast {
  enum class Kind { Same, SuffixB, SuffixA, General } kind = Kind::Same;
  Shape out;
  std::vector<Index> offset_a, offset_b;
};

Broadcast plan_broadcast(const Shape& a, const Shape& b, const char* op) {
  Broadcast plan;
  if (a == b) {
    plan.out = a;
    return plan;
  }
  auto is_suffix = [](const Shape& big, const Shape& small) {
    if (small.size() > big.size()) return false;
    return std::equal(small.begin(), small.end(), big.end() - small.size());
  };
  const size_t rank = std::max(a.size(), b.size());
  Shape pa(rank - a.size(), 1), pb(rank - b.size(), 1);
  pa.insert(pa.end(), a.begin(), a.end());
  pb.insert(pb.end(), b.begin(), b.end());
  plan.out.resize(rank);
  for (size_t i = 0; i < rank; ++i) {
    if (pa[i] != pb[i] && pa[i] != 1 && pb[i] != 1) {
      detail::shape_error(op,
                          "shapes " + to_string(a) + " and " + to_string(b) + " do not broadcast");
    }
    plan.out[i] = pa[i] == 1 ? pb[i] : pa[i];
  }
  if (is_suffix(a, b)) {
    plan.kind = Broadcast::Kind::SuffixB;
    return plan;
  }
  if (is_suffix(b, a)) {
    plan.kind = Broadcast::Kind::SuffixA;
    return plan;
  }
  plan.kind = Broadcast::Kind::General;
  // Strides of each input over the output index space (0 where broadcast).
  std::vector<Index> sa(rank), sb(rank);
  Index stride_a = 1, stride_b = 1;
  for (size_t i = rank; i-- > 0;) {
    sa[i] = pa[i] == 1 ? 0 : stride_a;
    sb[i] = pb[i] == 1 ? 0 : stride_b;
    stride_a *= pa[i];
    stride_b *= pb[i];
  }
  const Index n = numel(plan.out);
  plan.offset_a.resize(n);
  plan.offset_b.resize(n);
  std::vector<Index> counter(rank, 0);
  Index oa = 0, ob = 0;
  for (Index i = 0; i < n; ++i) {
    plan.offset_a[i] = oa;
    plan.offset_b[i] = ob;
    for (size_t d = rank; d-- > 0;) {  // odometer increment
      oa += sa[d];
      ob += sb[d];
      if (++counter[d] < plan.out[d]) break;
      oa -= sa[d] * counter[d];
      ob -= sb[d] * counter[d];
      counter[d] = 0;
    }
  }
  return plan;
}

// Expands `x` (one of the operands) to the output shape.
Eigen::ArrayXf expand(const Broadcast& p, const Tensor& x, bool is_a) {
  const Index n = numel(p.out);
  if (p.kind == Broadcast::Kind::Same) return x.data;
  const bool tiled =
      (p.kind == Broadcast::Kind::SuffixB && !is_a) || (p.kind == Broadcast::Kind::SuffixA && is_a);
  if (p.kind != Broadcast::Kind::General) {
    if (!tiled) return x.data;
    return x.data.replicate(n / std::max<Index>(x.numel(), 1), 1);
  }
  const std::vector<Index>& offsets = is_a ? p.offset_a : p.offset_b;
  Eigen::ArrayXf out(n);
  for (Index i = 0; i < n; ++i) out[i] = x.data[offsets[i]];
  return out;
}

// Sums a gradient of the output shape back onto operand `x`'s shape.
void accumulate_reduced(const Broadcast& p, const Eigen::ArrayXf& g, const Var& x, bool is_a) {
  const bool tiled =
      (p.kind == Broadcast::Kind::SuffixB && !is_a) || (p.kind == Broadcast::Kind::SuffixA && is_a);
  if (p.kind == Broadcast::Kind::Same || (p.kind != Broadcast::Kind::General && !tiled)) {
    x.accumulate_grad(g);
    return;
  }
  Tensor& gx = x.grad();
  if (p.kind != Broadcast::Kind::General) {
    const Index inner = gx.numel();
    if (inner == 0) return;
    gx.data += Eigen::Map<const RowMatrix>(g.data(), g.size() / inner, inner)
                   .colwise()
                   .sum()
                   .transpose()
                   .array();
    return;
  }
  const std::vector<Index>& offsets = is_a ? p.offset_a : p.offset_b;
  for (Index i = 0; i < g.size(); ++i) gx.data[offsets[i]] += g[i];
}

enum class BinaryKind { Add, Sub, Mul };

Var binary(const Var& a, const Var& b, BinaryKind kind, const char* name) {
  auto plan = std::make_shared<Broadcast>(plan_broadcast(a.shape(), b.shape(), name));
  Eigen::ArrayXf ea = expand(*plan, a.value(), true);
  Eigen::ArrayXf eb = expand(*plan, b.value(), false);
  Eigen::ArrayXf y = kind == BinaryKind::Add   ? Eigen::ArrayXf(ea + eb)
                     : kind == BinaryKind::Sub ? Eigen::ArrayXf(ea - eb)
                                               : Eigen::ArrayXf(ea * eb);
  const bool rec = should_record({&a, &b});
  Var out = make_output(Tensor(plan->out, std::move(y)), rec);
  if (rec) {
    record_backward([a, b, out, plan, kind] {
      if (!out.has_grad()) return;
      const Eigen::ArrayXf& g = out.grad().data;
      if (a.requires_grad()) {
        if (kind == BinaryKind::Mul) {
          accumulate_reduced(*plan, g * expand(*plan, b.value(), false), a, true);
        } else {
          accumulate_reduced(*plan, g, a, true);
        }
      }
      if (b.requires_grad()) {
        if (kind == BinaryKind::Mul) {
          accumulate_reduced(*plan, g * expand(*plan, a.value(), true), b, false);
        } else if (kind == BinaryKind::Sub) {
          accumulate_reduced(*plan, -g, b, false);
        } else {
          accumulate_reduced(*plan, g, b, false);
        }
      }
    });
  }
  return out;
}

// y = f(x) elementwise; the backward multiplies by f'(x, y). Both functors take
// whole Eigen arrays, so the loop is vectorised and free of virtual calls.
template <typename Forward, typename Derivative>
Var unary(const Var& x, Forward forward, Derivative derivative) {
  const bool rec = should_record({&x});
  Var out = make_output(Tensor(x.shape(), forward(x.value().data)), rec);
  if (rec) {
    record_backward([x, out, derivative] {
      if (!out.has_grad()) return;
      x.accumulate_grad(out.grad().data * derivative(x.value().data, out.value().data));
    });
  }
  return out;
}

}  // namespace

Var add(const Var& a, const Var& b) {
  return binary(a, b, BinaryKind::Add, "add");
}
Var sub(const Var& a, const Var& b) {
  return binary(a, b, BinaryKind::Sub, "sub");
}
Var mul(const Var& a, const Var& b) {
  return binary(a, b, BinaryKind::Mul, "mul");
}

Var scale(const Var& x, float factor) {
  return unary(
      x, [factor](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return v * factor; },
      [factor](const Eigen::ArrayXf& v, const Eigen::ArrayXf&) -> Eigen::ArrayXf {
        return Eigen::ArrayXf::Constant(v.size(), factor);
      });
}

Var relu(const Var& x) {
  return leaky_relu(x, 0.0f);
}

Var leaky_relu(const Var& x, float slope) {
  return unary(
      x,
      [slope](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return (v > 0).select(v, v * slope); },
      // An Eigen expression, not an array: the backward then makes one pass
      // with no temporary (leaky ReLU is the most frequent op in training).
      [slope](const Eigen::ArrayXf& v, const Eigen::ArrayXf&) {
        return (v > 0).select(Eigen::ArrayXf::Ones(v.size()), slope);
      });
}

Var squared_relu(const Var& x) {
  return unary(
      x, [](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return v.max(0.0f).square(); },
      [](const Eigen::ArrayXf& v, const Eigen::ArrayXf&) -> Eigen::ArrayXf {
        return 2.0f * v.max(0.0f);
      });
}

Var sigmoid(const Var& x) {
  return unary(
      x, [](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return 1.0f / (1.0f + (-v).exp()); },
      [](const Eigen::ArrayXf&, const Eigen::ArrayXf& y) -> Eigen::ArrayXf {
        return y * (1.0f - y);
      });
}

Var tanh(const Var& x) {
  return unary(
      x, [](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return v.tanh(); },
      [](const Eigen::ArrayXf&, const Eigen::ArrayXf& y) -> Eigen::ArrayXf {
        return 1.0f - y.square();
      });
}

Var exp(const Var& x) {
  return unary(
      x, [](const Eigen::ArrayXf& v) -> Eigen::ArrayXf { return v.exp(); },
      [](const Eigen::ArrayXf&, const Eigen::ArrayXf& y) -> Eigen::ArrayXf { return y; });
}

namespace {
// sum(x) * factor, shape []; mean uses factor 1/numel.
Var scaled_sum(const Var& x, float factor) {
  const bool rec = should_record({&x});
  Tensor y(Shape{});
  y.data[0] = static_cast<float>(x.value().data.cast<double>().sum() * factor);
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, out, factor] {
      if (!out.has_grad()) return;
      x.grad().data += out.grad().data[0] * factor;
    });
  }
  return out;
}
}  // namespace

Var sum(const Var& x) {
  return scaled_sum(x, 1.0f);
}

Var mean(const Var& x) {
  if (x.value().numel() == 0) detail::shape_error("mean", "input is empty");
  return scaled_sum(x, 1.0f / static_cast<float>(x.value().numel()));
}

}  // namespace slv::ops
