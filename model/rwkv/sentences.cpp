#include "rwkv/sentences.h"

#include <algorithm>

namespace slv {

FramedSentences frame_sentences(const std::vector<std::vector<int>>& sentences) {
  size_t longest = 0;
  for (const auto& s : sentences) longest = std::max(longest, s.size());
  FramedSentences framed;
  for (const auto& s : sentences) {
    std::vector<int> in(longest + 1, kEndOfText);
    std::copy(s.begin(), s.end(), in.begin() + 1);
    framed.inputs.push_back(std::move(in));
    for (size_t t = 0; t <= longest; ++t) {
      framed.targets.push_back(t < s.size() ? s[t] : t == s.size() ? kEndOfText : -1);
    }
  }
  return framed;
}

}  // namespace slv
