#include "tools/data_commands.h"

#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "io/files.h"
#include "perception/prepare_dataset.h"
#include "text/paraphrase.h"

namespace slv::tools {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

}  // namespace

void run_corpus(const CorpusArgs& a) {
  fs::create_directories(a.out);
  std::map<std::pair<std::string, std::string>, int> counts;  // (task, split) -> sentences
  for (ParaphraseSplit split : {ParaphraseSplit::Train, ParaphraseSplit::Test}) {
    const std::string name = split == ParaphraseSplit::Train ? "train" : "test";
    std::string text;
    for (const InstructionMeaning& m : all_meanings()) {
      for (const Paraphrase& p : generate_paraphrases(m, split)) {
        text += p.text + "\n";
        counts[{task_name(m.task), name}] += 1;
      }
    }
    const std::string path = (fs::path(a.out) / (name + ".txt")).string();
    write_file_bytes(path, text.data(), text.size());
    std::cerr << "wrote " << path << "\n";
  }
  std::cout << "task    train  test   (sentences over all colours)\n";
  for (const char* task : {"lift", "roll", "stack"})
    std::cout << task << std::string(8 - std::string(task).size(), ' ') << counts[{task, "train"}]
              << "   " << counts[{task, "test"}] << "\n";
}

void run_prepare(const PrepareArgs& a) {
  const DemonstrationSet set = read_demonstrations(a.demonstrations);
  const Normalisation n = demonstration_normalisation(set);
  const json stamp = {{"demonstrations_content_sha256", set.content_sha256},
                      {"mask_options", mask_options_json(a.masks)},
                      {"normalisation", {{"joint_min", n.joint_min}, {"joint_max", n.joint_max}}}};
  const fs::path stamp_path = fs::path(a.out) / kPreparedStamp;
  if (!a.force && fs::exists(stamp_path) && fs::exists(fs::path(a.out) / "manifest.json")) {
    try {
      if (json::parse(read_file_bytes(stamp_path.string())) == stamp) {
        std::cout << a.out << " is up to date (prepared from " << set.content_sha256.substr(0, 12)
                  << ")\n";
        return;
      }
    } catch (const json::exception&) {  // a damaged stamp: prepare again
    }
  }
  PrepareReport report;
  const std::vector<DatasetSequence> sequences = prepare_dataset(set, a.masks, &report);
  fs::remove(stamp_path);  // a write cut short must not leave a stamp that claims it is complete
  write_dataset(a.out, sequences);
  const std::string text = stamp.dump(2) + "\n";
  write_file_bytes(stamp_path.string(), text.data(), text.size());
  std::cout << "prepared " << report.sequences << " sequences, " << report.frames << " frames into "
            << a.out << "\nframes by mask rule:";
  for (const auto& [rule, frames] : report.rules)
    std::cout << " " << mask_rule_name(rule) << " " << frames << ";";
  std::cout << "\n";
}

}  // namespace slv::tools
