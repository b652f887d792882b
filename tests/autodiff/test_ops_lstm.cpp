// Gradient checks for ops_lstm.cpp: the layer-normalised LSTM cell, with both
// outputs h' and c' seeded so that the c' path is checked on its own.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"
#include "autodiff/layers.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

constexpr slv::Index kBatch = 3, kIn = 5, kHidden = 4;

Vars cell(const Vars& v) {
  const ops::LstmState s = ops::lstm_cell(v[0], {v[1], v[2]}, gc::lstm_weights(v, 3));
  return {s.h, s.c};
}

Refs ref_cell(const Refs& r) {
  const ref::LstmState s = ref::lstm_cell(r[0], {r[1], r[2]}, gc::ref_lstm_weights(r, 3));
  return {s.h, s.c};
}

TEST(LstmGrad, CellGradientsForInputStateAndAllWeightsWithBothOutputsSeeded) {
  gc::Rng rng(81);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kIn})),
                                       gc::wrt(rng.uniform({kBatch, kHidden})),
                                       gc::wrt(rng.uniform({kBatch, kHidden}))};
  gc::append(inputs, gc::lstm_weight_inputs(rng, kIn, kHidden));
  EXPECT_TRUE(gc::gradcheck_multi(inputs, cell, ref_cell));
}

TEST(LstmGrad, CellOutputCAloneCarriesTheForgetAndInputGates) {
  // Only c' is used: h' gets no cotangent, so the output gate, the cell LN and
  // the c' <- h' path have zero gradient, and c' must still be right.
  gc::Rng rng(82);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kIn})),
                                       gc::wrt(rng.uniform({kBatch, kHidden})),
                                       gc::wrt(rng.uniform({kBatch, kHidden}))};
  gc::append(inputs, gc::lstm_weight_inputs(rng, kIn, kHidden));
  EXPECT_TRUE(gc::gradcheck(
      inputs, [](const Vars& v) { return cell(v)[1]; },
      [](const Refs& r) { return ref_cell(r)[1]; }));
}

TEST(LstmGrad, FrozenCellWeightsGetNoGradientButInputsAndStateDo) {
  gc::Rng rng(83);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kIn})),
                                       gc::wrt(rng.uniform({kBatch, kHidden})),
                                       gc::wrt(rng.uniform({kBatch, kHidden}))};
  gc::append(inputs, gc::lstm_weight_inputs(rng, kIn, kHidden, /*requires_grad=*/false));
  EXPECT_TRUE(gc::gradcheck_multi(inputs, cell, ref_cell));
}

TEST(LstmGrad, OnlySomeWeightsTrainable) {
  // Mixed: w_ih and the cell LN trainable, everything else (x, state too) frozen.
  gc::Rng rng(84);
  std::vector<gc::GradInput> inputs = {gc::fixed(rng.uniform({kBatch, kIn})),
                                       gc::fixed(rng.uniform({kBatch, kHidden})),
                                       gc::fixed(rng.uniform({kBatch, kHidden}))};
  gc::append(inputs, gc::lstm_weight_inputs(rng, kIn, kHidden, false));
  inputs[3].requires_grad = true;                                    // w_ih
  inputs[3 + 7].requires_grad = inputs[3 + 8].requires_grad = true;  // ln_cell
  EXPECT_TRUE(gc::gradcheck_multi(inputs, cell, ref_cell));
}

}  // namespace
