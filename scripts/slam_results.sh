#!/usr/bin/env bash
# RESULTS.md "In SLAM with the demo's model": `bbc-slam slam` in rgbd, mono and gt-pose on
# three 90-frame sequences of the training world's generator (rooms never trained on) and
# three of the unseen world, with the exported model of `bbc demo` (configs/slam.yaml as
# shipped). Writes OUT/table.md: per sequence and mode the depth RMSE of the nearest and
# linear fill of the same map points and of the network at each stage (all pixels, and the
# confident ones against the linear fill there), the bound on any weights (the bases'
# least-squares fit to the ground truth) against the fit, keyframe APE after GBA against the front
# end's, the share of the views fused into the mesh, the mesh's F-score and completion, the
# monocular map's scale spread and its depth scale against its trajectory's, the share of the
# bases' room GBA takes and the share of the in-span error co-visible keyframes share (metrics.json "room"). Runs that
# finished are kept.
# Usage: bash scripts/slam_results.sh [OUT=out/slam_results] [MODEL=out/demo/export/model.onnx]
# (SLAM_ARGS="--set slam.optimizer.marginalize=false" adds options to every run; one OUT per
# SLAM_ARGS, since finished runs are kept.)
# (≈ 3 min on 2 cores after `bbc demo`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/slam_results}"
model="${2:-out/demo/export/model.onnx}"
bbc="${BBC:-./build/tools/bbc} --quiet"
slam="${BBC_SLAM:-./build/tools/bbc-slam} --quiet"
[ -f "$model" ] || { echo "slam_results: $model: no such file (run bbc demo first, or pass MODEL)" >&2; exit 1; }
mkdir -p "$out/runs"
# Finished runs are kept, so a folder holds the runs of one set of SLAM_ARGS only.
stamp="$out/runs/slam_args.txt"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" != "${SLAM_ARGS:-}" ]; then
  echo "slam_results: $out holds runs made with SLAM_ARGS='$(cat "$stamp")'; use another OUT for '${SLAM_ARGS:-}'" >&2
  exit 1
fi
printf '%s' "${SLAM_ARGS:-}" > "$stamp"
[ -d "$out/training_world" ] || $bbc synth --config configs/demo.yaml --format tum --scenes 3 --frames 90 --seed 101 \
  --out "$out/training_world"
[ -d "$out/unseen_world" ] || $bbc synth --world unseen --format tum --scenes 3 --frames 90 --seed 201 \
  --set synth.format_scale=0.5 --out "$out/unseen_world"
for seq in "$out"/training_world/rgbd_dataset_* "$out"/unseen_world/rgbd_dataset_*; do
  for mode in rgbd mono gt-pose; do
    run="$out/runs/$(basename "$(dirname "$seq")")_${seq##*_}_$mode"
    [ -f "$run/metrics.json" ] && continue
    # A mono run may not start (too few corners to track): its line says so, the table skips it.
    # shellcheck disable=SC2086
    $slam slam --sequence "$seq" --model "$model" --mode "$mode" --out "$run" --overwrite ${SLAM_ARGS:-} > "$run.log" 2>&1 ||
      echo "slam_results: $(basename "$run") failed: $(tail -1 "$run.log")" >&2
  done
done
python3 - "$out" > "$out/table.md" <<'EOF'
import glob, json, os, sys
out = sys.argv[1]
def get(m, *keys):
    for k in keys:
        if not isinstance(m, dict) or k not in m:
            return float('nan')
        m = m[k]
    return m
print('| sequence | mode | nearest fill | linear fill | network fit | after LBA | after GBA | GBA / fit | best fit of the bases / fit | confident: linear fill / after GBA | confident share | fused share | room taken (GBA) | in-span error shared | keyframe APE, GBA / front end | mesh F-score | mesh completion (m) | map scale spread | depth vs trajectory scale |')
print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
for path in sorted(glob.glob(out + '/runs/*/metrics.json')):
    name = os.path.basename(os.path.dirname(path))
    world, number, mode = name.rsplit('_', 2) if not name.endswith('gt-pose') else (*name[:-len('_gt-pose')].rsplit('_', 1), 'gt-pose')
    m = json.load(open(path))
    d = m['depth']
    rmse = lambda stage, which='all': get(d, stage, which, 'rmse_m')
    fit, gba = rmse('network fit'), rmse('after GBA')
    cells = [world.replace('_', ' ') + ' ' + number, mode,
             '%.4f' % rmse('nearest fill'), '%.4f' % rmse('linear fill'), '%.4f' % fit, '%.4f' % rmse('after LBA'), '%.4f' % gba,
             '%.3f' % (gba / fit), '%.3f' % (rmse('best fit of the bases') / fit), '%.4f / %.4f' % (rmse('linear fill', 'confident'), rmse('after GBA', 'confident')),
             '%.2f' % m.get('confident_share', float('nan')), '%.2f' % get(m, 'coverage', 'fused'),
             '%.2f' % (get(m, 'room', 'room_taken') or float('nan')), '%.2f' % (get(m, 'room', 'shared_share') or float('nan')),
             '%.3f' % get(m, 'ape', 'final_vs_front_end'), '%.3f' % get(m, 'mesh', 'fscore'), '%.3f' % get(m, 'mesh', 'completion'),
             '%.3f' % get(m, 'map_scale', 'spread'), '%.3f' % get(m, 'map_scale', 'depth_vs_trajectory')]
    print('| ' + ' | '.join(c.replace('nan', '—') for c in cells) + ' |')
EOF
cat "$out/table.md"
