// RWKV-4 WKV in its numerically stable form, forward and backward.
//
// Per channel (vectorised over C), with the state kept as (aa, bb, pp) where
// the true numerator and denominator are a = aa*e^pp and b = bb*e^pp:
//   out:   q = max(pp, u+k); y = (e^(pp-q) aa + e^(u+k-q) v) / (e^(pp-q) bb + e^(u+k-q))
//   state: p = max(pp+w, k); aa = e^(pp+w-p) aa + e^(k-p) v; bb = e^(pp+w-p) bb + e^(k-p); pp = p
//
// The backward (rwkv.md §2.5) uses the sums S_i = Σ_{t>i} gy_t e^((t-1-i)w) / D_t
// and R_i = Σ_{t>i} gy_t y_t e^((t-1-i)w) / D_t, D_t = b_{t-1} + e^(u+k_t), and the
// w-derivatives a'_t, b'_t of the state. None of these fit in a float for large
// decays or keys, so each is carried as mantissa times e^(log scale), in
// double, and only bounded products (e^(k_i + scale) and so on) are exponentiated.
#include <algorithm>
#include <limits>
#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;
using Eigen::ArrayXd;
using Eigen::ArrayXf;

// What the forward leaves for the backward, all [B, T, C] except the initial state.
struct WkvCache {
  Tensor log_scale;    // q_t = max(pp_{t-1}, u + k_t)
  Tensor denominator;  // D_t * e^(-q_t)
  Tensor current;      // e^(u + k_t - q_t), the weight of the current token
  Tensor aa, bb, pp;   // the state before token t
};

}  // namespace

WkvResult wkv(const Var& w, const Var& u, const Var& k, const Var& v, const Var& state) {
  const char* op = "wkv";
  detail::expect_rank(op, k, 3, "k");
  const Index batch = k.shape()[0], steps = k.shape()[1], channels = k.shape()[2];
  detail::expect_shape(op, v, k.shape(), "v");
  detail::expect_shape(op, w, {channels}, "w");
  detail::expect_shape(op, u, {channels}, "u");
  if (state.defined()) detail::expect_shape(op, state, {batch, 3, channels}, "state");

  const Shape seq{batch, steps, channels};
  auto cache = std::make_shared<WkvCache>(
      WkvCache{Tensor(seq), Tensor(seq), Tensor(seq), Tensor(seq), Tensor(seq), Tensor(seq)});
  Tensor y(seq), final_state({batch, 3, channels});
  const ArrayXf& wv = w.value().data;
  const ArrayXf& uv = u.value().data;
  const Index plane = steps * channels;
  const int threads = static_cast<int>(std::min<Index>(num_threads(), batch));
#pragma omp parallel for num_threads(threads) if (threads > 1)
  for (Index b = 0; b < batch; ++b) {
    ArrayXf aa = ArrayXf::Zero(channels), bb = ArrayXf::Zero(channels);
    ArrayXf pp = ArrayXf::Constant(channels, kWkvEmptyLogScale);
    if (state.defined()) {
      const float* s = state.value().ptr() + b * 3 * channels;
      aa = Eigen::Map<const ArrayXf>(s, channels);
      bb = Eigen::Map<const ArrayXf>(s + channels, channels);
      pp = Eigen::Map<const ArrayXf>(s + 2 * channels, channels);
    }
    for (Index t = 0; t < steps; ++t) {
      const Index at = b * plane + t * channels;
      auto seg = [&](Tensor& tensor) { return tensor.data.segment(at, channels); };
      const auto kt = k.value().data.segment(at, channels);
      const auto vt = v.value().data.segment(at, channels);
      seg(cache->aa) = aa;
      seg(cache->bb) = bb;
      seg(cache->pp) = pp;
      const ArrayXf ww = uv + kt;
      const ArrayXf q = pp.max(ww);
      const ArrayXf e1 = (pp - q).exp(), e2 = (ww - q).exp();
      const ArrayXf den = e1 * bb + e2;
      seg(y) = (e1 * aa + e2 * vt) / den;
      seg(cache->log_scale) = q;
      seg(cache->denominator) = den;
      seg(cache->current) = e2;
      const ArrayXf decayed = pp + wv;
      const ArrayXf p = decayed.max(kt);
      const ArrayXf d1 = (decayed - p).exp(), d2 = (kt - p).exp();
      aa = d1 * aa + d2 * vt;
      bb = d1 * bb + d2;
      pp = p;
    }
    float* s = final_state.ptr() + b * 3 * channels;
    Eigen::Map<ArrayXf>(s, channels) = aa;
    Eigen::Map<ArrayXf>(s + channels, channels) = bb;
    Eigen::Map<ArrayXf>(s + 2 * channels, channels) = pp;
  }

  const bool rec = should_record({&w, &u, &k, &v, &state});
  WkvResult result{make_output(std::move(y), rec), final_state};
  if (rec) {
    Var out = result.y;
    record_backward([w, u, k, v, state, out, cache, final_state, batch, steps, channels, plane] {
      if (!out.has_grad()) return;
      const WkvCache& c = *cache;
      const Tensor& gy = out.grad();
      const ArrayXd wd = w.value().data.cast<double>();
      ArrayXd gw_total = ArrayXd::Zero(channels), gu_total = ArrayXd::Zero(channels);
      constexpr double kEmpty = -std::numeric_limits<double>::max() / 4;  // log of an empty sum
      for (Index b = 0; b < batch; ++b) {
        auto at = [&](const Tensor& t, Index step) {
          return t.data.segment(b * plane + step * channels, channels).cast<double>();
        };
        // Forward sweep: gw via a'_t = e^w (a_{t-1} + a'_{t-1}), scaled by e^(-pp_t).
        ArrayXd alpha = ArrayXd::Zero(channels), beta = ArrayXd::Zero(channels);
        ArrayXd gw = ArrayXd::Zero(channels);
        for (Index t = 0; t < steps; ++t) {
          const ArrayXd pp_prev = at(c.pp, t);
          const ArrayXd yt = at(out.value(), t), g = at(gy, t);
          gw +=
              g * (alpha - yt * beta) * (pp_prev - at(c.log_scale, t)).exp() / at(c.denominator, t);
          const ArrayXd pp_next =
              t + 1 < steps
                  ? at(c.pp, t + 1)
                  : final_state.data.segment((b * 3 + 2) * channels, channels).cast<double>();
          const ArrayXd carry = (wd + pp_prev - pp_next).exp();
          alpha = (at(c.aa, t) + alpha) * carry;
          beta = (at(c.bb, t) + beta) * carry;
        }
        gw_total += gw;
        // Backward sweep: S and R as mantissas s, r times e^sigma.
        ArrayXd s = ArrayXd::Zero(channels), r = ArrayXd::Zero(channels);
        ArrayXd sigma = ArrayXd::Constant(channels, kEmpty);
        for (Index t = steps; t-- > 0;) {
          const ArrayXd kt = at(k.value(), t), vt = at(v.value(), t), yt = at(out.value(), t);
          const ArrayXd g_over_d = at(gy, t) / at(c.denominator, t);  // gy_t / D_t * e^(q_t)
          const ArrayXd direct = g_over_d * at(c.current, t);         // gy_t e^(u+k_t) / D_t
          const ArrayXd later = (kt + sigma).exp();                   // e^(k_t) * e^sigma
          gu_total += direct * (vt - yt);
          if (v.requires_grad()) {
            v.grad().data.segment(b * plane + t * channels, channels) +=
                (direct + s * later).cast<float>();
          }
          if (k.requires_grad()) {
            k.grad().data.segment(b * plane + t * channels, channels) +=
                (direct * (vt - yt) + later * (vt * s - r)).cast<float>();
          }
          // S_{t-1} = e^w S_t + gy_t / D_t, in scaled form.
          const ArrayXd q = at(c.log_scale, t);
          const ArrayXd new_sigma = (wd + sigma).max(-q);
          const ArrayXd keep = (wd + sigma - new_sigma).exp(), add = (-q - new_sigma).exp();
          s = s * keep + g_over_d * add;
          r = r * keep + g_over_d * yt * add;
          sigma = new_sigma;
        }
        if (state.requires_grad()) {
          // dL/da_{-1} = S_{-1}, dL/db_{-1} = -R_{-1}; then through a = aa*e^pp.
          const float* s0 = state.value().ptr() + b * 3 * channels;
          const ArrayXd aa0 = Eigen::Map<const ArrayXf>(s0, channels).cast<double>();
          const ArrayXd bb0 = Eigen::Map<const ArrayXf>(s0 + channels, channels).cast<double>();
          const ArrayXd pp0 = Eigen::Map<const ArrayXf>(s0 + 2 * channels, channels).cast<double>();
          const ArrayXd factor = (sigma + pp0).exp();
          const ArrayXd g_aa = s * factor, g_bb = -r * factor;
          float* gs = state.grad().ptr() + b * 3 * channels;
          Eigen::Map<ArrayXf>(gs, channels) += g_aa.cast<float>();
          Eigen::Map<ArrayXf>(gs + channels, channels) += g_bb.cast<float>();
          Eigen::Map<ArrayXf>(gs + 2 * channels, channels) +=
              (aa0 * g_aa + bb0 * g_bb).cast<float>();
        }
      }
      if (w.requires_grad()) w.grad().data += gw_total.cast<float>();
      if (u.requires_grad()) u.grad().data += gu_total.cast<float>();
    });
  }
  return result;
}

}  // namespace slv::ops
