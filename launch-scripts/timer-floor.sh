#!/usr/bin/env bash
# What this machine's scheduler allows a 1 kHz loop, without uvss: cyclictest (Debian's
# rt-tests) runs one SCHED_FIFO thread waking every 1 ms for TIMER_FLOOR_LOOPS periods (default
# 20000), first on the idle machine, then with a SCHED_IDLE busy loop on each CPU (which keeps
# the vCPUs from halting between wake-ups). Prints, for each, the share of wake-ups that came at
# least 200 µs, 500 µs and 1 ms late, and the steal time /proc/stat counted meanwhile. No DDS.
set -euo pipefail
command -v cyclictest > /dev/null || apt-get install -y -q rt-tests > /dev/null
loops=${TIMER_FLOOR_LOOPS:-20000}
dir=$(mktemp -d)
busy=()
trap 'kill "${busy[@]}" 2>/dev/null || true; rm -rf "$dir"' EXIT
measure() {
  local label=$1
  grep '^cpu ' /proc/stat > "$dir/before"
  cyclictest -m -p 50 -i 1000 -l "$loops" -q -h 2000 --histfile="$dir/hist" > /dev/null 2>&1
  grep '^cpu ' /proc/stat > "$dir/after"
  python3 - "$dir" "$label" <<'PY'
import sys
d, label = sys.argv[1], sys.argv[2]
hist, over = {}, 0
for line in open(f"{d}/hist"):
    if line.startswith("# Histogram Overflows"):
        over = int(line.split()[-1])
    elif not line.startswith("#") and len(line.split()) >= 2:
        us, n = line.split()[:2]
        hist[int(us)] = int(n)
total = sum(hist.values()) + over
late = lambda us: 100 * (sum(n for k, n in hist.items() if k >= us) + over) / total
a = [int(x) for x in open(f"{d}/before").read().split()[1:]]
b = [int(x) for x in open(f"{d}/after").read().split()[1:]]
delta = [y - x for x, y in zip(a, b)]
print(f"| {label} | {total} | {late(200):.3f} % | {late(500):.3f} % | {late(1000):.3f} % | "
      f"{100 * delta[7] / sum(delta[:8]):.2f} % |")
PY
}
echo "| machine | wake-ups | ≥ 200 µs late | ≥ 500 µs late | ≥ 1 ms late | steal |"
echo "|---|---|---|---|---|---|"
measure "idle"
for cpu in $(seq 0 $(( $(nproc) - 1 ))); do
  taskset -c "$cpu" chrt -i 0 sh -c 'while :; do :; done' &
  busy+=($!)
done
measure "a SCHED_IDLE busy loop on each CPU"
