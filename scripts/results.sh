#!/usr/bin/env bash
# Reproduces RESULTS.md on the demo's world (8 rooms × 60 frames, rooms 3 and 7 held out):
#   1. six variants × 3 seeds at the classic demo's training budget (configs/classic.yaml): Qu et al.-R,
#      split only, balance only, full BBC-Net (split + balance + confidence), the demo's
#      default (balance + confidence, no split) and demo_both (the demo + the longer run's
#      sparse.protocol = fast_or_random and net.fill_basis = add), each next to the nearest
#      and linear fill of the same points;
#   2. the "longer run": the demo + fast_or_random + fill_basis add, 3× longer; as diagnostics
#      the demo's own recipe 3× longer, fill_basis add alone at 3× and 4×, fast_or_random alone;
#   3. input ablations (the sparse input zeroed / its depths shuffled) of the demo's and the
#      long run's checkpoints;
#   4. the split diagnostic: split-trained and unsplit networks fitted to their own input
#      points (the protocol) and to as many other points (eval.fit_points = disjoint);
#   5. PASS / FAIL lines for the targets of RESULTS.md.
# Usage: bash scripts/results.sh [OUT=out/results]   (≈ 3.5 h on 2 cores; finished runs are
# kept, an interrupted training resumes from its newest checkpoint)
# JOBS (default 2) trainings run at once, with 2 / JOBS threads each: on 2 cores two
# one-thread runs finish 1.4× sooner than one after the other with two threads.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="${1:-out/results}"
jobs_max=${JOBS:-2}
threads=$((2 / jobs_max > 0 ? 2 / jobs_max : 1))
bbc="${BBC:-./build/tools/bbc} --threads $threads --quiet"
mkdir -p "$out"
[ -d "$out/data" ] || $bbc synth --format nyu-h5 --config configs/classic.yaml --out "$out/data"
# RESULTS_EXTRA: more --set flags for every run (a smoke test: "--set train.samples_per_epoch=16 ...").
# shellcheck disable=SC2206
common=(--config configs/classic.yaml --set data.path="$out/data" ${RESULTS_EXTRA:-})
declare -A variant
variant[qu2020_r]="--set net.confidence_head=false --set loss.balance_weight=0 --set sparse.split=false"
variant[split_only]="--set net.confidence_head=false --set loss.balance_weight=0 --set sparse.split=true"
variant[balance_only]="--set net.confidence_head=false --set loss.balance_weight=0.1 --set sparse.split=false"
variant[bbcnet]="--set net.confidence_head=true --set loss.balance_weight=0.1 --set sparse.split=true"
variant[demo]="--set net.confidence_head=true --set loss.balance_weight=0.1 --set sparse.split=false"
variant[demo_plain]="--set net.confidence_head=true --set loss.balance_weight=0.1 --set sparse.split=false --set net.input_fill=none"
# The longer run's recipe at the demo's budget (3 seeds).
variant[demo_both]="${variant[demo]} --set sparse.protocol=fast_or_random --set net.fill_basis=add"
names="qu2020_r split_only balance_only bbcnet demo demo_both"
# The paper's plain input, a diagnostic of the input fill: one seed.
diagnostics="demo_plain"
epochs=$(awk '$1 == "epochs:" { print $2; exit }' configs/classic.yaml)

# train_eval RUN [--set ...]: trains into RUN/train and evaluates best.pt into RUN/eval
# (output in RUN/log.txt).
train_eval() {
  local run=$1
  shift
  [ -f "$run/eval/eval.csv" ] && return 0
  # An interrupted training resumes from its newest checkpoint; anything else starts afresh.
  local resume
  resume=$(find "$run/train/checkpoints" -name 'step_*.pt' 2> /dev/null | sort | tail -n 1 || true)
  [ -n "$resume" ] || rm -rf "$run"
  mkdir -p "$run"
  {
    $bbc train "${common[@]}" "$@" --out "$run/train" ${resume:+--resume "$resume"} &&
      $bbc eval "${common[@]}" --set data.split=test --model "$run/train/checkpoints/best.pt" --out "$run/eval"
  } >> "$run/log.txt" 2>&1 || { echo "results: $run failed, see $run/log.txt" >&2; return 1; }
}
# eval_again RUN NAME [--set ...]: evaluates RUN's best.pt again into RUN/NAME.
eval_again() {
  local run=$1 name=$2
  shift 2
  [ -f "$run/$name/eval.csv" ] && return 0
  $bbc eval "${common[@]}" --set data.split=test "$@" --model "$run/train/checkpoints/best.pt" --out "$run/$name" > /dev/null
}
# Runs "$@" in the background, at most jobs_max at once.
pool() {
  while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do wait -n || true; done
  "$@" &
}

# The long runs first (they take longest). The longer run of the checks: the demo's network
# and losses 3x longer, trained on FAST or random points per sample with the fill added to
# the first basis (sparse.protocol = fast_or_random, net.fill_basis = add: the longer budget
# lets one network learn both protocols; at the demo's budget the same recipe trades the FAST
# row for the random one, see demo_both). Diagnostics: the demo's own recipe 3x longer
# (long_fast), with the fill basis alone at 3x and 4x, and fast_or_random alone.
long_recipe="--set sparse.protocol=fast_or_random --set net.fill_basis=add"
# shellcheck disable=SC2086
pool train_eval "$out/long" ${variant[demo]} $long_recipe --set train.seed=0 --set train.epochs=$((3 * epochs))
# shellcheck disable=SC2086
pool train_eval "$out/long_fast" ${variant[demo]} --set train.seed=0 --set train.epochs=$((3 * epochs))
# shellcheck disable=SC2086
pool train_eval "$out/long_fill_basis" ${variant[demo]} --set net.fill_basis=add --set train.seed=0 --set train.epochs=$((3 * epochs))
# shellcheck disable=SC2086
pool train_eval "$out/long4_fill_basis" ${variant[demo]} --set net.fill_basis=add --set train.seed=0 --set train.epochs=$((4 * epochs))
# shellcheck disable=SC2086
pool train_eval "$out/long_fast_or_random" ${variant[demo]} --set sparse.protocol=fast_or_random --set train.seed=0 --set train.epochs=$((3 * epochs))
for seed in 0 1 2; do
  for name in $names; do
    # shellcheck disable=SC2086
    pool train_eval "$out/$name/seed$seed" ${variant[$name]} --set train.seed=$seed
  done
done
for name in $diagnostics; do
  # shellcheck disable=SC2086
  pool train_eval "$out/$name/seed0" ${variant[$name]} --set train.seed=0
done
wait
for run in "$out"/long/ "$out"/long_*/ "$out"/long4_*/ $(for name in $names; do echo "$out/$name"/seed{0,1,2}; done) $(for name in $diagnostics; do echo "$out/$name/seed0"; done); do
  [ -f "$run/eval/eval.csv" ] || { echo "results: $run has no evaluation (see $run/log.txt); rerun the script" >&2; exit 1; }
done
for run in "$out"/demo/seed* "$out/long" "$out/long_fast"; do
  pool eval_again "$run" eval_zero --set eval.input=zero
  pool eval_again "$run" eval_shuffle --set eval.input=shuffle
done
for name in bbcnet demo; do
  for seed in 0 1 2; do pool eval_again "$out/$name/seed$seed" eval_disjoint --set eval.fit_points=disjoint; done
done
wait

# eval.csv: method,protocol,noise,images,rejected,rmse_m(6),mae_m,irmse,imae,rel,delta1(11),delta2,delta3,
# within10,rmse_confident_m(15),confident_share(16),log_condition(17),rmse_near_points_m(18),rmse_far(19)
# stats PROTOCOL NOISE METHOD FILES...: mean [min, max] of RMSE, mean RMSE / linear fill, δ1,
# log cond mean [min, max], RMSE near / far from the points, confident RMSE and share.
stats() {
  local protocol=$1 noise=$2 method=$3
  shift 3
  awk -F, -v p="$protocol" -v z="$noise" -v m="$method" '
    $2 == p && $3 == z && $1 == "linear fill" { lin[FILENAME] = $6 }
    $2 == p && $3 == z && $1 == m {
      n++; r = $6; net[FILENAME] = r; rs += r; d += $11; c = $17; cs += c; nr += $18; fr += $19; sh += $16
      if ($16 > 0) { cr += $15; nc++ }
      if (n == 1 || r < rmin) rmin = r; if (n == 1 || r > rmax) rmax = r
      if (n == 1 || c < cmin) cmin = c; if (n == 1 || c > cmax) cmax = c }
    END {
      for (f in net) { rat += net[f] / lin[f]; nf++ }
      # The confident RMSE over the runs that have confident pixels (C can collapse to 0).
      conf = (nc > 0) ? sprintf("%.4f (%d of %d runs) | %.3f", cr / nc, nc, n, sh / n) : "– | –"
      lc = (m == "network") ? sprintf("%.2f [%.2f, %.2f]", cs / n, cmin, cmax) : "–"
      printf "%.4f [%.4f, %.4f] | %.3f | %.4f | %s | %.4f | %.4f | %s", rs / n, rmin, rmax, rat / nf, d / n, lc, nr / n, fr / n, conf }' "$@"
}
# mean RMSE of METHOD at PROTOCOL NOISE over FILES (for the checks).
mean_rmse() {
  local protocol=$1 noise=$2 method=$3
  shift 3
  cat "$@" | awk -F, -v p="$protocol" -v z="$noise" -v m="$method" '$2 == p && $3 == z && $1 == m { s += $6; n++ } END { printf "%.4f", s / n }'
}
header="| variant | RMSE (m) mean [min, max] | × linear fill | δ1 | log cond(BᵀB) mean [min, max] | RMSE ≤ 4 px from a point | RMSE elsewhere | confident RMSE (m) | confident share |"
rule="|---|---|---|---|---|---|---|---|---|"
{
  for setting in "fast on" "random off"; do
    # shellcheck disable=SC2086
    set -- $setting
    echo
    echo "#### Protocol $1, noise $2 (held-out rooms, 120 frames; 3 seeds unless marked)"
    echo
    echo "$header"
    echo "$rule"
    for name in $names; do echo "| $name | $(stats "$1" "$2" network "$out/$name"/seed*/eval/eval.csv) |"; done
    for name in $diagnostics; do echo "| $name (seed 0) | $(stats "$1" "$2" network "$out/$name/seed0/eval/eval.csv") |"; done
    for fill in "nearest fill" "linear fill"; do echo "| $fill (same points) | $(stats "$1" "$2" "$fill" "$out"/demo/seed*/eval/eval.csv) |"; done
    echo "| **longer run**: demo + fast_or_random + fill_basis add, 3× longer (seed 0) | $(stats "$1" "$2" network "$out/long/eval/eval.csv") |"
    echo "| demo, 3× longer (seed 0) | $(stats "$1" "$2" network "$out/long_fast/eval/eval.csv") |"
    echo "| demo + fill_basis add, 3× longer (seed 0) | $(stats "$1" "$2" network "$out/long_fill_basis/eval/eval.csv") |"
    echo "| demo + fill_basis add, 4× longer (seed 0) | $(stats "$1" "$2" network "$out/long4_fill_basis/eval/eval.csv") |"
    echo "| demo + fast_or_random, 3× longer (seed 0) | $(stats "$1" "$2" network "$out/long_fast_or_random/eval/eval.csv") |"
  done
  echo
  echo "#### Input ablation: the same checkpoints, the network's sparse input zeroed or its depths shuffled among the points (the fit keeps the real points)"
  echo
  echo "| checkpoint | input | fast, noise: RMSE (m) | × linear fill | random, exact: RMSE (m) | × linear fill |"
  echo "|---|---|---|---|---|---|"
  for run in demo long long_fast; do
    files=("$out/$run")
    [ "$run" = demo ] && files=("$out"/demo/seed*)
    for input in eval eval_zero eval_shuffle; do
      label=${input#eval_}
      [ "$input" = eval ] && label=real
      csvs=()
      for f in "${files[@]}"; do csvs+=("$f/$input/eval.csv"); done
      fast=$(stats fast on network "${csvs[@]}" | awk -F'|' '{ printf "%s |%s", $1, $2 }')
      random=$(stats random off network "${csvs[@]}" | awk -F'|' '{ printf "%s |%s", $1, $2 }')
      echo "| $run | $label | $fast | $random |"
    done
  done
  echo
  echo "#### The split diagnostic: fitted to the network's own input points (the protocol) or to as many other points (fast, noise; 3 seeds)"
  echo
  echo "| variant | fit points | RMSE (m) mean [min, max] | log cond(BᵀB) at the fit points | RMSE ≤ 4 px from an input point | RMSE elsewhere |"
  echo "|---|---|---|---|---|---|"
  for name in bbcnet demo; do
    for fit in eval eval_disjoint; do
      label=input
      [ "$fit" = eval_disjoint ] && label="disjoint"
      s=$(stats fast on network "$out/$name"/seed*/$fit/eval.csv | awk -F'|' '{ printf "%s |%s |%s |%s", $1, $4, $5, $6 }')
      echo "| $name | $label | $s |"
    done
  done
} | tee "$out/table.md"

# The targets (RESULTS.md): PASS / FAIL.
{
  demo_fast=$(mean_rmse fast on network "$out"/demo/seed*/eval/eval.csv)
  demo_fast_exact=$(mean_rmse fast off network "$out"/demo/seed*/eval/eval.csv)
  demo_random=$(mean_rmse random off network "$out"/demo/seed*/eval/eval.csv)
  lin_fast=$(mean_rmse fast on "linear fill" "$out"/demo/seed*/eval/eval.csv)
  lin_random=$(mean_rmse random off "linear fill" "$out"/demo/seed*/eval/eval.csv)
  long_fast=$(mean_rmse fast on network "$out/long/eval/eval.csv")
  long_random=$(mean_rmse random off network "$out/long/eval/eval.csv")
  long_zero=$(mean_rmse fast on network "$out/long/eval_zero/eval.csv")
  long_shuffle=$(mean_rmse fast on network "$out/long/eval_shuffle/eval.csv")
  check() {  # check NAME VALUE OP BOUND
    if awk -v v="$2" -v b="$4" -v op="$3" 'BEGIN { exit !((op == "<=") ? v <= b : v >= b) }'; then r=PASS; else r=FAIL; fi
    printf "%s  %s: %s %s %s\n" "$r" "$1" "$2" "$3" "$4"
  }
  check "demo (3 seeds), fast + noise: RMSE / linear fill" "$(awk -v a="$demo_fast" -v b="$lin_fast" 'BEGIN { printf "%.3f", a / b }')" "<=" 0.75
  check "demo (3 seeds): random 500 exact RMSE below fast + noise" "$demo_random" "<=" "$demo_fast"
  check "demo (3 seeds): random 500 exact RMSE below fast exact" "$demo_random" "<=" "$demo_fast_exact"
  check "long run, fast + noise: RMSE / linear fill" "$(awk -v a="$long_fast" -v b="$lin_fast" 'BEGIN { printf "%.3f", a / b }')" "<=" 0.6
  check "long run, random 500 exact: RMSE / linear fill" "$(awk -v a="$long_random" -v b="$lin_random" 'BEGIN { printf "%.3f", a / b }')" "<=" 0.85
  check "long run, fast + noise: zeroed input RMSE / real input" "$(awk -v a="$long_zero" -v b="$long_fast" 'BEGIN { printf "%.3f", a / b }')" ">=" 1.25
  check "long run, fast + noise: shuffled input RMSE / real input" "$(awk -v a="$long_shuffle" -v b="$long_fast" 'BEGIN { printf "%.3f", a / b }')" ">=" 1.25
} | tee "$out/checks.txt"
