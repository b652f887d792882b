#include "train/length_batches.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>

namespace slv {

std::vector<std::vector<size_t>> length_grouped_batches(const std::vector<Index>& lengths,
                                                        int batch_size, double jitter, Rng& rng) {
  if (batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
  if (!(jitter >= 0) || !std::isfinite(jitter))
    throw std::invalid_argument("the length jitter must be a finite number >= 0");
  std::uniform_real_distribution<double> noise(-jitter, jitter);
  std::vector<std::pair<double, size_t>> keyed;
  for (size_t i = 0; i < lengths.size(); ++i)
    keyed.emplace_back(static_cast<double>(lengths[i]) + noise(rng), i);
  std::sort(keyed.begin(), keyed.end());
  std::vector<size_t> order;
  for (const auto& [key, index] : keyed) order.push_back(index);
  std::vector<std::vector<size_t>> batches = consecutive_batches(order, batch_size);
  std::shuffle(batches.begin(), batches.end(), rng);
  return batches;
}

std::vector<std::vector<size_t>> consecutive_batches(const std::vector<size_t>& order,
                                                     int batch_size) {
  if (batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
  std::vector<std::vector<size_t>> batches;
  const size_t per_batch = static_cast<size_t>(batch_size);
  for (size_t first = 0; first < order.size(); first += per_batch) {
    const size_t last = std::min(order.size(), first + per_batch);
    batches.emplace_back(order.begin() + first, order.begin() + last);
  }
  return batches;
}

}  // namespace slv
