// slv-train: the training pipeline on the command line (DESIGN §4.5, §4.6, §4.9).
//
//   corpus     write the paraphrase corpus (training sentences) and the held-out sentences
//   prepare    turn recorded demonstrations into a prepared dataset with masks
//   tokenizer  train the byte-level BPE vocabulary on text files
//   lm         pretrain the RWKV on text files (it is frozen afterwards)
//   joint      train SATrRNN, the SLV connectors and one SLV per sequence on a prepared dataset,
//              then write the model bundle
//   info       list a model's parameters
//
// Every failure ends with a one-line message on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bundle/bundle.h"
#include "io/files.h"
#include "io/sha256.h"
#include "rwkv/checkpoint.h"
#include "text/noise_words.h"
#include "text/paraphrase.h"
#include "tools/data_commands.h"
#include "tools/epochs.h"
#include "train/dataset.h"
#include "train/lm_trainer.h"

namespace slv::tools {
namespace {

namespace fs = std::filesystem;

constexpr char kRwkvFile[] = "rwkv.safetensors";
constexpr char kBundleDir[] = "bundle";
constexpr char kTrainingSlvsFile[] = "training_slvs.json";
constexpr char kNoiseWordsHelp[] =
    "Adds copies of the sentences with made-up words (a word replaced or one or two inserted) to "
    "make this share of them, so that unknown words stop steering the regression (0: none)";

struct Common {
  int threads = std::max(1u, std::thread::hardware_concurrency());
  uint64_t seed = 0;
};

struct TokenizerArgs {
  std::vector<std::string> corpus;
  int vocab = RwkvConfig().vocab;
  std::string out = "tokenizer.json";
};

struct LmArgs {
  std::string tokenizer = "tokenizer.json";
  std::vector<std::string> corpus;
  std::string test;
  RwkvConfig rwkv;         // the vocabulary is the tokenizer's
  LmOptions options;       // the seed is --seed
  double noise_words = 0;  // the share of pseudo-word copies in the text (text/noise_words.h)
  Schedule schedule{"lm", 10, 1, false};
};

struct JointArgs {
  std::string data;
  std::string tokenizer = "tokenizer.json";
  std::string rwkv = std::string("lm/") + kRwkvFile;
  TrainOptions options;  // the seed is --seed
  LossWeights weights;   // alpha, beta, gamma of the training loss (the paper's by default)
  // Only for a dataset prepared elsewhere: `prepare` records its own bounds
  // (dataset_normalisation).
  std::vector<float> joint_min, joint_max;
  std::string dtype = "f32";
  ErOptions er;  // the bundle's defaults for serving
  // Where the served regression starts: "zero" (the paper) or "tasks" (zero and each task's mean
  // training SLV, ErOptions::starts).
  std::string er_starts = "zero";
  // "sequence": an SLV per training sequence (the paper); "instruction": the sequences of one
  // instruction (DatasetSequence::task, the same task and cubes) share one.
  std::string slv_per = "sequence";
  double noise_words = 0;  // the share of pseudo-word copies among each sequence's sentences
  Schedule schedule{"joint", 100, 10, false};
};

struct InfoArgs {
  std::string bundle;
};

std::string file_sha256(const std::string& path) {
  const std::string bytes = read_file_bytes(path);
  return sha256_hex(bytes);
}

// The non-empty lines of the files, without line ends.
std::vector<std::string> read_lines(const std::vector<std::string>& files) {
  std::vector<std::string> lines;
  for (const std::string& file : files) {
    std::istringstream in(read_file_bytes(file));
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!line.empty()) lines.push_back(line);
    }
  }
  if (lines.empty()) throw std::runtime_error("no text in " + CLI::detail::join(files, ", "));
  return lines;
}

std::vector<std::vector<int>> encode_lines(const Tokenizer& tokenizer,
                                           const std::vector<std::string>& lines) {
  std::vector<std::vector<int>> out;
  for (const std::string& line : lines) out.push_back(tokenizer.encode(line));
  return out;
}

// The checkpoint side of the epoch loop, alike for Trainer and LmTrainer.
template <typename T>
EpochHooks checkpoint_hooks(T& trainer) {
  EpochHooks hooks;
  hooks.load = [&trainer](const std::string& path) {
    trainer.load_checkpoint(path);
    return trainer.epochs_done();
  };
  hooks.save = [&trainer](const std::string& path) { trainer.save_checkpoint(path); };
  return hooks;
}

void run_tokenizer(const TokenizerArgs& a) {
  const Tokenizer tokenizer = Tokenizer::train(read_lines(a.corpus), a.vocab, {"<|endoftext|>"});
  tokenizer.save(a.out);
  std::cerr << "wrote " << a.out << " (" << tokenizer.vocab_size() << " tokens)\n";
}

void run_lm(const LmArgs& a, const Common& common) {
  const Tokenizer tokenizer = Tokenizer::load(a.tokenizer);
  std::vector<std::vector<int>> test;
  if (!a.test.empty()) test = encode_lines(tokenizer, read_lines({a.test}));
  ParameterStore store;
  Rng rng(common.seed);
  RwkvConfig config = a.rwkv;
  config.vocab = tokenizer.vocab_size();
  const Rwkv rwkv(store, config, rng);
  LmOptions options = a.options;
  options.seed = common.seed;
  const std::vector<std::string> text =
      with_noisy_copies(read_lines(a.corpus), a.noise_words, common.seed);
  LmTrainer trainer(store, rwkv, encode_lines(tokenizer, text), options);
  EpochHooks hooks = checkpoint_hooks(trainer);
  hooks.run = [&] {
    Terms terms{{"loss", trainer.run_epoch()}};
    if (!test.empty()) terms.emplace_back("test_perplexity", perplexity(rwkv, test));
    return terms;
  };
  train_epochs(a.schedule, hooks);
  const SafetensorsFile file = rwkv_checkpoint_file(store, rwkv, RwkvCheckpoint::Naming::BlinkDL);
  const std::string out = (fs::path(a.schedule.out) / kRwkvFile).string();
  save_safetensors(out, file.tensors, file.metadata, DType::F32);
  std::cerr << "wrote " << out << "\n";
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
  card << "\n- loss weights: joint " << config.weights.joint << ", image and points "
       << config.weights.sensory << ", language " << config.weights.language
       << "\n- batches of similar length, jitter " << a.options.length_jitter << " frames\n- seed "
       << common.seed << ", threads " << common.threads
       << "\n- wall time of the epochs: " << std::fixed << std::setprecision(1) << outcome.seconds
       << std::defaultfloat << std::setprecision(6)
       << " s\n- error regression defaults: " << a.er.iterations << " iterations, learning rate "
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
                 {"language", s.language}};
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

// Every parameter with its shape and count, grouped by the first two parts of its name
// ("satrrnn.image_encoder"), then the totals of each model part and of all.
void run_info(const InfoArgs& a) {
  std::unique_ptr<JointModel> model;
  if (a.bundle.empty()) {
    Rng rng(0);
    model = std::make_unique<JointModel>(JointConfig{}, rng);
    std::cout << "default JointConfig (no --bundle given)\n\n";
  } else {
    model = load_bundle(a.bundle).model;
    std::cout << "bundle " << a.bundle << "\n\n";
  }
  const std::vector<Parameter*> params = model->parameters().all();
  size_t width = 0;
  for (const Parameter* p : params) width = std::max(width, p->name().size());
  // "satrrnn.image_encoder.0.weight" -> "satrrnn.image_encoder"
  const auto group_of = [](const std::string& name) {
    return name.substr(0, name.find('.', name.find('.') + 1));
  };
  const auto row = [&](const std::string& label, const std::string& shape, Index count) {
    std::cout << std::left << std::setw(int(width) + 2) << label << std::setw(18) << shape
              << std::right << std::setw(10) << count << "\n";
  };
  std::string group;
  std::vector<std::string> parts;  // "satrrnn", "rwkv", "slv"
  for (const Parameter* p : params) {
    if (group_of(p->name()) != group) {
      group = group_of(p->name());
      row(group, "", model->parameters().count(group + "."));
    }
    row("  " + p->name(), to_string(p->value().shape), p->value().numel());
    const std::string part = p->name().substr(0, p->name().find('.'));
    if (std::find(parts.begin(), parts.end(), part) == parts.end()) parts.push_back(part);
  }
  std::cout << "\n";
  for (const std::string& part : parts) {
    row(part + " total", "", model->parameters().count(part + "."));
  }
  row("total", "", model->parameters().count());
}

CLI::App* add_schedule(CLI::App* app, Schedule& s) {
  app->add_option("--epochs", s.epochs, "Epochs to train in all (a resumed run continues to it)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--checkpoint-every", s.checkpoint_every,
                  "Write OUT/checkpoint.safetensors every K epochs (and after the last)")
      ->check(CLI::PositiveNumber);
  app->add_option("--out", s.out, "Output folder (created if needed)");
  app->add_flag("--resume", s.resume,
                "Continue from OUT/checkpoint.safetensors; bit-exact with the same data, seed "
                "and threads");
  return app;
}

}  // namespace
}  // namespace slv::tools

int main(int argc, char** argv) {
  using namespace slv::tools;
  slv::retain_freed_memory();

  CLI::App app{
      "Trains the slv model: corpus, prepare -> tokenizer -> lm -> joint; info lists a model's "
      "parameters."};
  app.option_defaults()->always_capture_default();
  app.require_subcommand(1);
  app.fallthrough();  // --threads and --seed may also follow the subcommand
  app.footer("Each subcommand has its own --help. --threads and --seed may also follow it.\n");
  Common common;
  app.add_option("--threads", common.threads, "Compute threads")->check(CLI::PositiveNumber);
  app.add_option("--seed", common.seed, "Seed of initialisation, shuffling and noise");

  CorpusArgs corpus_args;
  CLI::App* corpus = app.add_subcommand(
      "corpus", "Write the paraphrase corpus: OUT/train.txt and the held-out OUT/test.txt");
  corpus->add_option("--out", corpus_args.out, "Output folder");

  PrepareArgs prepare_args;
  CLI::App* prepare = app.add_subcommand(
      "prepare", "Turn recorded demonstrations (slv-sim collect) into a prepared dataset");
  prepare
      ->add_option("--demonstrations", prepare_args.demonstrations,
                   "Folder written by slv-sim collect")
      ->check(CLI::ExistingDirectory);
  prepare->add_option("--out", prepare_args.out, "Prepared dataset folder");
  prepare->add_flag("--force", prepare_args.force, "Prepare again even if OUT is up to date");

  TokenizerArgs tok;
  CLI::App* tokenizer = app.add_subcommand(
      "tokenizer", "Train a byte-level BPE vocabulary (<|endoftext|> = id 0) on text lines");
  tokenizer->add_option("--corpus", tok.corpus, "Text files, one sentence per line")
      ->required()
      ->check(CLI::ExistingFile);
  tokenizer->add_option("--vocab", tok.vocab, "Vocabulary size")->check(CLI::Range(257, 1 << 20));
  tokenizer->add_option("--out", tok.out, "tokenizer.json to write");

  LmArgs lm_args;
  CLI::App* lm = app.add_subcommand("lm", "Pretrain the RWKV language model on text lines");
  lm->add_option("--tokenizer", lm_args.tokenizer, "tokenizer.json")->check(CLI::ExistingFile);
  lm->add_option("--corpus", lm_args.corpus, "Training text files, one sentence per line")
      ->required()
      ->check(CLI::ExistingFile);
  lm->add_option("--test", lm_args.test, "Held-out text file: its perplexity is reported per epoch")
      ->check(CLI::ExistingFile);
  lm->add_option("--layers", lm_args.rwkv.n_layer, "RWKV blocks")->check(CLI::PositiveNumber);
  lm->add_option("--width", lm_args.rwkv.n_embd, "RWKV embedding width")
      ->check(CLI::PositiveNumber);
  lm->add_option("--batch", lm_args.options.batch_size, "Sentences per step")
      ->check(CLI::PositiveNumber);
  lm->add_option("--lr", lm_args.options.learning_rate, "RAdam learning rate")
      ->check(CLI::PositiveNumber);
  lm->add_option("--length-jitter", lm_args.options.length_jitter,
                 "Batches group sentences of similar length, up to this many tokens apart "
                 "(none given: random batches)")
      ->check(CLI::NonNegativeNumber);
  lm->add_option("--noise-words", lm_args.noise_words, kNoiseWordsHelp)
      ->check(CLI::Range(0.0, 0.9));
  add_schedule(lm, lm_args.schedule)
      ->footer("Writes OUT/rwkv.safetensors, OUT/log.jsonl and OUT/checkpoint.safetensors.\n");

  JointArgs joint_args;
  CLI::App* joint = app.add_subcommand(
      "joint", "Train SATrRNN and the SLVs with the frozen RWKV on a prepared dataset");
  joint->add_option("--data", joint_args.data, "Prepared dataset folder (manifest.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  joint->add_option("--tokenizer", joint_args.tokenizer, "tokenizer.json")
      ->check(CLI::ExistingFile);
  joint->add_option("--rwkv", joint_args.rwkv, "Pretrained RWKV (from `lm`)")
      ->check(CLI::ExistingFile);
  slv::TrainOptions& train = joint_args.options;
  joint->add_option("--batch", train.batch_size, "Sequences per step")->check(CLI::PositiveNumber);
  joint->add_option("--lr", train.learning_rate, "RAdam learning rate")->check(CLI::PositiveNumber);
  joint
      ->add_option("--lr-milestone", train.lr_milestone,
                   "Epochs after this one train at --lr times --lr-gamma (0: one rate)")
      ->check(CLI::NonNegativeNumber);
  joint->add_option("--lr-gamma", train.lr_gamma, "The factor after --lr-milestone")
      ->check(CLI::PositiveNumber);
  joint
      ->add_option("--slv-lr-scale", train.slv_learning_rate_scale,
                   "The SLVs' learning rate as a multiple of --lr")
      ->check(CLI::PositiveNumber);
  joint
      ->add_option("--language-weight", joint_args.weights.language,
                   "Gamma: the weight of the language loss in the training loss (the paper's 0.1)")
      ->check(CLI::NonNegativeNumber);
  joint->add_option("--image-noise", train.image_noise, "Std of the noise on input images")
      ->check(CLI::NonNegativeNumber);
  joint
      ->add_option("--joint-noise", train.joint_noise,
                   "Std of the noise on normalised input joints")
      ->check(CLI::NonNegativeNumber);
  joint
      ->add_option("--joint-feedback", train.joint_feedback,
                   "The share of the model's own prediction in each step's input joints (0: "
                   "teacher forcing, as the paper; 1: the closed loop of control)")
      ->check(CLI::Range(0.0, 1.0));
  joint
      ->add_option("--joint-feedback-reset", train.joint_feedback_reset,
                   "With --joint-feedback, every this-many-th step is fed the recorded joints "
                   "again: the loop runs closed over windows of this many steps (0: never)")
      ->check(CLI::NonNegativeNumber);
  joint
      ->add_option("--length-jitter", train.length_jitter,
                   "Batches group sequences of similar length, up to this many frames apart")
      ->check(CLI::NonNegativeNumber);
  joint->add_option("--joint-min", joint_args.joint_min,
                    "Per-joint lower bounds a dataset prepared elsewhere was normalised with, "
                    "kept in the bundle (`prepare` records its own)");
  joint->add_option("--joint-max", joint_args.joint_max, "Per-joint upper bounds, likewise");
  joint
      ->add_option("--er-iterations", joint_args.er.iterations,
                   "The bundle's default error regression iterations")
      ->check(CLI::Range(0, 100));
  joint
      ->add_option("--er-lr", joint_args.er.learning_rate,
                   "The bundle's default error regression learning rate")
      ->check(CLI::Range(0.0, 1.0));
  joint
      ->add_option("--er-token-loss-cap", joint_args.er.token_loss_cap,
                   "The bundle's cap on each token's cross-entropy in the error regression (0: "
                   "none, as the paper)")
      ->check(CLI::Range(0.0, 1000.0));
  joint
      ->add_option("--er-starts", joint_args.er_starts,
                   "Where the bundle's error regression starts: zero (the paper) or tasks (also "
                   "from each task's mean training SLV, keeping the run with the lowest loss)")
      ->check(CLI::IsMember({"zero", "tasks"}));
  joint
      ->add_option("--slv-per", joint_args.slv_per,
                   "An SLV per training sequence (the paper) or per instruction (the sequences of "
                   "the same task and cubes share one, so the motion cannot keep a sequence's "
                   "layout in it)")
      ->check(CLI::IsMember({"sequence", "instruction"}));
  joint->add_option("--noise-words", joint_args.noise_words, kNoiseWordsHelp)
      ->check(CLI::Range(0.0, 0.9));
  joint->add_option("--dtype", joint_args.dtype, "Weights of the bundle")
      ->check(CLI::IsMember({"f32", "f16"}));
  add_schedule(joint, joint_args.schedule)
      ->footer("Writes OUT/bundle/, OUT/log.jsonl and OUT/checkpoint.safetensors.\n");

  InfoArgs info_args;
  CLI::App* info = app.add_subcommand(
      "info", "List every parameter with its shape and count, grouped by block, and the totals");
  info->add_option("--bundle", info_args.bundle, "Model bundle folder; none: the default model")
      ->check(CLI::ExistingDirectory);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << "slv-train: error: " << e.what() << " (see --help)\n";
    return 1;
  }
  try {
    slv::set_num_threads(common.threads);
    if (*corpus) run_corpus(corpus_args);
    if (*prepare) run_prepare(prepare_args);
    if (*tokenizer) run_tokenizer(tok);
    if (*lm) run_lm(lm_args, common);
    if (*joint) run_joint(joint_args, common);
    if (*info) run_info(info_args);
  } catch (const std::exception& e) {
    std::cerr << "slv-train: error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "slv-train: error: an unknown exception\n";
    return 1;
  }
  return 0;
}
