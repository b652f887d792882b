#!/bin/sh
# The default model from nothing: the demonstrations (slv-sim collect), the paraphrase corpus, the
# prepared dataset, the tokenizer, the RWKV pretraining, then SATrRNN and the SLVs with the RWKV
# frozen, then Table II through slv-server (slv-sim eval); the bundle goes to models/default/ with
# its card.md, which ends with the evaluation's table.
#
#   scripts/train-default.sh            the default recipe (fits a 2-core machine)
#   scripts/train-default.sh --paper    the paper's 5000 joint epochs
#
# Every stage that is done is skipped, and an interrupted training resumes from its checkpoint
# (bit-exact), so running the script again after a stop carries on. Work goes to $WORK
# (default data/pipeline); THREADS (default 2) and SEED (default 0) are passed to the tools;
# EVAL_EPISODES (default 20 per cell) and EVAL_PORT (default 8190) set the evaluation; LM_TEXT
# (instructions, the default, or wordnet) is the language model's pretraining text; DEMO_TEST_SHARE,
# DEMO_TARGET_NOISE, NOISE_WORDS, MASK_OWN_CUBE_ONLY and JOINT_MAX_GRADIENT_NORM set the five
# levers below (the first four off by default, the gradient bound on), for measuring a recipe
# through the pipeline before it becomes the default (the card records them).
# Needs the Release build (scripts/check.sh --fast, or cmake --build build).
set -eu
cd "$(dirname "$0")/.."

work=${WORK:-data/pipeline}
threads=${THREADS:-2}
seed=${SEED:-0}
sim=build/sim_client/slv-sim
train="build/model/slv-train --threads $threads --seed $seed"

# The recipe. The language model's text: the training paraphrases alone (instructions), 4 epochs,
# since its training loss reaches its plateau near 1.0 by then (the held-out perplexity only rises:
# 88.7, 141, 208, 236 at epochs 1-4). LM_TEXT=wordnet adds general English from WordNet 3.0
# (scripts/wordnet-text.sh, 1.7 million words, among them the held-out paraphrases' words that the
# 44 of the training paraphrases lack) with the paraphrases repeated 20 times, a tokenizer of 1024
# tokens over both and batches of similar length: after one epoch (12 min; 27 min with random
# batches) the held-out perplexity was 22.3 per token at 12.0 tokens per sentence, against 236 at
# 13.6: 37 nats per sentence against 74. With it and a language weight of 1, Table II had 16 of 120
# episodes done with ER and 13 without (the first default: 14 and 7, both before the simulator's
# gripper loop), but the regression read the paper's own "Lift the blue cube" as Stack, and the
# paper's Lift sentences right in 21 of 40 layouts (the first default: 40), so it is not the
# default (docs/tuning.md).
lm_text=${LM_TEXT:-instructions}
case "$lm_text" in
  instructions)
    vocab=512
    lm_epochs=4
    lm_batches=""
    ;;
  wordnet)
    vocab=1024
    lm_epochs=1
    lm_batches="--length-jitter 2"
    ;;
  *)
    echo "train-default: LM_TEXT is instructions or wordnet, not $lm_text" >&2
    exit 2
    ;;
esac
lm_layers=4
lm_width=128
# Copies of the sentences with made-up words (slv-train lm and joint --noise-words), so that a
# word the language model has never seen stops steering the regression (model/text/noise_words.h):
# the share of such copies in the language model's text and among each sequence's sentences.
noise_words=${NOISE_WORDS:-0}
# Batches of 2 give 20 updates per epoch of 40 demonstrations where 8 gave 5. After 3 epochs the
# joint loss was 0.027 (batches of 8: 0.140, and 0.027 only after about 13 epochs; batches of 1:
# 0.024), since short batches pad less (docs/tuning.md). At a constant rate the joint loss of
# the paper's teacher forcing fell only to 0.0016 by epoch 100; ten epochs at a tenth of the rate
# halved it, so the recipe ends at a tenth.
# The demonstrations: each of the dataset's 40 arrangements three times (the paper's 10 Lift, 10
# Roll and 20 Stack, times three), with other named cubes each time; case 1's arrangements stay
# held out. With 40, the motion did not follow the named cube's depth (a slope of the hand's x on
# the cube's between -0.42 and 0.20 in every finished run); with 120 in the windowed loop below it
# did (0.31 / 0.35 at epoch 100), since the same place then asks for other reaches. An epoch is 60
# updates, 35 s on the 2-vCPU AVX-512 VM with nothing else running (40 s before a batch's two
# sequences ran on the two cores at once): 200 epochs, x0.1 after 75, about 2 h.
demo_lift=30
demo_roll=30
demo_stack=60
# The share of each task's demonstrations at random test-range places instead of the training
# positions (slv-sim collect --test-share); 0 keeps the paper's kind of dataset.
# The levers (this, DEMO_TARGET_NOISE, NOISE_WORDS, MASK_OWN_CUBE_ONLY) stay off, and
# JOINT_MAX_GRADIENT_NORM is on (below). Measured before the bound, against the default of the
# time (22 of Table II's 120 episodes without ER and 36 with it, joint loss 0.0007 at epoch 200):
# a run with this, NOISE_WORDS and the masks (1/3, 0.3, 1) read 81 of the 120 held-out
# instructions right where that default read 55, but did 19 episodes without ER and 8 with it,
# its joint loss 0.0024 (docs/tuning.md). MASK_OWN_CUBE_ONLY=1 alone did 6 and 9 (joint loss
# 0.0020), but the unclipped recipe on another random draw did 16 and 15 (0.0016), so one run
# per lever is not conclusive.
demo_test_share=${DEMO_TEST_SHARE:-0}
# Noise on the expert's arm targets while recording (slv-sim collect --target-noise, rad): the
# demonstrations then also show the way back to the plan from poses beside it. At 0.01 the arm
# is up to 0.036 off the noiseless path (normalised units), with 4 retries for 18 demonstrations;
# at 0.02 8 of 14 Stack attempts failed (docs/simulator.md).
demo_target_noise=${DEMO_TARGET_NOISE:-0}
# 1 prepares the images with each encoder shown only its own cube (slv-train prepare
# --own-cube-only): a Stack's hidden base then leaves (i-c) empty instead of showing it the carried
# cube, whose points would meet the base's as if it were stacked (docs/perception.md).
mask_own_cube_only=${MASK_OWN_CUBE_ONLY:-0}
joint_epochs=200
joint_batch=2
joint_lr=0.001
joint_lr_milestone=75
# Measured with an SLV per demonstration (the first default): each SLV got one update per epoch
# (a weight one per batch), and RAdam moves a value by about the learning rate per update, so at
# 0.001 the SLVs were all within 0.01 of zero after 20 epochs and the motion learned to do
# without them. Ten times the rate let them spread in 160 epochs about as far as in 1600 at one
# rate (the paper trains 5000). An instruction's SLV, shared by its sequences, gets more.
joint_slv_lr_scale=10
# An SLV per demonstration, as the paper (sequence), or one per instruction (instruction): the
# sequences of one instruction share its SLV, so the regression, which has only the instruction,
# looks for one point per instruction and the motion cannot lean on a sequence's own SLV.
joint_slv_per=instruction
# Gamma, the language loss's weight: the paper's 0.1 (see LM_TEXT above for 1).
joint_language_weight=0.1
# The noise on the inputs (std, in the normalised units of [0.1, 0.9]): SARNN's first 0.02 for both.
joint_image_noise=0.02
joint_joint_noise=0.02
# The share of the model's own previous prediction in each step's input joints: 0 is the paper's
# teacher forcing, under which the motion can follow the recorded path once the arm moves and
# need not read the cube; 1 trains the closed loop the simulator runs.
joint_joint_feedback=1
# With feedback, every this-many-th step is fed the recorded joints again (0: never): errors
# compound over 10 steps only, which fits tighter than the full loop (docs/tuning.md).
joint_joint_feedback_reset=10
# Each step's gradient scaled down to this norm when longer (slv-train joint --max-gradient-norm;
# 0: off, as the paper). A loss jump of the unclipped recipe was one step of norm 3.93 against a
# median of 0.1. Over a whole run on the same inputs the bound cut most steps of epochs 1-2 and a
# few later ones, and the joint loss at epoch 200 was 0.00026 where two unclipped draws ended at
# 0.0007 and 0.0016; Table II without ER 32 of 120 where they did 22 and 16 (docs/tuning.md).
joint_max_gradient_norm=${JOINT_MAX_GRADIENT_NORM:-0.5}
# The bundle's serving defaults for the error regression (slv-server uses them unless a request
# says otherwise). On seed 1's episodes (5 per cell, docs/tuning.md) 0.2 read the task right in
# 30 of 30 with the paper's wording ("Roll the red cube") and 15 of 30 held-out paraphrases; 0.05
# read 25 and 17, 0.1 28 and 15. The card's table is seed 0's, so the choice is not fitted to it.
er_iterations=10
er_lr=0.2
# The paper's regression: from zero, every token counted. Two options beyond it, from zero and
# each task's mean training SLV (--er-starts tasks) with each token's loss capped at 6 nats,
# read the task right in 82 of seed 1's 120 held-out instructions where the paper's read 52 on
# the paraphrases' model, but Table II's episodes of the first default succeeded less often with
# them (7 of 120 with ER, against 14): the decoded instruction and the motion disagreed about the
# SLV. At epoch 90 of the WordNet model's run they read 54-56 where the paper's read 54. On the
# model with the gradient bound (seed 1's episodes) they read 80 where the paper's read 64, and
# did 29 episodes with ER against 32 (docs/tuning.md).
er_starts=zero
er_token_loss_cap=0
eval_episodes=${EVAL_EPISODES:-20}
eval_port=${EVAL_PORT:-8190}
if [ "${1:-}" = "--paper" ]; then
  joint_epochs=5000
  joint_lr_milestone=0  # one learning rate throughout, and for all, as in the paper
  joint_slv_lr_scale=1
  # The paper's data and teacher forcing, an SLV per demonstration.
  demo_lift=10
  demo_roll=10
  demo_stack=20
  demo_test_share=0
  demo_target_noise=0
  joint_max_gradient_norm=0
  mask_own_cube_only=0
  noise_words=0
  joint_joint_feedback=0
  joint_joint_feedback_reset=0
  joint_slv_per=sequence
  work=${WORK:-data/pipeline-paper}
fi

case "$mask_own_cube_only" in
  0 | 1) ;;
  *)
    echo "train-default: MASK_OWN_CUBE_ONLY is 0 or 1, not $mask_own_cube_only" >&2
    exit 2
    ;;
esac
for tool in $sim build/model/slv-train; do
  if [ ! -x "$tool" ]; then
    echo "train-default: $tool is missing; build first (cmake --build build)" >&2
    exit 1
  fi
done
mkdir -p "$work"
# The levers shape stages that are skipped once done, so a folder keeps the ones it was made with.
levers="test-range share $demo_test_share, made-up words $noise_words, own cube only $mask_own_cube_only"
# Named only when set, so that folders made before these two levers existed still resume.
[ "$demo_target_noise" = 0 ] || levers="$levers, target noise $demo_target_noise"
[ "$joint_max_gradient_norm" = 0 ] || levers="$levers, gradient norm bound $joint_max_gradient_norm"
if [ -f "$work/levers" ] && [ "$(cat "$work/levers")" != "$levers" ]; then
  echo "train-default: $work was made with $(cat "$work/levers"), not $levers; use another WORK" >&2
  exit 2
fi
echo "$levers" > "$work/levers"
started=$(date +%s)

stage() { echo "== $*"; }

stage "demonstrations ($work/demonstrations)"
if [ ! -f "$work/demonstrations/manifest.json" ]; then
  $sim collect --seed "$seed" --lift $demo_lift --roll $demo_roll --stack $demo_stack \
    --test-share "$demo_test_share" --target-noise "$demo_target_noise" --out "$work/demonstrations"
fi

stage "paraphrase corpus ($work/corpus)"
if [ ! -f "$work/corpus/test.txt" ]; then
  $train corpus --out "$work/corpus"
fi

stage "prepared dataset ($work/prepared)"
own_cube_flag=""
[ "$mask_own_cube_only" = 1 ] && own_cube_flag=--own-cube-only
$train prepare --demonstrations "$work/demonstrations" --out "$work/prepared" $own_cube_flag

lm_corpus="$work/corpus/train.txt"
if [ "$lm_text" = wordnet ]; then
  stage "general text ($work/general.txt)"
  if [ ! -f "$work/general.txt" ]; then scripts/wordnet-text.sh "$work/general.txt"; fi
  if [ ! -f "$work/corpus-x20.txt" ]; then
    for _ in $(seq 20); do cat "$work/corpus/train.txt"; done > "$work/corpus-x20.txt"
  fi
  lm_corpus="$work/corpus-x20.txt $work/general.txt"
fi

stage "tokenizer ($work/tokenizer.json)"
if [ ! -f "$work/tokenizer.json" ]; then
  # shellcheck disable=SC2086
  $train tokenizer --corpus $lm_corpus --vocab $vocab --out "$work/tokenizer.json"
fi

# A stage resumes from its checkpoint if it has one; a finished stage is not run again.
resume_flag() {
  if [ -f "$1/checkpoint.safetensors" ]; then echo "--resume"; fi
}

stage "language model pretraining ($work/lm, $lm_epochs epochs)"
if [ ! -f "$work/lm/rwkv.safetensors" ]; then
  # shellcheck disable=SC2046,SC2086
  $train lm --tokenizer "$work/tokenizer.json" --corpus $lm_corpus $lm_batches \
    --test "$work/corpus/test.txt" --layers $lm_layers --width $lm_width \
    --noise-words "$noise_words" --epochs $lm_epochs --out "$work/lm" $(resume_flag "$work/lm")
fi

# Run even when done: resumed at its last epoch it trains nothing and only writes the bundle again,
# so a change of the serving defaults (er_*) takes effect without training.
stage "joint training ($work/joint, $joint_epochs epochs)"
# The commit of each run that has epochs left, with its start, for the card: a resumed training
# may span several (`--dirty` marks a tree with changes; the log's wall_clock dates the epochs).
commit() { git describe --always --dirty --abbrev=12 2>/dev/null || echo unknown; }
# The log can run ahead of the checkpoint (a stop between the two writes, and the resumed run
# trains those epochs again), but the bundle is written only when the last epoch is done.
last_epoch=0
if [ -s "$work/joint/log.jsonl" ]; then
  last_epoch=$(tail -n 1 "$work/joint/log.jsonl" | jq .epoch)
fi
if [ ! -f "$work/joint/bundle/model.safetensors" ] || [ "$last_epoch" -lt "$joint_epochs" ]; then
  echo "\`$(commit)\` from $(date -u +%Y-%m-%dT%H:%MZ)" >> "$work/joint-runs"
fi
# shellcheck disable=SC2046
$train joint --data "$work/prepared" --tokenizer "$work/tokenizer.json" \
  --rwkv "$work/lm/rwkv.safetensors" --batch $joint_batch --lr $joint_lr \
  --lr-milestone $joint_lr_milestone --slv-lr-scale $joint_slv_lr_scale \
  --language-weight $joint_language_weight \
  --image-noise $joint_image_noise --joint-noise $joint_joint_noise \
  --joint-feedback $joint_joint_feedback --joint-feedback-reset $joint_joint_feedback_reset \
  --max-gradient-norm "$joint_max_gradient_norm" \
  --slv-per $joint_slv_per --noise-words "$noise_words" \
  --er-iterations $er_iterations --er-lr $er_lr --er-starts $er_starts \
  --er-token-loss-cap $er_token_loss_cap \
  --epochs $joint_epochs --checkpoint-every 10 --out "$work/joint" $(resume_flag "$work/joint")

# Table II through the server, for the card (slv-sim eval; --resume keeps what an interrupted
# evaluation of the same model finished).
stage "evaluation ($work/eval, $eval_episodes episodes per cell)"
# Results of another bundle (other weights or serving defaults) are not kept.
if ! cmp -s "$work/joint/bundle/config.json" "$work/eval/config.json"; then rm -rf "$work/eval"; fi
mkdir -p "$work/eval"
cp "$work/joint/bundle/config.json" "$work/eval/config.json"
server_log="$work/eval-server.log"
build/server/slv-server --model "$work/joint/bundle" --port "$eval_port" --threads "$threads" \
  >"$server_log" 2>&1 &
server_pid=$!
trap 'kill $server_pid 2>/dev/null || true' EXIT
ready=0
for _ in $(seq 1 300); do
  if curl -sf "http://127.0.0.1:$eval_port/v2/health/ready" >/dev/null; then ready=1; break; fi
  sleep 0.2
done
if [ $ready != 1 ]; then
  echo "train-default: the server did not get ready (see $server_log)" >&2
  exit 1
fi
$sim eval --server "http://127.0.0.1:$eval_port" --out "$work/eval" --episodes "$eval_episodes" \
  --resume
kill $server_pid
wait $server_pid || true
trap - EXIT

stage "models/default"
mkdir -p models
rm -rf models/default.new
cp -r "$work/joint/bundle" models/default.new
{
  echo
  echo "## Pipeline"
  echo
  echo "- written by \`scripts/train-default.sh${1:+ $1}\` at commit \`$(commit)\`"
  if [ -f "$work/joint-runs" ]; then
    echo "- joint training run at $(paste -sd, "$work/joint-runs" | sed 's/,/, /g')"
  fi
  echo "- demonstrations: content sha256 \`$(jq -r .content_sha256 "$work/demonstrations/manifest.json")\`, test-range share $demo_test_share"
  if [ "$demo_target_noise" != 0 ]; then
    echo "- the expert's arm targets recorded with noise of $demo_target_noise rad (collect --target-noise)"
  fi
  if [ "$mask_own_cube_only" = 1 ]; then
    echo "- masks: each encoder shown only its own cube (prepare --own-cube-only)"
  fi
  echo "- tokenizer: $(jq .rwkv.vocab "$work/joint/bundle/config.json") tokens with the end of text (at most $vocab); RWKV: $lm_layers layers, width $lm_width, $lm_epochs epochs on $lm_text text, pseudo-word share $noise_words"
  echo "- this run of the script: $(( $(date +%s) - started )) s (stages done before it are not counted)"
  echo
  echo "## Evaluation (\`slv-sim eval --episodes $eval_episodes\`, seed 0)"
  echo
  sed 's/^## /### /' "$work/eval/table.md"
} >> models/default.new/card.md
rm -rf models/default
mv models/default.new models/default
echo "wrote models/default"
