#!/usr/bin/env bash
# The law at a vehicle's rates and noise, side by side: the plain law (once per control message)
# against the multirate law (1 kHz on the predictor between messages), the paper's light and
# heavy surge step (quadratic drag, ideal thrusters; the heavy vehicle on the light vehicle's gains
# and description), from `uvss paper`. Prints a Markdown table; with `--markdown FILE` it replaces
# the table between FILE's `<!-- sensing-table -->` markers instead.
#   launch-scripts/sensing-table.sh [--markdown docs/sensing.md]
set -euo pipefail
cd "$(dirname "$0")/.."
out=""
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; fi
cargo build --release --locked -q -p uvss_cli
uvss=target/release/uvss
rows=(
  "1 kHz, exact|--rate 1000"
  "200 Hz, exact|--rate 200"
  "100 Hz, exact|--rate 100"
  "50 Hz, exact|--rate 50"
  "30 Hz, exact|--rate 30"
  "50 Hz, σ_v 5 mm/s, no dv/dt|--rate 50 --odometry-noise 0.005"
  "50 Hz, σ_v 5 mm/s + IMU 200 Hz σ_a 0.02|--rate 50 --odometry-noise 0.005 --imu-rate 200 --imu-noise 0.02"
  "30 Hz, σ_v 5 mm/s + IMU 100 Hz σ_a 0.02|--rate 30 --odometry-noise 0.005 --imu-rate 100 --imu-noise 0.02"
)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in "${!rows[@]}"; do
  args=${rows[$i]#*|}
  for law in plain multirate; do
    # shellcheck disable=SC2086 # the row's options are words
    "$uvss" paper $args --law "$law" --json --out "$tmp/out" >"$tmp/$i.$law.json"
  done
done
table=$(python3 - "$tmp" "${rows[@]}" <<'PY'
import json, sys
tmp, rows = sys.argv[1], sys.argv[2:]
def cell(r):
    return f"{r['c_final']:.2f} / {r['mu_final']:.3f} / {100*r['overshoot']:.2f} % / {100*r['static_error']:.3f} %"
print("| feedback | law | light: C / μ_final / overshoot / static error | heavy: C / μ_final / overshoot / static error |")
print("|---|---|---|---|")
for i, row in enumerate(rows):
    name = row.split("|")[0]
    for law in ("plain", "multirate"):
        runs = json.load(open(f"{tmp}/{i}.{law}.json"))
        pick = {r["vehicle"]: r for r in runs if r["drag"] == "quadratic" and r["thruster"] == "ideal"}
        print(f"| {name} | {law} | {cell(pick['light'])} | {cell(pick['heavy'])} |")
PY
)
stamp="Commit $(git rev-parse --short HEAD), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%Y-%m-%d); \`launch-scripts/sensing-table.sh --markdown docs/sensing.md\`, seed 1."
if [[ -z "$out" ]]; then
  printf '%s\n\n%s\n' "$stamp" "$table"
  exit 0
fi
python3 launch-scripts/replace-table.py "$out" sensing-table "$stamp" "$table"
