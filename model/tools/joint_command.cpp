#include "tools/joint_command.h"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "bundle/bundle.h"
#include "io/files.h"
#include "io/sha256.h"
#include "rwkv/checkpoint.h"
#include "text/noise_words.h"
#include "text/paraphrase.h"
#include "tools/data_commands.h"
#include "train/dataset.h"

namespace slv::tools {
namespace {

namespace fs = std::filesystem;

constexpr char kBundleDir[] = "bundle";
constexpr char kTrainingSlvsFile[] = "training_slvs.json";

std::string file_sha256(const std::string& path) {
  const std::string bytes = read_file_bytes(path);
  return sha256_hex(bytes);
}

// "a, b, c": a list of values for the card.
std::string join_values(const std::vector<float>& values) {
  std::ostringstream out;
  for (size_t i = 0; i < values.size(); ++i) out << (i ? ", " : "") << values[i];
  return out.str();
}

// card.md: how the model was trained (DESIGN §4.9).
std::string model_card(const JointArgs& a, const Common& common, const JointConfig& config,
                       const Normalisation& normalisation, const std::vector<DatasetSequence>& data,
                       const Outcome& outcome) {
  const EpochTimes times = epoch_times(outcome.epoch_seconds);
  Index frames = 0;
  for (const DatasetSequence& s : data) frames += s.images.shape[0];
  std::ostringstream card;
  card << "# slv model\n\nTrained by `slv-train joint`; the loss terms of every epoch are in its "
       << kLog << ".\n\n## Data\n\n"
       << "- prepared dataset `" << a.data << "`: " << data.size() << " sequences, " << frames
       << " frames; manifest.json sha256 `"
       << file_sha256((fs::path(a.data) / "manifest.json").string()) << "`\n- tokenizer `"
       << a.tokenizer << "`: sha256 `" << file_sha256(a.tokenizer) << "`\n"
       << "- language model `" << a.rwkv << "` (layers " << config.rwkv.n_layer << ", width "
       << config.rwkv.n_embd << ", frozen): sha256 `" << file_sha256(a.rwkv) << "`\n"
       << "- joints normalised from [" << join_values(normalisation.joint_min) << "] .. ["
       << join_values(normalisation.joint_max) << "] to [" << normalisation.low << ", "
       << normalisation.high << "]\n\n"
       << "## Recipe\n\n- " << a.schedule.epochs << " epochs, batch " << a.options.batch_size
       << ", RAdam learning rate " << a.options.learning_rate;
  if (a.options.lr_milestone > 0)
    card << ", x" << a.options.lr_gamma << " after epoch " << a.options.lr_milestone;
  card << " (SLVs: x" << a.options.slv_learning_rate_scale << ")\n- SLVs: "
       << (a.slv_per == "instruction" ? "one per instruction, shared by its sequences"
                                      : "one per sequence")
       << "\n- input noise: images " << a.options.image_noise << ", joints "
       << a.options.joint_noise;
  if (a.noise_words > 0)
    card << "\n- pseudo-words: copies of the sentences with made-up words, " << a.noise_words
         << " of each sequence's";
  if (a.options.joint_feedback > 0) {
    card << "\n- joint feedback " << a.options.joint_feedback
         << ": that share of each step's input joints is the step before's prediction";
    if (a.options.joint_feedback_reset > 0)
      card << ", and every " << a.options.joint_feedback_reset
           << " steps the recorded joints alone";
  }
  if (a.options.max_gradient_norm > 0)
    card << "\n- each step's gradient clipped to norm " << a.options.max_gradient_norm;
  card << "\n- loss weights: joint " << config.weights.joint << ", image and points "
       << config.weights.sensory << ", language " << config.weights.language
       << "\n- batches of similar length, jitter " << a.options.length_jitter << " frames\n- seed "
       << common.seed << ", threads " << common.threads
       << "\n- wall time of the epochs: " << std::fixed << std::setprecision(1) << times.total
       << " s (median epoch " << times.median << " s, longest " << times.longest << " s)"
       << std::defaultfloat << std::setprecision(6)
       << "\n- error regression defaults: " << a.er.iterations << " iterations, learning rate "
       << a.er.learning_rate << ", from "
       << (a.er_starts == "tasks" ? "zero and each task's mean training SLV, the lowest loss kept"
                                  : "zero");
  if (a.er.token_loss_cap > 0)
    card << ", each token's loss counted at most " << a.er.token_loss_cap;
  card << "\n";
  if (!outcome.last.empty()) {
    std::ostringstream head, rule, values;
    for (const auto& [name, value] : outcome.last) {
      head << "| " << name << " ";
      rule << "| --- ";
      values << "| " << value << " ";
    }
    card << "\n## Last epoch\n\n"
         << head.str() << "|\n"
         << rule.str() << "|\n"
         << values.str() << "|\n";
  }
  return card.str();
}

// The meaning of a demonstration's canonical instruction; none for a dataset made elsewhere.
std::optional<InstructionMeaning> meaning_of(const DatasetSequence& sequence) {
  for (const InstructionMeaning& m : all_meanings()) {
    if (canonical_instruction(m) == sequence.task) return m;
  }
  return std::nullopt;
}

// The error regression's further starts (ErOptions::starts): each task's mean training SLV, in
// the order Lift, Roll, Stack, for the tasks the dataset has.
std::vector<std::vector<float>> task_mean_slvs(const std::vector<DatasetSequence>& data,
                                               const Tensor& slvs) {
  const Index dim = slvs.shape[1];
  std::vector<std::vector<float>> means;
  for (InstructionTask task :
       {InstructionTask::Lift, InstructionTask::Roll, InstructionTask::Stack}) {
    std::vector<double> sum(size_t(dim), 0.0);
    int count = 0;
    for (size_t i = 0; i < data.size(); ++i) {
      const std::optional<InstructionMeaning> m = meaning_of(data[i]);
      if (!m || m->task != task) continue;
      for (Index k = 0; k < dim; ++k) sum[size_t(k)] += slvs.data[Index(i) * dim + k];
      ++count;
    }
    if (count == 0) continue;
    std::vector<float>& mean = means.emplace_back();
    for (double v : sum) mean.push_back(float(v / count));
  }
  return means;
}

// training_slvs.json beside the bundle's weights: the SLV each demonstration was given, with the
// meaning of its canonical instruction, for the analysis of the SLV space (the paper's Fig. 9).
nlohmann::json training_slvs_json(const std::string& data_dir,
                                  const std::vector<DatasetSequence>& data, const Tensor& slvs) {
  const nlohmann::json manifest =
      nlohmann::json::parse(read_file_bytes((fs::path(data_dir) / "manifest.json").string()));
  nlohmann::json sequences = nlohmann::json::array();
  const Index dim = slvs.shape[1];
  for (size_t i = 0; i < data.size(); ++i) {
    nlohmann::json entry = {
        {"id", fs::path(manifest.at("sequences").at(i).at("file").get<std::string>()).stem()},
        {"instruction", data[i].instructions.front()},
        {"task", ""},
        {"cube", ""},
        {"base", ""}};
    if (const std::optional<InstructionMeaning> m = meaning_of(data[i])) {
      entry["task"] = task_name(m->task);
      entry["cube"] = m->cube;
      entry["base"] = m->base;
    }
    const float* row = slvs.data.data() + static_cast<Index>(i) * dim;
    entry["slv"] = std::vector<float>(row, row + dim);
    sequences.push_back(std::move(entry));
  }
  return {{"format", "slv-training-slvs"}, {"version", 1}, {"sequences", sequences}};
}

// What `prepare` recorded about the dataset (kPreparedStamp), or null for one prepared elsewhere.
nlohmann::json prepared_stamp(const std::string& data) {
  const fs::path stamp = fs::path(data) / kPreparedStamp;
  if (!fs::exists(stamp)) return nullptr;
  return nlohmann::json::parse(read_file_bytes(stamp.string()));
}

// The joint bounds the dataset was normalised with, which serving must use too: `prepare`'s record
// of them, or --joint-min/--joint-max for a dataset that has none. Both at once is refused, since
// the two could disagree and the bundle would then normalise joints unlike its training data.
Normalisation dataset_normalisation(const JointArgs& a, const nlohmann::json& stamp) {
  const bool given = !a.joint_min.empty() || !a.joint_max.empty();
  if (stamp.is_object() && stamp.contains("normalisation")) {
    if (given) {
      throw std::runtime_error(a.data + " records the joint bounds it was prepared with (" +
                               kPreparedStamp + "); --joint-min and --joint-max are for a " +
                               "dataset without them");
    }
    const nlohmann::json& n = stamp.at("normalisation");
    return {n.at("joint_min").get<std::vector<float>>(),
            n.at("joint_max").get<std::vector<float>>()};
  }
  if (!given) {
    throw std::runtime_error(a.data + " does not record the joint bounds it was normalised with (" +
                             kPreparedStamp + "); give --joint-min and --joint-max");
  }
  return {a.joint_min, a.joint_max};
}

}  // namespace

void run_joint(const JointArgs& a, const Common& common) {
  if (a.options.joint_feedback_reset > 0 && a.options.joint_feedback == 0)
    throw std::invalid_argument("--joint-feedback-reset needs --joint-feedback above 0");
  std::vector<DatasetSequence> data = read_dataset(a.data);
  // Appended after the sentences, so the first stays the canonical one the bundle records.
  for (size_t i = 0; i < data.size(); ++i)
    data[i].instructions = with_noisy_copies(data[i].instructions, a.noise_words, common.seed + i);
  const nlohmann::json stamp = prepared_stamp(a.data);
  const Normalisation normalisation = dataset_normalisation(a, stamp);
  const Tokenizer tokenizer = Tokenizer::load(a.tokenizer);
  RwkvCheckpoint rwkv = load_rwkv_checkpoint(a.rwkv);
  if (tokenizer.vocab_size() > rwkv.config.vocab) {
    throw std::runtime_error(a.tokenizer + " has " + std::to_string(tokenizer.vocab_size()) +
                             " tokens, more than the vocabulary of " + a.rwkv + " (" +
                             std::to_string(rwkv.config.vocab) + ")");
  }
  JointConfig config;
  config.satrrnn.image_size = data[0].images.shape[3];
  config.satrrnn.joints = data[0].joints.shape[1];
  config.rwkv = rwkv.config;
  config.weights = a.weights;
  for (const auto* bounds : {&normalisation.joint_min, &normalisation.joint_max}) {
    if (Index(bounds->size()) != config.satrrnn.joints) {
      throw std::runtime_error("the joint bounds need one value per joint (" +
                               std::to_string(config.satrrnn.joints) + " in " + a.data + ")");
    }
  }
  Rng rng(common.seed);
  JointModel model(config, rng);
  model.parameters().assign(rwkv.weights, "rwkv.");
  TrainOptions options = a.options;
  options.seed = common.seed;
  std::vector<size_t> slv_rows;
  if (a.slv_per == "instruction") {
    std::vector<std::string> instructions;
    for (const DatasetSequence& s : data) instructions.push_back(s.task);
    slv_rows = shared_slv_rows(instructions);
  }
  Trainer trainer(model, tokenize(data, tokenizer), options, slv_rows);
  EpochHooks hooks = checkpoint_hooks(trainer);
  hooks.run = [&] {
    const EpochStats s = trainer.run_epoch();
    return Terms{{"total", s.total},
                 {"joint", s.joint},
                 {"image", s.image},
                 {"point", s.point},
                 {"language", s.language},
                 {"grad_norm_median", s.gradient_norm_median},
                 {"grad_norm_max", s.gradient_norm_max}};
  };
  const Outcome outcome = train_epochs(a.schedule, hooks);
  // Serving must mask images as the data was masked: the options travel in the bundle (none for
  // a dataset prepared elsewhere, which leaves the defaults).
  nlohmann::json masks = nlohmann::json::object();
  if (stamp.is_object()) masks = mask_options_json(parse_mask_options(stamp.at("mask_options")));
  ErOptions er = a.er;
  if (a.er_starts == "tasks") er.starts = task_mean_slvs(data, trainer.sequence_slvs());
  const BundleInfo info{config, normalisation, er, masks,
                        model_card(a, common, config, normalisation, data, outcome)};
  const std::string out = (fs::path(a.schedule.out) / kBundleDir).string();
  save_bundle(out, model, tokenizer, info, a.dtype == "f16" ? DType::F16 : DType::F32);
  const std::string slvs = training_slvs_json(a.data, data, trainer.sequence_slvs()).dump(1) + "\n";
  write_file_bytes((fs::path(out) / kTrainingSlvsFile).string(), slvs.data(), slvs.size());
  std::cerr << "wrote the model bundle " << out << "\n";
}

}  // namespace slv::tools
