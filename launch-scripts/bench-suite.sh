#!/usr/bin/env bash
# Benchmarks of the whole node suite in every layout side by side, in one run, inside a
# loopback-only network namespace (paper light vehicle, ideal thrusters, surge step):
#   1. lockstep real-time factor at 1 kHz with no reader outside the suite (--no-observe);
#   2. the same while the suite's recorder takes every topic;
#   3. realtime 1 kHz for REALTIME_SECONDS (default 60) with the recorder: missed steps (the six
#      commands of a step not all in within one period of its feedback), feedback publish ->
#      thruster command arrival p50/p99, recorded of published, the suite's CPU (share of one
#      core), peak resident memory of the suite's processes.
#   4. the multirate law's cost: composed, realtime, the plant's feedback at each rate of
#      MULTIRATE_RATES (default "50 200" Hz, as odometry or an IMU gives it) and every velocity
#      controller running the law at 1 kHz between messages (`uvss params dump paper_light
#      --feedback-rate R`), beside the composed 1 kHz row of 3;
#   5. under load: a composed realtime surge step while two CPU-bound processes compete for the
#      two cores (a stand-in for the rest of a vehicle's software): overshoot, C, μ, missed steps.
# Prints Markdown tables with the targets' verdicts (and the raw JSON into out/bench/).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/bench
layouts=${LAYOUTS:-"composed split isolated"}
run() {
  local name=$1; shift
  rm -rf "out/bench/bag_$name"
  launch-scripts/netns.sh target/release/uvss launch --json --no-observe --thrusters ideal \
    --step surge=-1@0.5 --logs "out/bench/logs_$name" "$@" > "out/bench/$name.json"
}
for l in $layouts; do
  run "${l}_lockstep" --layout "$l" --mode lockstep --duration "${LOCKSTEP_SECONDS:-20}"
  run "${l}_lockstep_rec" --layout "$l" --mode lockstep --duration "${LOCKSTEP_SECONDS:-20}" --record "out/bench/bag_${l}_lockstep_rec"
  run "${l}_realtime" --layout "$l" --mode realtime --duration "${REALTIME_SECONDS:-60}" --record "out/bench/bag_${l}_realtime"
done
multirate_rates=${MULTIRATE_RATES:-"50 200"}
for r in $multirate_rates; do
  target/release/uvss params dump paper_light --feedback-rate "$r" > "out/bench/multirate_$r.yaml"
  run "multirate_${r}_realtime" --layout composed --mode realtime --duration "${REALTIME_SECONDS:-60}" \
    --params "out/bench/multirate_$r.yaml" --record "out/bench/bag_multirate_${r}_realtime"
done
# Under load: two busy loops for the length of the run, ended by their ids.
busy=()
for i in 1 2; do sh -c 'while :; do :; done' & busy+=($!); done
trap 'kill "${busy[@]}" 2>/dev/null || true' EXIT
launch-scripts/netns.sh target/release/uvss launch --json --layout composed --mode realtime \
  --thrusters ideal --step surge=-1@0.5 --duration "${LOAD_SECONDS:-10}" --logs out/bench/logs_load \
  > out/bench/composed_realtime_load.json
kill "${busy[@]}" || true
MULTIRATE_RATES=$multirate_rates python3 launch-scripts/bench_tables.py suite out/bench $layouts
