#!/usr/bin/env bash
# The transfer study of RESULTS.md ("Does it transfer?"): the demo's recipe (configs/demo.yaml:
# the randomized world streamed into training) with 3 seeds, and the classic world's recipe
# (configs/classic.yaml, the demo before domain randomization) with one, each evaluated on data it never
# saw — held-out rooms of its own world, the unseen world, the real frames — with the nearest
# and linear fill of the same points (bbc eval --transfer). Writes OUT/table.md (mean [min, max]
# over seeds of the network's RMSE as a multiple of the linear fill's, per set and setting;
# the confident share) and OUT/checks.txt (the transfer targets for the demo's model).
# Usage: bash scripts/transfer.sh [OUT=out/transfer]   (≈ 1 h on 2 cores; finished runs are
# kept). REAL_FRAMES (default ../shared/real-frames) is the real-frame folder.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/transfer}"
real="${REAL_FRAMES:-../shared/real-frames}"
bbc="${BBC:-./build/tools/bbc} --quiet"
mkdir -p "$out"
# The demo's unseen-world evaluation sequences (the same rooms as bbc demo's).
[ -d "$out/unseen" ] || $bbc synth --world unseen --format tum --scenes 2 --frames 60 --seed 101 \
  --set synth.format_scale=0.5 --out "$out/unseen"
real_flag=()
[ -d "$real" ] && real_flag=(--real-frames "$real")

# run NAME CONFIG [--set ...]: trains into OUT/NAME/train, evaluates best.pt on every set.
run() {
  local name=$1 config=$2
  shift 2
  local dir="$out/$name"
  [ -f "$dir/eval/eval.csv" ] && return 0
  rm -rf "$dir"
  mkdir -p "$dir"
  {
    $bbc train --config "$config" "$@" --out "$dir/train" &&
      $bbc eval --config "$config" --model "$dir/train/checkpoints/best.pt" --transfer --unseen "$out/unseen" \
        "${real_flag[@]}" --out "$dir/eval"
  } > "$dir/log.txt" 2>&1 || { echo "transfer: $name failed, see $dir/log.txt" >&2; return 1; }
}
for seed in 0 1 2; do run "demo_seed$seed" configs/demo.yaml --set train.seed=$seed; done
# The classic recipe needs its world on disk (the sparse-to-dense layout).
[ -d "$out/classic_data" ] || $bbc synth --format nyu-h5 --config configs/classic.yaml --out "$out/classic_data"
run classic_seed0 configs/classic.yaml --set data.path="$out/classic_data" --set train.seed=0

# The table: per recipe, set and setting, the network's RMSE × the linear fill's (mean [min,
# max] over the seeds) and the confident share.
awk -F, '
  FNR == 1 { split(FILENAME, p, "/"); recipe = p[length(p) - 2]; sub(/_seed[0-9]+$/, "", recipe); next }
  {
    set = $1; gsub(/"/, "", set)
    key = recipe SUBSEP set SUBSEP $3 SUBSEP $4
    if ($2 == "network") { net[key, FILENAME] = $7; share[key, FILENAME] = $17 }
    if ($2 == "linear fill") lin[key, FILENAME] = $7
    keys[key] = 1; files[key, FILENAME] = 1
  }
  END {
    for (k in keys) {
      split(k, f, SUBSEP)
      sum = 0; cnt = 0; lo = 1e9; hi = -1; ssum = 0; slo = 1e9; shi = -1
      for (fk in files) {
        split(fk, g, SUBSEP)
        if (g[1] SUBSEP g[2] SUBSEP g[3] SUBSEP g[4] != k) continue
        r = net[k, g[5]] / lin[k, g[5]]; s = share[k, g[5]]
        sum += r; cnt++; if (r < lo) lo = r; if (r > hi) hi = r
        ssum += s; if (s < slo) slo = s; if (s > shi) shi = s
      }
      printf "| %s | %s | %s | %s | %.3f [%.3f, %.3f] | %d | %.3f [%.3f, %.3f] |\n", f[1], f[2], f[3], f[4] == "on" ? "with" : "without", sum / cnt, lo, hi, cnt, ssum / cnt, slo, shi
    }
  }' "$out"/*/eval/eval.csv | sort > "$out/rows.md"
{
  echo "| recipe | set | protocol | noise | network × linear fill: mean [min, max] | runs | confident share: mean [min, max] |"
  echo "|---|---|---|---|---|---|---|"
  cat "$out/rows.md"
} > "$out/table.md"
rm "$out/rows.md"

# The transfer targets for the demo's model (fast + noise unless said).
ratio() {  # ratio RECIPE SET PROTOCOL NOISE: the mean over its runs from table.md
  awk -F'|' -v r="$1" -v s="$2" -v p="$3" -v n="$4" '
    { gsub(/^ +| +$/, "", $2); gsub(/^ +| +$/, "", $3); gsub(/^ +| +$/, "", $4); gsub(/^ +| +$/, "", $5) }
    $2 == r && $3 == s && $4 == p && $5 == n { split($6, v, " "); print v[1]; exit }' "$out/table.md"
}
check() {  # check LABEL VALUE OP LIMIT
  local verdict
  verdict=$(awk -v v="$2" -v l="$4" -v op="$3" 'BEGIN { ok = v != "" && (op == "<=" ? v + 0 <= l : v + 0 >= l); print ok ? "PASS" : "FAIL" }')
  printf "%s  %s: %s %s %s\n" "$verdict" "$1" "$2" "$3" "$4"
}
{
  check "held-out rooms, fast + noise, demo (3 seeds)" "$(ratio demo 'held-out rooms of the training world' fast with)" "<=" 0.6
  check "unseen world, fast + noise" "$(ratio demo 'unseen world' fast with)" "<=" 0.85
  check "unseen world, random 500 exact" "$(ratio demo 'unseen world' random without)" "<=" 1.0
  if [ ${#real_flag[@]} -gt 0 ]; then
    check "real: tum-desk, fast + noise" "$(ratio demo 'real: tum-desk' fast with)" "<=" 1.0
    check "real: icl-living-room, fast + noise" "$(ratio demo 'real: icl-living-room' fast with)" "<=" 1.0
  fi
  collapsed=0
  for seed in 0 1 2; do
    share=$(awk -F, '$1 ~ /held-out/ && $2 == "network" && $3 == "fast" && $4 == "on" { print $17 }' "$out/demo_seed$seed/eval/eval.csv")
    awk -v s="$share" 'BEGIN { exit !(s < 0.05) }' && collapsed=$((collapsed + 1))
  done
  check "confidence collapsed (share < 5 % on held-out rooms, fast + noise), seeds of 3" "$collapsed" "<=" 0
} > "$out/checks.txt"
cat "$out/table.md" "$out/checks.txt"
