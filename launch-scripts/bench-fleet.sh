#!/usr/bin/env bash
# Fleet benchmark, inside one loopback-only network namespace: N composed suites, one per
# namespace (/uuv_1 … /uuv_N) on one DDS domain, each in realtime at 1 kHz with a surge step, for
# FLEET_SECONDS (default 30) sim seconds, N = 1 … FLEET_MAX (default 6). Prints a Markdown table of
# each suite's missed steps; the fleet holds while every suite misses < 0.1 %.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/fleet
launch-scripts/netns.sh bash -c '
  echo "| suites | missed steps per suite | worst | holds (< 0.1 % each) |"
  echo "|---|---|---|---|"
  for n in $(seq 1 "${FLEET_MAX:-6}"); do
    for i in $(seq 1 "$n"); do
      target/release/uvss launch --json --no-observe --layout composed --mode realtime \
        --thrusters ideal --step surge=-1@0.5 --duration "${FLEET_SECONDS:-30}" \
        --namespace "/uuv_$i" --logs "out/fleet/logs_${n}_$i" > "out/fleet/${n}_$i.json" 2>/dev/null &
    done
    wait
    python3 - "$n" <<"PY"
import json, sys
n = int(sys.argv[1])
shares = []
for i in range(1, n + 1):
    p = json.load(open(f"out/fleet/{n}_{i}.json"))["plant"]
    shares.append(100 * p["missed_steps"] / max(p["steps"], 1))
holds = "yes" if max(shares) < 0.1 else "no"
print(f"| {n} | " + ", ".join(f"{s:.3f} %" for s in shares) + f" | {max(shares):.3f} % | {holds} |")
PY
  done'
