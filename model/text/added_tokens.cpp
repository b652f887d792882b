#include "text/added_tokens.h"

#include <algorithm>

namespace slv::text {

void AddedTokenMatcher::add(std::string content, int id) {
  auto& bucket = by_first_byte_[static_cast<unsigned char>(content[0])];
  const auto longer = [&](const std::pair<std::string, int>& c) {
    return c.first.size() >= content.size();
  };
  // Insert after every candidate at least as long, keeping the bucket sorted longest first.
  const auto at = std::find_if_not(bucket.begin(), bucket.end(), longer);
  bucket.insert(at, {std::move(content), id});
  empty_ = false;
}

std::vector<AddedTokenMatcher::Piece> AddedTokenMatcher::split(std::string_view text) const {
  std::vector<Piece> pieces;
  size_t stretch = 0;  // start of the text not yet covered by a piece
  for (size_t pos = 0; !empty_ && pos < text.size();) {
    const auto& bucket = by_first_byte_[static_cast<unsigned char>(text[pos])];
    const auto hit = std::find_if(bucket.begin(), bucket.end(), [&](const auto& c) {
      return text.compare(pos, c.first.size(), c.first) == 0;
    });
    if (hit == bucket.end()) {
      ++pos;
      continue;
    }
    if (pos > stretch) pieces.push_back({text.substr(stretch, pos - stretch), -1});
    pieces.push_back({text.substr(pos, hit->first.size()), hit->second});
    pos += hit->first.size();
    stretch = pos;
  }
  if (stretch < text.size()) pieces.push_back({text.substr(stretch), -1});
  return pieces;
}

}  // namespace slv::text
