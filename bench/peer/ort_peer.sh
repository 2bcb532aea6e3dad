#!/usr/bin/env bash
# The ONNX Runtime peer of `bbc bench runtime` (BENCHMARKS.md): installs onnxruntime-node from
# npm into a temporary folder (with --ignore-scripts: its install script fetches GPU
# libraries; the CPU library is in the package), never into the project, and times the
# exports in SCRATCH. Writes the rows as JSON to OUT; writes {"skipped": "..."} and exits 0
# where node or npm is missing or the registry is unreachable.
#   bench/peer/ort_peer.sh OUT SCRATCH THREADS REPEATS 228x304 [480x640 ...]
set -u
here=$(cd "$(dirname "$0")" && pwd)
out=$1
shift
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo '{"skipped": "node or npm is not installed"}' > "$out"; exit 0
fi
tmp=$(mktemp -d /tmp/bbc-ort-peer.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
if ! (cd "$tmp" && timeout 600 npm install --silent --no-audit --no-fund --ignore-scripts onnxruntime-node >/dev/null 2>&1); then
  echo '{"skipped": "npm could not install onnxruntime-node (registry unreachable?)"}' > "$out"; exit 0
fi
NODE_PATH="$tmp/node_modules" node "$here/ort_peer.js" "$@" > "$out"
