#!/usr/bin/env bash
# The capacity study of RESULTS.md ("Capacity at equal compute"): networks between the tiny
# one and the paper's, each trained on the randomized stream (configs/demo.yaml with render
# ahead, synth.stream_reuse 4) for the same wall-clock budget on this machine, then evaluated
# on data it never saw (bbc eval --transfer: held-out rooms, the unseen world, the real frames
# — the choice is made on the first two only). Each variant's epochs come from its own
# measured speed (a 48-step calibration run), so that every run's cosine schedule ends at the
# budget.
# Usage: bash scripts/capacity.sh [OUT=out/capacity] [MINUTES=20]   (finished runs are kept)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/capacity}"
minutes="${2:-20}"
real="${REAL_FRAMES:-../shared/real-frames}"
bbc="${BBC:-./build/tools/bbc} --quiet"
mkdir -p "$out"
[ -d "$out/unseen" ] || $bbc synth --world unseen --format tum --scenes 2 --frames 60 --seed 101 \
  --set synth.format_scale=0.5 --out "$out/unseen"
real_flag=()
[ -d "$real" ] && real_flag=(--real-frames "$real")
common=(--config configs/demo.yaml --set synth.stream_reuse=4)
# The variants: name and their net.* overrides.
declare -A nets=(
  [tiny_n4]=""
  [tiny_n8]="--set net.num_bases=8"
  [wide_n4]="--set net.image_stem=16 --set net.encoder_channels=[32,64,128,192] --set net.decoder_channels=[128,64,32,24] --set net.head_channels=24"
  [deep_n4]="--set net.encoder_blocks=[1,2,2,2]"
)
# 1. Every variant's speed first, back to back (on a machine doing nothing else), then 2. the runs.
for name in tiny_n4 tiny_n8 wide_n4 deep_n4; do
  dir="$out/$name"
  mkdir -p "$dir"
  [ -f "$dir/epochs" ] && continue
  rm -rf "$dir/calibration"
  # shellcheck disable=SC2086
  $bbc train "${common[@]}" ${nets[$name]} --max-steps 48 --out "$dir/calibration" > "$dir/calibration.txt" 2>&1
  seconds=$(grep -o '[0-9.]* s (' "$dir/calibration.txt" | tail -1 | cut -d' ' -f1)
  # samples/s over the calibration -> epochs of 360 samples in the budget (at least 5).
  python3 -c "s=float('$seconds'); print(max(5, int($minutes*60*48*8/s/360)))" > "$dir/epochs"
  rm -rf "$dir/calibration"
done
for name in tiny_n4 tiny_n8 wide_n4 deep_n4; do
  dir="$out/$name"
  [ -f "$dir/eval/eval.csv" ] && continue
  epochs=$(cat "$dir/epochs")
  start=$(date +%s)
  # shellcheck disable=SC2086
  $bbc train "${common[@]}" ${nets[$name]} --set train.epochs="$epochs" --out "$dir/train" > "$dir/log.txt" 2>&1 ||
    { echo "capacity: $name failed, see $dir/log.txt" >&2; exit 1; }
  echo "$(( $(date +%s) - start ))" > "$dir/seconds"
  $bbc eval --config configs/demo.yaml --model "$dir/train/checkpoints/best.pt" --transfer --unseen "$out/unseen" \
    "${real_flag[@]}" --out "$dir/eval" >> "$dir/log.txt" 2>&1
done
# The table: per variant, parameters, epochs, seconds, and fast+noise × linear fill per set.
{
  echo "| variant | epochs | seconds | held-out rooms | unseen world | real: tum-desk | real: icl-living-room |"
  echo "|---|---|---|---|---|---|---|"
  for name in tiny_n4 tiny_n8 wide_n4 deep_n4; do
    dir="$out/$name"
    [ -f "$dir/eval/eval.md" ] || continue
    row="| $name | $(cat "$dir/epochs") | $(cat "$dir/seconds")"
    for set in "held-out rooms of the training world" "unseen world" "real: tum-desk" "real: icl-living-room"; do
      row="$row | $(grep -F "| $set | " "$dir/eval/eval.md" | grep "| fast | with |" | head -1 | awk -F'|' '{print $9}' | tr -d ' *')"
    done
    echo "$row |"
  done
} > "$out/table.md"
cat "$out/table.md"
