#!/usr/bin/env bash
# Pre-train, then fine-tune, as a user with NYUv2 would (RESULTS.md "Fine-tuning the released
# model"): a dataset in our writers' NYUv2 layout (nyu-h5, the sparse-to-dense tree) of the
# classic world (box rooms, one camera: not the randomized world the released model trained
# on), trained with the released recipe's network for the same budget twice: from scratch, and
# from the released checkpoint (train.init). Both evaluated on the dataset's own val split and
# on the real frames (never trained or tuned on).
# Usage: bash scripts/finetune.sh [OUT=out/finetune] [EPOCHS=20]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/finetune}"
epochs="${2:-20}"
real="${REAL_FRAMES:-../shared/real-frames}"
init="${INIT:-models/bbcnet_randomized_checkpoint.pt}"
bbc="${BBC:-./build/tools/bbc} --quiet"
mkdir -p "$out"
[ -d "$out/nyu" ] || $bbc synth --format nyu-h5 --scenes 8 --frames 30 --set synth.domain.enabled=false \
  --set synth.format_scale=0.5 --set synth.seed=77 --out "$out/nyu"
common=(--config configs/demo.yaml --set data.kind=nyu-h5 --set data.path="$out/nyu" --set train.samples_per_epoch=0
        --set train.epochs="$epochs")
for name in scratch finetune; do
  dir="$out/$name"
  [ -f "$dir/eval/eval.md" ] && continue
  rm -rf "$dir"
  extra=()
  [ "$name" = finetune ] && extra=(--set train.init="$init")
  start=$(date +%s)
  $bbc train "${common[@]}" "${extra[@]}" --out "$dir/train" > "$out/$name.log" 2>&1
  echo "train seconds $(( $(date +%s) - start ))" >> "$out/$name.log"
  $bbc eval "${common[@]}" --model "$dir/train/checkpoints/best.pt" --split test --out "$dir/eval" >> "$out/$name.log" 2>&1
  [ -d "$real" ] && $bbc eval --config configs/demo.yaml --model "$dir/train/checkpoints/best.pt" --transfer \
    --real-frames "$real" --out "$dir/transfer" >> "$out/$name.log" 2>&1
done
for name in scratch finetune; do
  echo "== $name"
  grep -E '^\| (fast|random) \| (with|without) \| network' "$out/$name/eval/eval.md" | head -4 || true
done
