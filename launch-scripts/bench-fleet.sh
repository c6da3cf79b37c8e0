#!/usr/bin/env bash
# Fleet benchmark, inside one loopback-only network namespace: N composed suites, one per
# namespace (/uuv_1 … /uuv_N) on one DDS domain, each in realtime at 1 kHz with a surge step, for
# FLEET_SECONDS (default 30) sim seconds, N = 1 … FLEET_MAX (default 6). Each N runs twice: with
# every suite's /clock in its own namespace (`--remap /clock:=clock`, what independent simulators
# on one domain need: each plant is its own simulator) and with the one global /clock of a single
# simulator (then every suite's spatial controller and launcher also take every other plant's
# clock, a DDS sample per step and suite pair). Prints a Markdown table of each suite's missed
# steps; the fleet holds while every suite misses < 0.1 %.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/fleet
launch-scripts/netns.sh bash -c '
  echo "| suites | /clock | missed steps per suite | worst | holds (< 0.1 % each) |"
  echo "|---|---|---|---|---|"
  for n in $(seq 1 "${FLEET_MAX:-6}"); do
    for clock in own shared; do
      remap=(); [ "$clock" = own ] && remap=(--remap /clock:=clock)
      for i in $(seq 1 "$n"); do
        target/release/uvss launch --json --no-observe --layout composed --mode realtime \
          --thrusters ideal --step surge=-1@0.5 --duration "${FLEET_SECONDS:-30}" \
          --namespace "/uuv_$i" "${remap[@]}" --logs "out/fleet/logs_${n}_${clock}_$i" \
          > "out/fleet/${n}_${clock}_$i.json" 2>/dev/null &
      done
      wait
      python3 - "$n" "$clock" <<"PY"
import json, sys
n, clock = int(sys.argv[1]), sys.argv[2]
shares = []
for i in range(1, n + 1):
    p = json.load(open(f"out/fleet/{n}_{clock}_{i}.json"))["plant"]
    shares.append(100 * p["missed_steps"] / max(p["steps"], 1))
holds = "yes" if max(shares) < 0.1 else "no"
where = "per suite" if clock == "own" else "shared"
print(f"| {n} | {where} | " + ", ".join(f"{s:.3f} %" for s in shares) + f" | {max(shares):.3f} % | {holds} |")
PY
    done
  done'
