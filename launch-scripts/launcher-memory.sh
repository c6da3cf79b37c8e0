#!/usr/bin/env bash
# The launcher's own memory over an unbounded run, inside a loopback-only network namespace:
# `uvss launch` without --duration (composed, realtime 1 kHz, a surge step, the launcher observing
# the tuning states and odometry as a user's run does), its resident memory sampled every
# SAMPLE_SECONDS (default 60) for RUN_SECONDS (default 600), then SIGINT. Prints a Markdown table
# of the samples and the change from the 2-minute sample to the last.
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
echo "| minute | launcher RSS |"
echo "|---|---|"
samples=()
for ((t = every; t <= run; t += every)); do
  sleep "$every"
  kb=$(rss_kb)
  samples+=("$t:$kb")
  echo "| $((t / 60)) | $((kb / 1024)) MB ($kb kB) |"
done
kill -INT "$pid"
wait "$pid" || true
python3 - "${samples[@]}" <<'PY'
import sys
s = {int(t): int(kb) for t, kb in (a.split(":") for a in sys.argv[1:])}
two = s.get(120)
last_t = max(s)
if two:
    print(f"\nafter {last_t // 60} min against after 2 min: {100 * (s[last_t] - two) / two:+.1f} %")
PY
