#!/usr/bin/env bash
# Recorder benchmark, inside a loopback-only network namespace: the whole suite at 1 kHz for
# 60 sim seconds (BENCH_SECONDS), every suite topic recorded, in realtime and in lockstep.
# Prints the launcher's JSON per run; its "recording" object has the recorded and published
# counts ("topics_short" lists every topic with a loss) and the recorder's CPU share of one core.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
for mode in realtime lockstep; do
  dir="out/bench/recorder-$mode"
  rm -rf "$dir"
  echo "$mode:"
  launch-scripts/netns.sh target/release/uvss launch --json --mode "$mode" --thrusters ideal \
    --step surge=-1@0.5 --duration "${BENCH_SECONDS:-60}" --record "$dir" --logs "out/bench/recorder-$mode-logs"
done
