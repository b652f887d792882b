#include "text/instruction_reading.h"

#include <algorithm>
#include <cctype>
#include <optional>
#include <vector>

namespace slv {
namespace {

std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c < 128 && std::isalpha(c)) {
      word += static_cast<char>(std::tolower(c));
    } else if (!word.empty()) {
      words.push_back(word);
      word.clear();
    }
  }
  if (!word.empty()) words.push_back(word);
  return words;
}

// Whether the verb's head occurs, followed somewhere later by its particle if it has one.
bool has_verb(const std::vector<std::string>& words, const VerbForm& verb) {
  for (auto head = std::find(words.begin(), words.end(), verb.head); head != words.end();
       head = std::find(head + 1, words.end(), verb.head)) {
    if (verb.particle.empty() || std::find(head + 1, words.end(), verb.particle) != words.end())
      return true;
  }
  return false;
}

}  // namespace

std::optional<InstructionMeaning> interpret_instruction(const std::string& text) {
  const std::vector<std::string> words = words_of(text);
  std::optional<InstructionTask> task;
  for (const VerbForm& verb : verb_forms()) {
    if (!has_verb(words, verb)) continue;
    if (task && *task != verb.task) return std::nullopt;  // verbs of two tasks
    task = verb.task;
  }
  if (!task) return std::nullopt;

  const std::vector<ColourWord> vocabulary = colour_words();
  std::vector<std::string> colours;  // canonical names, in order of mention
  for (const std::string& w : words) {
    for (const ColourWord& c : vocabulary)
      if (w == c.word) colours.push_back(c.colour);
  }
  const bool stack = *task == InstructionTask::Stack;
  if (colours.size() < (stack ? 2u : 1u)) return std::nullopt;
  if (stack && colours[0] == colours[1]) return std::nullopt;
  return InstructionMeaning{*task, colours[0], stack ? colours[1] : ""};
}

}  // namespace slv
