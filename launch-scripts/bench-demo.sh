#!/usr/bin/env bash
# `uvss demo` three times in a row inside a loopback-only network namespace (composed, lockstep,
# recording every topic; the whole command: starting the container, discovery, closing the bag
# and the analysis), each timed as a whole process. Prints a Markdown table with the target: the
# 5 s of sim time in under 1 s of wall time, every message recorded.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
rm -rf out/demo
mkdir -p out/demo
echo "| run | whole command | recorded of published | target |"
echo "|---|---|---|---|"
for run in 1 2 3; do
  start=$(date +%s.%N)
  launch-scripts/netns.sh target/release/uvss demo --bags out/demo/bags --logs "out/demo/logs_$run" \
    > "out/demo/$run.txt"
  wall=$(python3 -c "print($(date +%s.%N) - $start)")
  echo "$wall" >> out/demo/walls.txt
  python3 - "$run" "$wall" "out/demo/$run.txt" <<'PY'
import re, sys
run, wall, text = sys.argv[1], float(sys.argv[2]), open(sys.argv[3]).read()
m = re.search(r"recording: (\d+) of (\d+) published", text)
rec, pub = (int(m[1]), int(m[2])) if m else (0, -1)
ok = wall < 1.0 and rec == pub
print(f"| {run} | {wall:.2f} s | {rec} of {pub} | {'met' if ok else '**not met**'} |")
PY
done
