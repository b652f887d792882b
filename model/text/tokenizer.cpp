#include "text/tokenizer.h"

#include <algorithm>
#include <climits>
#include <fstream>
#include <nlohmann/json.hpp>
#include <queue>
#include <sstream>
#include <tuple>

#include "text/pretokenize.h"
#include "text/unicode.h"

namespace slv {
namespace {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& message) {
  throw TokenizerError("tokenizer.json: " + message);
}

// A value or string for an error message, cut short so a huge input cannot make a huge message.
std::string brief(std::string s) {
  return s.size() <= 60 ? s : s.substr(0, 57) + "...";
}
// Arrays and objects by kind only: dumping them would recurse as deep as the file nests.
std::string brief(const json& value) {
  if (value.is_array()) return "an array";
  if (value.is_object()) return "an object";
  return brief(value.dump(-1, ' ', false, json::error_handler_t::replace));
}
std::string in_quotes(const std::string& s) {
  return "\"" + brief(s) + "\"";
}

uint64_t pair_key(int left, int right) {
  return static_cast<uint64_t>(left) << 32 | static_cast<uint32_t>(right);
}

const json* find(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// Options that change encoding must be absent or hold the value that means "off".
void require_default(const json& object, const std::string& where, const char* key,
                     const json& off) {
  const json* value = find(object, key);
  if (value != nullptr && *value != off) {
    fail(where + key + " is " + brief(*value) + ", only " + off.dump() + " is supported");
  }
}

void require_type(const json& object, const std::string& where, const std::string& type) {
  const json* value = find(object, "type");
  if (value == nullptr) fail(where + "type is missing");
  if (*value != type)
    fail(where + "type is " + brief(*value) + ", only \"" + type + "\" is supported");
}

// pre_tokenizer, post_processor, decoder: ByteLevel without a prefix space, or (if allowed) null.
void check_byte_level(const json& root, const char* key, bool required) {
  const json* section = find(root, key);
  if (section == nullptr || section->is_null()) {
    if (required) fail(std::string(key) + " is missing, expected ByteLevel");
    return;
  }
  if (!section->is_object()) fail(std::string(key) + " is " + brief(*section) + ", not an object");
  const std::string where = std::string(key) + ".";
  require_type(*section, where, "ByteLevel");
  require_default(*section, where, "add_prefix_space", false);
  require_default(*section, where, "use_regex", true);
}

bool parse_normalizer(const json& root) {
  const json* normalizer = find(root, "normalizer");
  if (normalizer == nullptr || normalizer->is_null()) return false;
  if (!normalizer->is_object()) fail("normalizer is " + brief(*normalizer) + ", not an object");
  require_type(*normalizer, "normalizer.", "NFC");
  return true;
}

int parse_id(const json& value, const std::string& where) {
  if (!value.is_number_integer()) fail(where + " is " + brief(value) + ", not a token id");
  if (value.is_number_unsigned() ? value.get<uint64_t>() > INT_MAX : value.get<int64_t>() < 0) {
    fail(where + " is " + brief(value) + ", outside 0.." + std::to_string(INT_MAX));
  }
  return value.get<int>();
}

std::vector<std::pair<std::string, int>> parse_vocab(const json& model) {
  const json* vocab = find(model, "vocab");
  if (vocab == nullptr) fail("model.vocab is missing");
  if (!vocab->is_object()) fail("model.vocab is " + brief(*vocab) + ", not an object");
  std::vector<std::pair<std::string, int>> out;
  for (const auto& [spelling, id] : vocab->items()) {
    out.emplace_back(spelling, parse_id(id, "model.vocab[" + in_quotes(spelling) + "]"));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> parse_merges(const json& model) {
  const json* merges = find(model, "merges");
  if (merges == nullptr) fail("model.merges is missing");
  if (!merges->is_array()) fail("model.merges is " + brief(*merges) + ", not an array");
  std::vector<std::pair<std::string, std::string>> out;
  for (const json& merge : *merges) {
    const std::string where = "merge " + std::to_string(out.size()) + " " + brief(merge);
    if (merge.is_string()) {
      // "a b": the older form, as in 20B_tokenizer.json.
      const std::string& s = merge.get_ref<const std::string&>();
      const size_t space = s.find(' ');
      if (space == std::string::npos || s.find(' ', space + 1) != std::string::npos) {
        fail(where + ": expected two symbols separated by one space");
      }
      out.emplace_back(s.substr(0, space), s.substr(space + 1));
    } else if (merge.is_array() && merge.size() == 2 && merge[0].is_string() &&
               merge[1].is_string()) {
      out.emplace_back(merge[0].get<std::string>(), merge[1].get<std::string>());  // ["a", "b"]
    } else {
      fail("merge " + std::to_string(out.size()) + " is " + brief(merge) +
           ", expected \"a b\" or [\"a\", \"b\"]");
    }
  }
  return out;
}

bool optional_bool(const json& object, const char* key, bool fallback, const std::string& where) {
  const json* value = find(object, key);
  if (value == nullptr) return fallback;
  if (!value->is_boolean()) fail(where + key + " is " + brief(*value) + ", not a boolean");
  return value->get<bool>();
}

// A JSON object in the key order of 20B_tokenizer.json.
using ordered_json = nlohmann::ordered_json;

ordered_json byte_level_json() {
  return {{"type", "ByteLevel"}, {"add_prefix_space", false}, {"trim_offsets", true}};
}

}  // namespace

Tokenizer Tokenizer::from_json(const std::string& json_text) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    fail(std::string("invalid JSON: ") + e.what());
  }
  if (!root.is_object()) fail("the top level is " + brief(root) + ", not an object");
  require_default(root, "", "truncation", nullptr);
  require_default(root, "", "padding", nullptr);
  const bool nfc = parse_normalizer(root);
  check_byte_level(root, "pre_tokenizer", true);
  check_byte_level(root, "post_processor", false);
  check_byte_level(root, "decoder", true);

  const json* model = find(root, "model");
  if (model == nullptr) fail("model is missing");
  if (!model->is_object()) fail("model is " + brief(*model) + ", not an object");
  require_type(*model, "model.", "BPE");
  for (const char* key :
       {"dropout", "unk_token", "continuing_subword_prefix", "end_of_word_suffix"}) {
    require_default(*model, "model.", key, nullptr);
  }
  for (const char* key : {"fuse_unk", "byte_fallback", "ignore_merges"}) {
    require_default(*model, "model.", key, false);
  }

  std::vector<AddedToken> added;
  if (const json* list = find(root, "added_tokens"); list != nullptr) {
    if (!list->is_array()) fail("added_tokens is " + brief(*list) + ", not an array");
    for (const json& entry : *list) {
      const std::string where = "added_tokens[" + std::to_string(added.size()) + "].";
      if (!entry.is_object()) fail(where.substr(0, where.size() - 1) + " is not an object");
      const json* id = find(entry, "id");
      const json* content = find(entry, "content");
      if (id == nullptr) fail(where + "id is missing");
      if (content == nullptr || !content->is_string())
        fail(where + "content is missing or not a string");
      for (const char* key : {"lstrip", "rstrip", "single_word"}) {
        if (optional_bool(entry, key, false, where)) fail(where + key + " true is not supported");
      }
      const bool special = optional_bool(entry, "special", false, where);
      added.push_back({parse_id(*id, where + "id"), content->get<std::string>(), special,
                       optional_bool(entry, "normalized", !special, where)});
    }
  }
  return build(nfc, parse_vocab(*model), parse_merges(*model), std::move(added));
}

Tokenizer Tokenizer::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TokenizerError("cannot open tokenizer file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return from_json(text.str());
}

Tokenizer Tokenizer::build(bool nfc, std::vector<std::pair<std::string, int>> vocab,
                           const std::vector<std::pair<std::string, std::string>>& merges,
                           std::vector<AddedToken> added) {
  Tokenizer t;
  t.nfc_ = nfc;
  // Ids: vocabulary entries sorted by id, then the added tokens that are not in the vocabulary.
  std::sort(vocab.begin(), vocab.end(), [](const auto& a, const auto& b) {
    return std::tie(a.second, a.first) < std::tie(b.second, b.first);
  });
  std::unordered_map<int, std::string> spelling_of_id;
  for (size_t i = 0; i < vocab.size(); ++i) {
    const auto& [spelling, id] = vocab[i];
    if (i > 0 && vocab[i - 1].second == id) {
      fail("model.vocab: id " + std::to_string(id) + " is given to both " +
           in_quotes(vocab[i - 1].first) + " and " + in_quotes(spelling));
    }
    spelling_of_id.emplace(id, spelling);
    t.vocab_.emplace(spelling, id);
  }
  std::unordered_map<int, const AddedToken*> added_of_id;
  for (const AddedToken& a : added) {
    const std::string name = "added token " + in_quotes(a.content);
    if (a.content.empty()) fail("added token id " + std::to_string(a.id) + ": content is empty");
    if (const auto it = spelling_of_id.find(a.id);
        it != spelling_of_id.end() && it->second != a.content) {
      fail(name + " has id " + std::to_string(a.id) + ", which model.vocab gives to " +
           in_quotes(it->second));
    }
    if (!added_of_id.emplace(a.id, &a).second) {
      fail(name + " has id " + std::to_string(a.id) + ", which another added token has");
    }
    if (!t.added_ids_.emplace(a.content, a.id).second) fail(name + " is listed twice");
  }
  for (const auto& [id, a] : added_of_id) spelling_of_id.emplace(id, a->content);

  // Contiguity: with n distinct ids, each must be below n (checked before sizing anything by id).
  const int n = static_cast<int>(spelling_of_id.size());
  for (const auto& [id, spelling] : spelling_of_id) {
    if (id >= n) {
      int missing = 0;
      while (spelling_of_id.count(missing) > 0) ++missing;
      fail("token ids must run from 0 to " + std::to_string(n - 1) + " without gaps, but " +
           in_quotes(spelling) + " has id " + std::to_string(id) + " and no token has id " +
           std::to_string(missing));
    }
  }
  t.tokens_.resize(n);
  t.bytes_.resize(n);
  t.in_vocab_.assign(n, false);
  for (const auto& [spelling, id] : vocab) {
    t.tokens_[id] = spelling;
    t.bytes_[id] = text::from_byte_level(spelling);
    t.in_vocab_[id] = true;
  }
  for (const AddedToken& a : added) {
    t.tokens_[a.id] = a.content;
    t.bytes_[a.id] = a.content;  // added tokens decode to their literal content
    if (a.normalized) {
      t.normalized_matcher_.add(nfc ? text::nfc(a.content) : a.content, a.id);
    } else {
      t.raw_matcher_.add(a.content, a.id);
    }
  }
  t.added_ = std::move(added);

  for (size_t rank = 0; rank < merges.size(); ++rank) {
    const auto& [left, right] = merges[rank];
    const std::string where = "merge " + std::to_string(rank) + " " + in_quotes(left + " " + right);
    const auto id_of = [&](const std::string& spelling, const char* what) {
      const auto it = t.vocab_.find(spelling);
      if (it == t.vocab_.end())
        fail(where + ": " + what + in_quotes(spelling) + " is not in the vocabulary");
      return it->second;
    };
    const int a = id_of(left, "symbol "), b = id_of(right, "symbol ");
    const int merged = id_of(left + right, "the merged token ");
    const auto [it, fresh] =
        t.merge_of_pair_.emplace(pair_key(a, b), Merge{static_cast<int>(rank), merged});
    if (!fresh) fail(where + " repeats merge " + std::to_string(it->second.rank));
    t.merges_.emplace_back(a, b);
  }

  for (int byte = 0; byte < 256; ++byte) {
    const auto it = t.vocab_.find(text::to_byte_level(std::string(1, static_cast<char>(byte))));
    t.byte_ids_[byte] = it == t.vocab_.end() ? -1 : it->second;
  }
  return t;
}

std::string Tokenizer::to_json() const {
  ordered_json added = ordered_json::array();
  for (const AddedToken& a : added_) {
    added.push_back({{"id", a.id},
                     {"content", a.content},
                     {"single_word", false},
                     {"lstrip", false},
                     {"rstrip", false},
                     {"normalized", a.normalized},
                     {"special", a.special}});
  }
  ordered_json vocab = ordered_json::object();
  for (int id = 0; id < vocab_size(); ++id) {
    if (in_vocab_[id]) vocab[tokens_[id]] = id;
  }
  ordered_json merges = ordered_json::array();
  for (const auto& [a, b] : merges_) {
    const std::string &left = tokens_[a], &right = tokens_[b];
    const bool spaced = left.find(' ') != std::string::npos || right.find(' ') != std::string::npos;
    merges.push_back(spaced ? ordered_json::array({left, right})
                            : ordered_json(left + " " + right));
  }
  ordered_json model = {{"type", "BPE"},
                        {"dropout", nullptr},
                        {"unk_token", nullptr},
                        {"continuing_subword_prefix", nullptr},
                        {"end_of_word_suffix", nullptr},
                        {"fuse_unk", false},
                        {"vocab", std::move(vocab)},
                        {"merges", std::move(merges)}};
  const ordered_json root = {{"version", "1.0"},
                             {"truncation", nullptr},
                             {"padding", nullptr},
                             {"added_tokens", std::move(added)},
                             {"normalizer", nfc_ ? ordered_json{{"type", "NFC"}} : ordered_json()},
                             {"pre_tokenizer", byte_level_json()},
                             {"post_processor", byte_level_json()},
                             {"decoder", byte_level_json()},
                             {"model", std::move(model)}};
  return root.dump(2);
}

void Tokenizer::save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  out << to_json();
  if (!out) throw TokenizerError("cannot write tokenizer file " + path);
}

std::vector<int> Tokenizer::encode(std::string_view text) const {
  std::vector<int> ids;
  for (const auto& raw : raw_matcher_.split(text)) {
    if (raw.id >= 0) {
      ids.push_back(raw.id);
      continue;
    }
    const std::string normalized = nfc_ ? text::nfc(raw.text) : std::string(raw.text);
    for (const auto& piece : normalized_matcher_.split(normalized)) {
      if (piece.id >= 0) {
        ids.push_back(piece.id);
        continue;
      }
      for (std::string_view word : text::split_gpt2(piece.text)) bpe(word, ids);
    }
  }
  return ids;
}

// BPE on one word in O(n log n): the symbols form a linked list, and a heap holds the adjacent
// pairs that have a merge, lowest rank first and leftmost among equal ranks. Entries made stale by
// an earlier merge are skipped when popped.
void Tokenizer::bpe(std::string_view word, std::vector<int>& ids) const {
  struct Symbol {
    int id;  // -1 once merged into its left neighbour
    int prev, next;
  };
  const int n = static_cast<int>(word.size());
  std::vector<Symbol> symbols(n);
  for (int i = 0; i < n; ++i) {
    const auto byte = static_cast<uint8_t>(word[i]);
    if (byte_ids_[byte] < 0) {
      throw TokenizerError("encode: the vocabulary has no token for byte " + std::to_string(byte) +
                           " (symbol " + in_quotes(text::to_byte_level(word.substr(i, 1))) + ")");
    }
    symbols[i] = {byte_ids_[byte], i - 1, i + 1 < n ? i + 1 : -1};
  }
  const auto merge_at = [&](int left) -> const Merge* {
    const int right = symbols[left].next;
    if (right < 0) return nullptr;
    const auto it = merge_of_pair_.find(pair_key(symbols[left].id, symbols[right].id));
    return it == merge_of_pair_.end() ? nullptr : &it->second;
  };
  using Candidate = std::pair<int, int>;  // (rank, position of the left symbol)
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> heap;
  const auto push = [&](int left) {
    if (const Merge* m = merge_at(left)) heap.emplace(m->rank, left);
  };
  for (int i = 0; i < n; ++i) push(i);
  while (!heap.empty()) {
    const auto [rank, left] = heap.top();
    heap.pop();
    const Merge* m = symbols[left].id < 0 ? nullptr : merge_at(left);
    if (m == nullptr || m->rank != rank) continue;  // stale
    Symbol& l = symbols[left];
    Symbol& r = symbols[l.next];
    l.id = m->id;
    r.id = -1;
    l.next = r.next;
    if (l.next >= 0) symbols[l.next].prev = left;
    if (l.prev >= 0) push(l.prev);
    push(left);
  }
  for (int i = n == 0 ? -1 : 0; i >= 0; i = symbols[i].next) ids.push_back(symbols[i].id);
}

void Tokenizer::check_id(int id) const {
  if (id < 0 || id >= vocab_size()) {
    throw TokenizerError("token id " + std::to_string(id) + " is outside 0.." +
                         std::to_string(vocab_size() - 1));
  }
}

std::string Tokenizer::decode(const std::vector<int>& ids) const {
  std::string out;
  for (int id : ids) {
    check_id(id);
    out += bytes_[id];
  }
  return out;
}

std::optional<int> Tokenizer::token_id(std::string_view token) const {
  const std::string key(token);
  if (const auto it = added_ids_.find(key); it != added_ids_.end()) return it->second;
  if (const auto it = vocab_.find(key); it != vocab_.end()) return it->second;
  return std::nullopt;
}

std::string Tokenizer::token(int id) const {
  check_id(id);
  return tokens_[id];
}

}  // namespace slv
