#!/usr/bin/env bash
# The path from the old demo recipe to the current one, one change at a time (one seed each;
# RESULTS.md "How the recipe was found"), on the demo's world. Every step is the current
# configs/classic.yaml with the changes not yet made undone by --set:
#   before   the old demo: ×0.625 crops 160×128 (evaluated at that scale), 360 steps, the
#            disjoint split, the paper's plain sparse input
#   geometry ×0.5 (crops 160×112, evaluation on 160×120 frames)
#   length   1215 steps instead of 360
#   fill     + the linear fill of the sparse input as a network input
#   no_split without the disjoint split (= the demo's recipe, 1215 instead of 1125 steps)
# and the side branches tried from "fill" and from the demo's recipe.
# Usage: bash scripts/recipe_path.sh [OUT=out/recipe_path]   (≈ 1.5 h on 2 cores)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/recipe_path}"
bbc="${BBC:-./build/tools/bbc} --threads 2 --quiet"
mkdir -p "$out"
[ -d "$out/data" ] || $bbc synth --format nyu-h5 --config configs/classic.yaml --out "$out/data"
common=(--config configs/classic.yaml --set data.path="$out/data")
declare -A step
step[before]="--set augment.resize_height=150 --set augment.crop_height=128 --set train.epochs=8 --set sparse.split=true --set net.input_fill=none"
step[geometry]="--set train.epochs=8 --set sparse.split=true --set net.input_fill=none"
step[length]="--set train.epochs=27 --set sparse.split=true --set net.input_fill=none"
step[fill]="--set train.epochs=27 --set sparse.split=true"
step[no_split]="--set train.epochs=27"
# Side branches.
step[fill_stride32]="${step[fill]} --set net.encoder_blocks=[1,1,1,1,1] --set net.encoder_channels=[24,48,96,128,160] --set net.decoder_channels=[128,96,48,24,16]"
step[fill_bases8]="${step[fill]} --set net.num_bases=8"
step[fill_robust_fit]="${step[fill]} --set fit.robust_iterations=2"
step[fill_l2]="${step[fill]} --set loss.depth_norm=l2"
step[fill_union]="${step[fill]} --set sparse.fit_includes_input=true"
step[demo_fill_basis_add]="--set net.fill_basis=add"
step[demo_fill_basis_scale]="--set net.fill_basis=scale"
names="before geometry length fill no_split fill_stride32 fill_bases8 fill_robust_fit fill_l2 fill_union demo_fill_basis_add demo_fill_basis_scale"
for name in $names; do
  run="$out/$name"
  [ -f "$run/eval/eval.csv" ] && continue
  # shellcheck disable=SC2086
  $bbc train "${common[@]}" ${step[$name]} --out "$run/train"
  # shellcheck disable=SC2086
  $bbc eval "${common[@]}" ${step[$name]} --set data.split=test --model "$run/train/checkpoints/best.pt" --out "$run/eval" > /dev/null
done
{
  echo "| step | fast + noise: RMSE (m) | × linear fill | random, 500 exact: RMSE (m) | × linear fill |"
  echo "|---|---|---|---|---|"
  for name in $names; do
    awk -F, -v name="$name" '
      $1 == "linear fill" { lin[$2 "/" $3] = $6 }
      $1 == "network" { net[$2 "/" $3] = $6 }
      END { printf "| %s | %.4f | %.3f | %.4f | %.3f |\n", name, net["fast/on"], net["fast/on"] / lin["fast/on"],
                   net["random/off"], net["random/off"] / lin["random/off"] }' "$out/$name/eval/eval.csv"
  done
} | tee "$out/table.md"
