#!/usr/bin/env bash
# Benchmarks of the whole node suite (fourteen processes over RustDDS on loopback), inside a
# loopback-only network namespace:
#   1. lockstep real-time factor at 1 kHz (paper light vehicle, surge step, 20 sim seconds);
#   2. realtime 1 kHz for 60 s: odometry-publish -> thruster-command-arrival latency p50/p99 and
#      the share of steps whose six commands were not all in before the next tick;
#   3. the peak resident memory of the fourteen nodes (both runs).
# Prints one JSON object per run.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
run() { launch-scripts/netns.sh target/release/uvss launch --json --thrusters ideal --step surge=-1@0.5 "$@"; }
echo "lockstep:"; run --mode lockstep --duration "${LOCKSTEP_SECONDS:-20}" --logs out/bench/lockstep
echo "realtime:"; run --mode realtime --duration "${REALTIME_SECONDS:-60}" --logs out/bench/realtime
