// Reading sentences back into meanings: every sentence the grammar makes, on both sides of the
// split, reads as the meaning it was made for; wording outside the grammar's phrasing reads by
// its verb and colour words; sentences without one task and enough colours read as nothing.
#include <gtest/gtest.h>

#include <string>

#include "text/instruction_reading.h"
#include "text/paraphrase.h"

namespace slv {
namespace {

std::string describe(const std::optional<InstructionMeaning>& m) {
  if (!m) return "nothing";
  const char* task = m->task == InstructionTask::Lift   ? "lift"
                     : m->task == InstructionTask::Roll ? "roll"
                                                        : "stack";
  return std::string(task) + " " + m->cube + (m->base.empty() ? "" : " on " + m->base);
}

TEST(InstructionReading, EveryParaphraseReadsAsItsMeaning) {
  int sentences = 0;
  for (const InstructionMeaning& m : all_meanings()) {
    EXPECT_EQ(interpret_instruction(canonical_instruction(m)), m) << canonical_instruction(m);
    for (ParaphraseSplit split : {ParaphraseSplit::Train, ParaphraseSplit::Test}) {
      for (const Paraphrase& p : generate_paraphrases(m, split)) {
        const std::optional<InstructionMeaning> read = interpret_instruction(p.text);
        EXPECT_EQ(read, m) << p.text << " reads as " << describe(read);
        ++sentences;
      }
    }
  }
  EXPECT_GT(sentences, 1000);
}

TEST(InstructionReading, ReadsWordsNotExactWording) {
  const InstructionMeaning lift_red{InstructionTask::Lift, "red", ""};
  EXPECT_EQ(interpret_instruction("LIFT THE CRIMSON BLOCK"), lift_red);
  EXPECT_EQ(interpret_instruction(" lift the red"), lift_red);
  EXPECT_EQ(interpret_instruction("pick the scarlet cube up!"), lift_red);
  EXPECT_EQ(interpret_instruction("\xff\xfelift\xc3\xa9red"),
            lift_red);  // bytes beyond ASCII part words
  EXPECT_EQ(interpret_instruction("Lift the red cube to the green"), lift_red);  // a stray colour
  EXPECT_EQ(interpret_instruction("Turn the navy box over"),
            (InstructionMeaning{InstructionTask::Roll, "blue", ""}));
  EXPECT_EQ(interpret_instruction("stack lime onto cobalt"),
            (InstructionMeaning{InstructionTask::Stack, "green", "blue"}));
  EXPECT_EQ(interpret_instruction("Stack the blue cube to the red cube, then the green"),
            (InstructionMeaning{InstructionTask::Stack, "blue", "red"}));
}

TEST(InstructionReading, NonsenseReadsAsNothing) {
  for (const char* text :
       {"", "   ", "hello world", "Lift the cube", "Paint the red cube", "Stack the red cube",
        "Stack the red cube on the crimson one", "Lift the red cube and roll it",
        "Turn the red cube", "redistribute the greenery", "\xff\xfe\x01"}) {
    const std::optional<InstructionMeaning> read = interpret_instruction(text);
    EXPECT_FALSE(read.has_value()) << "\"" << text << "\" reads as " << describe(read);
  }
}

}  // namespace
}  // namespace slv
