// slv-train: the training pipeline on the command line (DESIGN §4.5, §4.6, §4.9).
//
//   corpus     write the paraphrase corpus (training sentences) and the held-out sentences
//   prepare    turn recorded demonstrations into a prepared dataset with masks
//              (both in tools/data_commands.cpp)
//   tokenizer  train the byte-level BPE vocabulary on text files
//   lm         pretrain the RWKV on text files (it is frozen afterwards)
//   joint      train SATrRNN, the SLV connectors and the SLVs (one per sequence or per
//              instruction) on a prepared dataset, then write the model bundle
//              (tools/joint_command.cpp)
//   info       list a model's parameters
//
// Every failure ends with a one-line message on stderr and exit code 1.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bundle/bundle.h"
#include "io/files.h"
#include "rwkv/checkpoint.h"
#include "text/noise_words.h"
#include "tools/data_commands.h"
#include "tools/epochs.h"
#include "tools/joint_command.h"
#include "train/lm_trainer.h"

namespace slv::tools {
namespace {

namespace fs = std::filesystem;

constexpr char kNoiseWordsHelp[] =
    "Adds copies of the sentences with made-up words (a word replaced or one or two inserted) to "
    "make this share of them, so that unknown words stop steering the regression (0: none)";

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

struct InfoArgs {
  std::string bundle;
};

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
  slv::share_one_malloc_arena();  // the joint training's parts allocate on two threads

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
  prepare->add_flag("--own-cube-only", prepare_args.masks.own_cube_only,
                    "For instructions with two colour words, show each encoder only its own cube: "
                    "a cube not seen leaves its mask empty (the bundle keeps the choice)");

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
  joint
      ->add_option("--max-gradient-norm", train.max_gradient_norm,
                   "Each step's gradient is scaled down to this global norm when longer (0: off, "
                   "as the paper)")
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
