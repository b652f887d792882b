#include "train/lm_trainer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "rwkv/sentences.h"
#include "train/length_batches.h"
#include "train/training_state.h"

namespace slv {
namespace {

std::vector<Parameter*> unfrozen(ParameterStore& store, const std::string& prefix) {
  store.set_frozen(prefix, false);
  return store.all(prefix);
}

// Mean cross-entropy of one batch and the number of tokens it counts.
std::pair<Var, Index> batch_loss(const Rwkv& rwkv, const std::vector<std::vector<int>>& batch) {
  const FramedSentences framed = frame_sentences(batch);
  Index counted = 0;
  for (int t : framed.targets) counted += t >= 0;
  return {ops::cross_entropy(rwkv.forward(framed.inputs), framed.targets), counted};
}

}  // namespace

LmTrainer::LmTrainer(ParameterStore& store, const Rwkv& rwkv,
                     std::vector<std::vector<int>> sentences, LmOptions options)
    : rwkv_(rwkv),
      sentences_(std::move(sentences)),
      options_(options),
      optimiser_(unfrozen(store, rwkv.prefix()), RAdamOptions{options.learning_rate}),
      rng_(options.seed) {
  if (sentences_.empty())
    throw std::invalid_argument("no sentences to train the language model on");
  if (options.batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
}

double LmTrainer::run_epoch() {
  std::vector<std::vector<size_t>> batches;
  if (options_.length_jitter) {
    std::vector<Index> lengths;
    for (const std::vector<int>& s : sentences_) lengths.push_back(static_cast<Index>(s.size()));
    batches = length_grouped_batches(lengths, options_.batch_size, *options_.length_jitter, rng_);
  } else {
    std::vector<size_t> order(sentences_.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng_);
    batches = consecutive_batches(order, options_.batch_size);
  }
  double weighted = 0;
  Index tokens = 0;
  for (const std::vector<size_t>& indices : batches) {
    std::vector<std::vector<int>> batch;
    for (size_t i : indices) batch.push_back(sentences_[i]);
    Tape tape;
    std::pair<Var, Index> loss;
    {
      Recording on(tape);
      loss = batch_loss(rwkv_, batch);
    }
    tape.backward(loss.first);
    optimiser_.step();
    optimiser_.zero_grad();
    weighted += loss.first.value().data[0] * loss.second;
    tokens += loss.second;
  }
  ++epoch_;
  return weighted / std::max<Index>(tokens, 1);
}

void LmTrainer::save_checkpoint(const std::string& path) const {
  save_training_state(path, optimiser_, rng_, epoch_);
}

void LmTrainer::load_checkpoint(const std::string& path) {
  epoch_ = load_training_state(path, optimiser_, rng_);
}

double perplexity(const Rwkv& rwkv, const std::vector<std::vector<int>>& sentences,
                  int batch_size) {
  double weighted = 0;
  Index tokens = 0;
  for (size_t first = 0; first < sentences.size(); first += batch_size) {
    const std::vector<std::vector<int>> batch(
        sentences.begin() + first,
        sentences.begin() + std::min(sentences.size(), first + batch_size));
    const auto [loss, counted] = batch_loss(rwkv, batch);
    weighted += static_cast<double>(loss.value().data[0]) * counted;
    tokens += counted;
  }
  if (tokens == 0) throw std::invalid_argument("perplexity of an empty set of sentences");
  return std::exp(weighted / tokens);
}

}  // namespace slv
