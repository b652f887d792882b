#include "autodiff/reference_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ref {

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("ref: " + what);
}

int axis_of(int axis, int rank) {
  int a = axis < 0 ? axis + rank : axis;
  if (a < 0 || a >= rank) fail("axis out of range");
  return a;
}

template <typename F>
RefTensor map(const RefTensor& x, F f) {
  RefTensor y(x.shape);
  for (long i = 0; i < x.numel(); ++i) y.data[i] = f(x.data[i]);
  return y;
}

// Elementwise binary op with NumPy broadcasting (shapes aligned at the right).
template <typename F>
RefTensor broadcast(const RefTensor& a, const RefTensor& b, F f) {
  const int rank = std::max(a.rank(), b.rank());
  std::vector<long> as(rank, 1), bs(rank, 1), out(rank, 1);
  for (int i = 0; i < a.rank(); ++i) as[rank - a.rank() + i] = a.shape[i];
  for (int i = 0; i < b.rank(); ++i) bs[rank - b.rank() + i] = b.shape[i];
  for (int i = 0; i < rank; ++i) {
    if (as[i] != bs[i] && as[i] != 1 && bs[i] != 1) fail("shapes do not broadcast");
    out[i] = std::max(as[i], bs[i]);
  }
  RefTensor y(out);
  std::vector<long> index(rank, 0);
  for (long flat = 0; flat < y.numel(); ++flat) {
    // Decompose `flat` into a multi-index, then re-flatten against a and b,
    // where a size-1 dimension always reads element 0.
    long rest = flat;
    for (int i = rank - 1; i >= 0; --i) {
      index[i] = rest % out[i];
      rest /= out[i];
    }
    long ia = 0, ib = 0;
    for (int i = 0; i < rank; ++i) {
      ia = ia * as[i] + (as[i] == 1 ? 0 : index[i]);
      ib = ib * bs[i] + (bs[i] == 1 ? 0 : index[i]);
    }
    y.data[flat] = f(a.data[ia], b.data[ib]);
  }
  return y;
}

double sigmoid1(double z) {
  return 1.0 / (1.0 + std::exp(-z));
}

}  // namespace

long numel(const std::vector<long>& shape) {
  long n = 1;
  for (long d : shape) n *= d;
  return n;
}

RefTensor::RefTensor(std::vector<long> s) : shape(std::move(s)), data(ref::numel(shape), 0.0) {}

RefTensor::RefTensor(std::vector<long> s, std::vector<double> d)
    : shape(std::move(s)), data(std::move(d)) {
  if (static_cast<long>(data.size()) != ref::numel(shape)) fail("data size does not match shape");
}

long RefTensor::dim(int axis) const {
  return shape[axis_of(axis, rank())];
}

// ---- Elementwise ------------------------------------------------------------

RefTensor add(const RefTensor& a, const RefTensor& b) {
  return broadcast(a, b, [](double x, double y) { return x + y; });
}
RefTensor sub(const RefTensor& a, const RefTensor& b) {
  return broadcast(a, b, [](double x, double y) { return x - y; });
}
RefTensor mul(const RefTensor& a, const RefTensor& b) {
  return broadcast(a, b, [](double x, double y) { return x * y; });
}
RefTensor scale(const RefTensor& x, double factor) {
  return map(x, [factor](double v) { return v * factor; });
}
RefTensor relu(const RefTensor& x) {
  return map(x, [](double v) { return v > 0 ? v : 0.0; });
}
RefTensor leaky_relu(const RefTensor& x, double negative_slope) {
  return map(x, [negative_slope](double v) { return v > 0 ? v : negative_slope * v; });
}
RefTensor squared_relu(const RefTensor& x) {
  return map(x, [](double v) { return v > 0 ? v * v : 0.0; });
}
RefTensor sigmoid(const RefTensor& x) {
  return map(x, sigmoid1);
}
RefTensor tanh(const RefTensor& x) {
  return map(x, [](double v) { return std::tanh(v); });
}
RefTensor exp(const RefTensor& x) {
  return map(x, [](double v) { return std::exp(v); });
}

RefTensor sum(const RefTensor& x) {
  double s = 0;
  for (double v : x.data) s += v;
  return RefTensor({}, {s});
}

RefTensor mean(const RefTensor& x) {
  RefTensor s = sum(x);
  s.data[0] /= static_cast<double>(x.numel());
  return s;
}

// ---- Shape ------------------------------------------------------------------

RefTensor reshape(const RefTensor& x, std::vector<long> shape) {
  long known = 1;
  int inferred = -1;
  for (int i = 0; i < static_cast<int>(shape.size()); ++i) {
    if (shape[i] == -1) {
      inferred = i;
    } else {
      known *= shape[i];
    }
  }
  if (inferred >= 0) shape[inferred] = x.numel() / known;
  if (numel(shape) != x.numel()) fail("reshape changes the element count");
  return RefTensor(shape, x.data);
}

RefTensor concat(const std::vector<RefTensor>& parts, int axis) {
  const int rank = parts.at(0).rank();
  const int a = axis_of(axis, rank);
  std::vector<long> shape = parts[0].shape;
  shape[a] = 0;
  for (const RefTensor& p : parts) shape[a] += p.shape[a];
  // View every tensor as [outer, len_along_axis, inner].
  long outer = 1, inner = 1;
  for (int i = 0; i < a; ++i) outer *= shape[i];
  for (int i = a + 1; i < rank; ++i) inner *= shape[i];
  RefTensor y(shape);
  long offset = 0;
  for (const RefTensor& p : parts) {
    const long len = p.shape[a];
    for (long o = 0; o < outer; ++o) {
      for (long l = 0; l < len; ++l) {
        for (long in = 0; in < inner; ++in) {
          y.data[(o * shape[a] + offset + l) * inner + in] = p.data[(o * len + l) * inner + in];
        }
      }
    }
    offset += len;
  }
  return y;
}

RefTensor slice(const RefTensor& x, int axis, long start, long length) {
  const int a = axis_of(axis, x.rank());
  if (start < 0 || start + length > x.shape[a]) fail("slice out of range");
  std::vector<long> shape = x.shape;
  shape[a] = length;
  long outer = 1, inner = 1;
  for (int i = 0; i < a; ++i) outer *= shape[i];
  for (int i = a + 1; i < x.rank(); ++i) inner *= shape[i];
  RefTensor y(shape);
  for (long o = 0; o < outer; ++o) {
    for (long l = 0; l < length; ++l) {
      for (long in = 0; in < inner; ++in) {
        y.data[(o * length + l) * inner + in] = x.data[(o * x.shape[a] + start + l) * inner + in];
      }
    }
  }
  return y;
}

// ---- Linear algebra -----------------------------------------------------------

RefTensor matmul(const RefTensor& a, const RefTensor& b) {
  if (a.rank() < 2 || b.rank() != 2 || a.dim(-1) != b.shape[0]) fail("matmul shapes");
  const long K = b.shape[0], N = b.shape[1], M = a.numel() / K;
  std::vector<long> shape = a.shape;
  shape.back() = N;
  RefTensor y(shape);
  for (long m = 0; m < M; ++m) {
    for (long n = 0; n < N; ++n) {
      double s = 0;
      for (long k = 0; k < K; ++k) s += a.data[m * K + k] * b.data[k * N + n];
      y.data[m * N + n] = s;
    }
  }
  return y;
}

RefTensor embedding(const RefTensor& table, const std::vector<int>& ids) {
  const long width = table.shape[1];
  RefTensor out;
  out.shape = {static_cast<long>(ids.size()), width};
  for (int id : ids) {
    for (long c = 0; c < width; ++c) out.data.push_back(table.data[id * width + c]);
  }
  return out;
}

RefTensor linear(const RefTensor& x, const RefTensor& weight, const RefTensor* bias) {
  const long out = weight.shape[0], in = weight.shape[1], rows = x.numel() / in;
  if (x.dim(-1) != in) fail("linear shapes");
  std::vector<long> shape = x.shape;
  shape.back() = out;
  RefTensor y(shape);
  for (long r = 0; r < rows; ++r) {
    for (long o = 0; o < out; ++o) {
      double s = bias ? bias->data[o] : 0.0;
      for (long i = 0; i < in; ++i) s += x.data[r * in + i] * weight.data[o * in + i];
      y.data[r * out + o] = s;
    }
  }
  return y;
}

// ---- Softmax, layer norm --------------------------------------------------------

RefTensor log_softmax(const RefTensor& x) {
  const long D = x.dim(-1), rows = x.numel() / D;
  RefTensor y(x.shape);
  for (long r = 0; r < rows; ++r) {
    const double* row = &x.data[r * D];
    double m = -std::numeric_limits<double>::infinity();
    for (long d = 0; d < D; ++d) m = std::max(m, row[d]);
    double z = 0;
    for (long d = 0; d < D; ++d) z += std::exp(row[d] - m);
    for (long d = 0; d < D; ++d) y.data[r * D + d] = row[d] - m - std::log(z);
  }
  return y;
}

RefTensor softmax(const RefTensor& x) {
  return exp(log_softmax(x));
}

RefTensor layer_norm(const RefTensor& x, const RefTensor& gamma, const RefTensor& beta,
                     double eps) {
  const long D = x.dim(-1), rows = x.numel() / D;
  if (gamma.numel() != D || beta.numel() != D) fail("layer_norm gamma/beta size");
  RefTensor y(x.shape);
  for (long r = 0; r < rows; ++r) {
    const double* row = &x.data[r * D];
    double mu = 0;
    for (long d = 0; d < D; ++d) mu += row[d];
    mu /= D;
    double var = 0;  // biased, as in PyTorch
    for (long d = 0; d < D; ++d) var += (row[d] - mu) * (row[d] - mu);
    var /= D;
    for (long d = 0; d < D; ++d) {
      y.data[r * D + d] = (row[d] - mu) / std::sqrt(var + eps) * gamma.data[d] + beta.data[d];
    }
  }
  return y;
}

// ---- Convolutions -----------------------------------------------------------------

RefTensor conv2d(const RefTensor& x, const RefTensor& weight, const RefTensor* bias) {
  const long B = x.shape[0], Cin = x.shape[1], H = x.shape[2], W = x.shape[3];
  const long Cout = weight.shape[0], K = weight.shape[2];
  if (weight.shape[1] != Cin || weight.shape[3] != K) fail("conv2d weight shape");
  const long Ho = H - K + 1, Wo = W - K + 1;
  RefTensor y({B, Cout, Ho, Wo});
  for (long b = 0; b < B; ++b)
    for (long o = 0; o < Cout; ++o)
      for (long i = 0; i < Ho; ++i)
        for (long j = 0; j < Wo; ++j) {
          double s = bias ? bias->data[o] : 0.0;
          for (long c = 0; c < Cin; ++c)
            for (long p = 0; p < K; ++p)
              for (long q = 0; q < K; ++q)
                s += x.data[((b * Cin + c) * H + i + p) * W + j + q] *
                     weight.data[((o * Cin + c) * K + p) * K + q];
          y.data[((b * Cout + o) * Ho + i) * Wo + j] = s;
        }
  return y;
}

RefTensor conv_transpose2d(const RefTensor& x, const RefTensor& weight, const RefTensor* bias) {
  const long B = x.shape[0], Cin = x.shape[1], H = x.shape[2], W = x.shape[3];
  const long Cout = weight.shape[1], K = weight.shape[2];
  if (weight.shape[0] != Cin || weight.shape[3] != K) fail("conv_transpose2d weight shape");
  const long Ho = H + K - 1, Wo = W + K - 1;
  RefTensor y({B, Cout, Ho, Wo});
  // Scatter form: every input pixel stamps its kernel onto the output.
  for (long b = 0; b < B; ++b)
    for (long o = 0; o < Cout; ++o) {
      for (long n = 0; n < Ho * Wo; ++n)
        y.data[(b * Cout + o) * Ho * Wo + n] = bias ? bias->data[o] : 0.0;
      for (long c = 0; c < Cin; ++c)
        for (long i = 0; i < H; ++i)
          for (long j = 0; j < W; ++j)
            for (long p = 0; p < K; ++p)
              for (long q = 0; q < K; ++q)
                y.data[((b * Cout + o) * Ho + i + p) * Wo + j + q] +=
                    x.data[((b * Cin + c) * H + i) * W + j] *
                    weight.data[((c * Cout + o) * K + p) * K + q];
    }
  return y;
}

// ---- Spatial softmax and heatmap -------------------------------------------------------

RefTensor spatial_softmax(const RefTensor& x, double temperature) {
  const long B = x.shape[0], C = x.shape[1], H = x.shape[2], W = x.shape[3];
  RefTensor points({B, C, 2});
  for (long bc = 0; bc < B * C; ++bc) {
    const double* map = &x.data[bc * H * W];
    double m = -std::numeric_limits<double>::infinity();
    for (long n = 0; n < H * W; ++n) m = std::max(m, map[n] / temperature);
    double z = 0, px = 0, py = 0;
    for (long i = 0; i < H; ++i)
      for (long j = 0; j < W; ++j) {
        const double e = std::exp(map[i * W + j] / temperature - m);
        z += e;
        px += e * static_cast<double>(j) / static_cast<double>(W - 1);  // column -> x
        py += e * static_cast<double>(i) / static_cast<double>(H - 1);  // row -> y
      }
    points.data[bc * 2 + 0] = px / z;
    points.data[bc * 2 + 1] = py / z;
  }
  return points;
}

RefTensor gaussian_heatmap(const RefTensor& points, long height, long width, double heatmap_size) {
  const long B = points.shape[0], C = points.shape[1];
  RefTensor y({B, C, height, width});
  for (long bc = 0; bc < B * C; ++bc) {
    const double px = points.data[bc * 2 + 0], py = points.data[bc * 2 + 1];
    for (long i = 0; i < height; ++i)
      for (long j = 0; j < width; ++j) {
        const double dx = static_cast<double>(j) / static_cast<double>(width - 1) - px;
        const double dy = static_cast<double>(i) / static_cast<double>(height - 1) - py;
        y.data[(bc * height + i) * width + j] = std::exp(-(dx * dx + dy * dy) / heatmap_size);
      }
  }
  return y;
}

// ---- LN-LSTM cell, composed from the references above ---------------------------------

LstmState lstm_cell(const RefTensor& x, const LstmState& state, const LstmWeights& w) {
  const long H = state.h.dim(-1);
  const RefTensor gates =
      add(add(layer_norm(linear(x, w.w_ih, nullptr), w.ln_ih_gamma, w.ln_ih_beta),
              layer_norm(linear(state.h, w.w_hh, nullptr), w.ln_hh_gamma, w.ln_hh_beta)),
          w.bias);
  // PyTorch gate order along the 4H axis: input, forget, cell candidate, output.
  const RefTensor i = sigmoid(slice(gates, -1, 0 * H, H));
  const RefTensor f = sigmoid(slice(gates, -1, 1 * H, H));
  const RefTensor g = tanh(slice(gates, -1, 2 * H, H));
  const RefTensor o = sigmoid(slice(gates, -1, 3 * H, H));
  LstmState next;
  next.c = add(mul(f, state.c), mul(i, g));
  next.h = mul(o, tanh(layer_norm(next.c, w.ln_cell_gamma, w.ln_cell_beta)));
  return next;
}

// ---- Self-attention ----------------------------------------------------------------------

RefTensor self_attention(const RefTensor& x, const AttentionWeights& w, RefTensor* probabilities) {
  const long B = x.shape[0], T = x.shape[1], D = x.shape[2];
  const long heads = w.heads, dh = D / heads;
  const RefTensor qkv = linear(x, w.w_qkv, &w.b_qkv);  // [B, T, 3D]
  auto at = [&](long b, long t, long col) { return qkv.data[(b * T + t) * 3 * D + col]; };
  RefTensor mixed({B, T, D});
  RefTensor probs({B, heads, T, T});
  const double inv_sqrt = 1.0 / std::sqrt(static_cast<double>(dh));
  for (long b = 0; b < B; ++b)
    for (long h = 0; h < heads; ++h)
      for (long t = 0; t < T; ++t) {
        std::vector<double> score(T);
        double m = -std::numeric_limits<double>::infinity();
        for (long s = 0; s < T; ++s) {
          double dot = 0;
          for (long d = 0; d < dh; ++d) dot += at(b, t, h * dh + d) * at(b, s, D + h * dh + d);
          score[s] = dot * inv_sqrt;
          m = std::max(m, score[s]);
        }
        double z = 0;
        for (long s = 0; s < T; ++s) z += std::exp(score[s] - m);
        for (long s = 0; s < T; ++s) {
          const double p = std::exp(score[s] - m) / z;
          probs.data[((b * heads + h) * T + t) * T + s] = p;
          for (long d = 0; d < dh; ++d) {
            mixed.data[(b * T + t) * D + h * dh + d] += p * at(b, s, 2 * D + h * dh + d);
          }
        }
      }
  if (probabilities) *probabilities = probs;
  return linear(mixed, w.w_out, &w.b_out);
}

// ---- WKV ------------------------------------------------------------------------------------

// Straight from the definition
//   wkv_t = (sum_{i<t} e^{(t-1-i)w + k_i} v_i + e^{u+k_t} v_t + e^{t w} a0)
//         / (sum_{i<t} e^{(t-1-i)w + k_i}     + e^{u+k_t}     + e^{t w} b0)
// with a0 = aa0 e^{pp0}, b0 = bb0 e^{pp0}. Every term is a weight e^{x} times a
// numerator and a denominator coefficient; subtracting the largest exponent
// before exponentiating keeps everything finite whatever w and k are. O(T^2)
// per channel on purpose: no recurrence shared with the kernel.
WkvResult wkv(const RefTensor& w, const RefTensor& u, const RefTensor& k, const RefTensor& v,
              const RefTensor* state) {
  const long B = k.shape[0], T = k.shape[1], C = k.shape[2];
  WkvResult out{RefTensor({B, T, C}), RefTensor({B, 3, C})};
  struct Term {
    double exponent, num, den;
  };
  for (long b = 0; b < B; ++b)
    for (long c = 0; c < C; ++c) {
      auto K = [&](long t) { return k.data[(b * T + t) * C + c]; };
      auto V = [&](long t) { return v.data[(b * T + t) * C + c]; };
      const double wc = w.data[c], uc = u.data[c];
      // Terms of the sum for position t (t == T gives the state after the last token,
      // which has no "current token" bonus term and decays token T-1 by e^0).
      auto terms = [&](long t, bool with_current) {
        std::vector<Term> list;
        for (long i = 0; i < t; ++i) list.push_back({(t - 1 - i) * wc + K(i), V(i), 1.0});
        if (with_current) list.push_back({uc + K(t), V(t), 1.0});
        if (state) {
          const double aa = state->data[(b * 3 + 0) * C + c];
          const double bb = state->data[(b * 3 + 1) * C + c];
          const double pp = state->data[(b * 3 + 2) * C + c];
          list.push_back({pp + t * wc, aa, bb});
        }
        return list;
      };
      auto reduce = [](const std::vector<Term>& list, double* m, double* num, double* den) {
        *m = -std::numeric_limits<double>::infinity();
        for (const Term& term : list) *m = std::max(*m, term.exponent);
        *num = *den = 0;
        for (const Term& term : list) {
          const double e = std::exp(term.exponent - *m);
          *num += e * term.num;
          *den += e * term.den;
        }
      };
      double m, num, den;
      for (long t = 0; t < T; ++t) {
        reduce(terms(t, true), &m, &num, &den);
        out.y.data[(b * T + t) * C + c] = num / den;
      }
      // State after the last token: a = sum_{i<T} e^{(T-1-i)w + k_i} v_i + e^{T w} a0.
      reduce(terms(T, false), &m, &num, &den);
      out.state.data[(b * 3 + 0) * C + c] = num;
      out.state.data[(b * 3 + 1) * C + c] = den;
      out.state.data[(b * 3 + 2) * C + c] = m;
    }
  return out;
}

// ---- Losses ------------------------------------------------------------------------------------

RefTensor mse(const RefTensor& pred, const RefTensor& target, const RefTensor* mask) {
  if (pred.shape != target.shape) fail("mse shapes");
  double s = 0, weight = 0;
  for (long i = 0; i < pred.numel(); ++i) {
    const double m = mask ? mask->data[i] : 1.0;
    const double d = pred.data[i] - target.data[i];
    s += m * d * d;
    weight += m;
  }
  return RefTensor({}, {s / weight});
}

RefTensor cross_entropy(const RefTensor& logits, const std::vector<int>& targets) {
  const long V = logits.dim(-1), rows = logits.numel() / V;
  if (static_cast<long>(targets.size()) != rows) fail("cross_entropy: one target per row");
  const RefTensor logp = log_softmax(logits);
  double s = 0;
  long counted = 0;
  for (long r = 0; r < rows; ++r) {
    if (targets[r] < 0) continue;  // padding
    s -= logp.data[r * V + targets[r]];
    ++counted;
  }
  return RefTensor({}, {s / static_cast<double>(counted)});
}

}  // namespace ref
