#!/usr/bin/env bash
# The in-process core, no DDS: `uvss bench` (control steps per second of the 6-DOF Fossen plant,
# RK4 with 4 substeps, with six velocity and six adaptive thruster controllers at 1 kHz, one core,
# release build) for CORE_STEPS (default 1,000,000) steps, and the wall time of `uvss paper` (its
# twelve 5 s runs, CSV and figures) over three runs. Prints a Markdown table with the target.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/core
target/release/uvss bench --steps "${CORE_STEPS:-1000000}" --json > out/core/bench.json
walls=()
for _ in 1 2 3; do
  start=$(date +%s.%N)
  target/release/uvss paper --json --out out/core/paper > out/core/paper.json
  walls+=("$(python3 -c "print($(date +%s.%N) - $start)")")
done
python3 - "${walls[@]}" <<'PY'
import json, sys
r = json.load(open("out/core/bench.json"))
walls = sorted(float(w) for w in sys.argv[1:])
sps = r["steps_per_second"]
print("| measure | result | target |")
print("|---|---|---|")
print(f"| control steps per second | {sps:,.0f} ({r['real_time_factor']:.0f}× real time) "
      f"| ≥ 200,000: {'met' if sps >= 200_000 else '**not met**'} |")
print(f"| `uvss paper`, whole command, three runs | {walls[0]:.2f} / {walls[1]:.2f} / {walls[2]:.2f} s | — |")
PY
