#!/usr/bin/env bash
# Fuzzing campaign (docs/reliability.md, "Fuzzing"):
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# builds the libFuzzer targets in build-fuzz/ (clang, ASan + UBSan, every library
# instrumented), runs each for SECONDS (default 60) from its corpus in out/fuzz/corpus/TARGET
# (seeded from our own writers on the first run, kept and grown between runs), and writes
# out/fuzz/summary.tsv (target, executions, exec/s, coverage, corpus, findings). Findings
# (crash-*, oom-*, timeout-*, leak-*) land in out/fuzz/findings/; the exit status is 1 when
# there is one. Every run first replays fuzz/regressions/TARGET/ (the inputs of findings
# fixed before) and appends its figures to out/fuzz/history.tsv. Targets: native nyu_mat nyu_h5 scannet_sens scannet_frames tum euroc
# sparse_text config checkpoint model (default: all). BBC_FUZZ_NO_BUILD=1 runs the targets
# already in build-fuzz/ (a long campaign keeps running while the sources change).
# BBC_FUZZ_RUNS=N stops each target after N executions as well (whichever comes first: a
# campaign that aims at an execution count does not depend on what else the machine runs).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds=${1:-60}
shift || true
all=(native nyu_mat nyu_h5 scannet_sens scannet_frames tum euroc sparse_text config checkpoint model)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")
if ! command -v clang++ >/dev/null; then
  echo "scripts/fuzz.sh: needs clang with libFuzzer (apt-get install clang)" >&2
  exit 2
fi
if [ "${BBC_FUZZ_NO_BUILD:-0}" != 1 ]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -DBBC_FUZZ=ON -DBBC_BUILD_TESTS=OFF \
    -DBBC_RUNTIME_TORCHSCRIPT=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]/#/fuzz_}"
fi
mkdir -p out/fuzz/corpus out/fuzz/findings out/fuzz/logs
# Scratch files in memory where possible (each input is written to a file the reader opens).
if [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
# Leak checking is off: LibTorch, HDF5 and OpenCV keep caches until exit. An impossible
# allocation returns NULL, as glibc's malloc does outside the sanitizer (HDF5 asks for sizes
# read from corrupt metadata and handles the NULL).
# libFuzzer's own leak check (-detect_leaks) is off for the same reason: it runs every input
# whose mallocs outnumber its frees a second time (a quarter of nyu_h5's time).
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
summary=out/fuzz/summary.tsv
history=out/fuzz/history.tsv
printf 'target\texecutions\texec_per_s\tcoverage\tcorpus\tfindings\n' > "$summary"
[ -f "$history" ] || printf 'date\tseconds\ttarget\texecutions\texec_per_s\tcoverage\tcorpus\tfindings\n' > "$history"
found=0
for t in "${targets[@]}"; do
  corpus=out/fuzz/corpus/$t
  mkdir -p "$corpus"
  if [ -d "fuzz/regressions/$t" ]; then
    if ! build-fuzz/fuzz/fuzz_$t -rss_limit_mb=8192 -malloc_limit_mb=8192 -timeout=10 fuzz/regressions/$t/* \
        > "out/fuzz/logs/$t.regressions.log" 2>&1; then
      echo "fuzz_$t: a fixed finding came back, see out/fuzz/logs/$t.regressions.log" >&2
      found=1
    fi
  fi
  malloc_limit=2048
  echo "fuzz_$t: ${seconds} s" >&2
  set +e
  build-fuzz/fuzz/fuzz_$t -max_total_time="$seconds" -runs="${BBC_FUZZ_RUNS:--1}" -timeout=10 -rss_limit_mb=8192 -detect_leaks=0 \
    -malloc_limit_mb=$malloc_limit -print_final_stats=1 -artifact_prefix="out/fuzz/findings/$t-" \
    "$corpus" > "out/fuzz/logs/$t.log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "out/fuzz/logs/$t.log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "out/fuzz/logs/$t.log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "out/fuzz/logs/$t.log" | tail -1 | cut -d' ' -f2)
  files=$(find "$corpus" -type f | wc -l)
  findings=$(find out/fuzz/findings -name "$t-*" -type f | wc -l)
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "${execs:-0}" "${rate:-0}" "${cov:-0}" "$files" "$findings" >> "$summary"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$seconds" "$t" "${execs:-0}" "${rate:-0}" "${cov:-0}" "$files" "$findings" >> "$history"
  if [ $rc -ne 0 ] || [ "$findings" -gt 0 ]; then
    found=1
    echo "fuzz_$t: FINDING (exit $rc), see out/fuzz/logs/$t.log and out/fuzz/findings/" >&2
  fi
done
column -t "$summary" >&2
exit $found
