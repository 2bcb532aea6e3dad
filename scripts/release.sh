#!/usr/bin/env bash
# The released model (models/README.md): train configs/release.yaml (resumes exactly when
# its run is there), export its best checkpoint to models/, and measure it beside the demo's
# recipe (configs/demo.yaml) on data neither saw: bbc eval --transfer (held-out rooms, the
# unseen world, the real frames) and bbc-slam on two 200-frame unseen-world sequences (rgbd
# and mono). Every figure of the card comes from the files this writes under OUT.
# Usage: bash scripts/release.sh [OUT=out/release]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/release}"
real="${REAL_FRAMES:-../shared/real-frames}"
bbc="${BBC:-./build/tools/bbc}"
bbc_slam="${BBC_SLAM:-./build/tools/bbc-slam}"
mkdir -p "$out"
real_flag=()
[ -d "$real" ] && real_flag=(--real-frames "$real")

# 1. The long run (resumed when interrupted), and the demo's recipe for comparison.
if [ ! -f "$out/train/checkpoints/best.pt" ] || [ ! -f "$out/train.done" ]; then
  if [ -d "$out/train" ]; then
    $bbc train --config configs/release.yaml --resume "$out/train" --out "$out/train" 2>&1 | tail -3
  else
    $bbc train --config configs/release.yaml --out "$out/train" 2>&1 | tail -3
  fi
  touch "$out/train.done"  # beside the run: the run folder is bbc train's
fi
# The demo's recipe: DEMO_RUN names an existing run of configs/demo.yaml, else it is trained here.
demo="${DEMO_RUN:-$out/demo}"
[ -f "$demo/checkpoints/best.pt" ] || $bbc --quiet train --config configs/demo.yaml --out "$demo"

# 2. Export: the released model, and the demo recipe's model for the comparison.
$bbc --quiet export --checkpoint "$out/train/checkpoints/best.pt" --format both --out "$out/export" --overwrite
$bbc --quiet export --checkpoint "$demo/checkpoints/best.pt" --format onnx --out "$out/demo_export" --overwrite
mkdir -p models
cp "$out/export/model.onnx" models/bbcnet_randomized.onnx
cp "$out/train/checkpoints/best.pt" models/bbcnet_randomized_checkpoint.pt  # for train.init (fine-tuning)

# 3. Data neither model saw: the unseen world (two rooms for eval, two 200-frame sequences for SLAM).
[ -d "$out/unseen" ] || $bbc --quiet synth --world unseen --format tum --scenes 2 --frames 60 --seed 101 \
  --set synth.format_scale=0.5 --out "$out/unseen"
[ -d "$out/sequences" ] || $bbc --quiet synth --world unseen --format tum --scenes 2 --frames 200 --seed 301 \
  --set synth.format_scale=0.5 --out "$out/sequences"
for name in train demo; do
  [ -f "$out/eval_$name/eval.md" ] && continue
  run="$out/train"
  [ "$name" = demo ] && run="$demo"
  $bbc --quiet eval --config configs/demo.yaml --model "$run/checkpoints/best.pt" --transfer --unseen "$out/unseen" \
    "${real_flag[@]}" --out "$out/eval_$name"
done
for name in export demo_export; do
  for seq in "$out"/sequences/rgbd_dataset_*; do
    for mode in rgbd mono; do
      dir="$out/slam/${name}_$(basename "$seq")_$mode"
      [ -f "$dir/metrics.json" ] && continue
      $bbc_slam slam --sequence "$seq" --model "$out/$name/model.onnx" --mode "$mode" --out "$dir" --overwrite > /dev/null
    done
  done
done
echo "release: models/bbcnet_randomized.onnx ($(du -h models/bbcnet_randomized.onnx | cut -f1)); eval in $out/eval_train, SLAM in $out/slam"
python3 scripts/slam_table.py "$out/slam" | tee "$out/slam_table.md"
