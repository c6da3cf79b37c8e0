#!/usr/bin/env bash
# Recorder benchmark, inside a loopback-only network namespace: the whole suite at 1 kHz for
# 60 sim seconds (BENCH_SECONDS), every suite topic recorded, in realtime and in lockstep.
# Prints a Markdown table of the launcher's JSON per run (out/bench/recorder-MODE.json): the
# recorded and published counts, the topics with a loss and the recorder's CPU share of one core.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/bench
for mode in realtime lockstep; do
  dir="out/bench/recorder-$mode"
  rm -rf "$dir"
  launch-scripts/netns.sh target/release/uvss launch --json --mode "$mode" --thrusters ideal \
    --step surge=-1@0.5 --duration "${BENCH_SECONDS:-60}" --record "$dir" --logs "out/bench/recorder-$mode-logs" \
    > "out/bench/recorder-$mode.json"
done
python3 launch-scripts/bench_tables.py recorder out/bench realtime lockstep
