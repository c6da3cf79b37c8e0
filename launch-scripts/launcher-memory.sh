#!/usr/bin/env bash
# The launcher's own memory over an unbounded run, inside a loopback-only network namespace:
# `uvss launch` without --duration (composed, realtime 1 kHz, a surge step, the launcher observing
# the tuning states and odometry as a user's run does), its resident memory sampled every
# SAMPLE_SECONDS (default 60) for RUN_SECONDS (default 600), then SIGINT. Prints Markdown tables
# of the samples, the change from the 2-minute sample to the last and the exit status.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
mkdir -p out/launcher-memory
run=${RUN_SECONDS:-600}
every=${SAMPLE_SECONDS:-60}
launch-scripts/netns.sh target/release/uvss launch --mode realtime --thrusters ideal \
  --step surge=-1@0.5 --logs out/launcher-memory/logs > out/launcher-memory/stdout.txt 2>&1 &
pid=$!
rss_kb() { awk '/^VmRSS/ {print $2}' "/proc/$pid/status"; }
samples=()
for ((t = every; t <= run; t += every)); do
  sleep "$every"
  samples+=("$t:$(rss_kb)")
done
kill -INT "$pid"
status=0
wait "$pid" || status=$?
python3 - "$status" "${samples[@]}" <<'PY'
import sys
status, samples = int(sys.argv[1]), sys.argv[2:]
s = {int(t): int(kb) for t, kb in (a.split(":") for a in samples)}
print("| minute | " + " | ".join(str(t // 60) for t in sorted(s)) + " |")
print("|---|" + "---|" * len(s))
print("| launcher RSS, MB | " + " | ".join(f"{s[t] / 1024:.1f}" for t in sorted(s)) + " |")
two, last = s.get(120), max(s)
print()
print("| measure | result | target |")
print("|---|---|---|")
if two:
    growth = 100 * (s[last] - two) / two
    verdict = "met" if growth < 5 else "**not met**"
    print(f"| after {last // 60} min against after 2 min | {growth:+.1f} % | < 5 %: {verdict} |")
print(f"| exit status on SIGINT | {status} | 0: {'met' if status == 0 else '**not met**'} |")
PY
