#!/usr/bin/env bash
# The multirate law over DDS on a vehicle uvss did not write: shoeboxpy's Shoebox behind the
# Cyclone bridge (tests/peer/vehicle_bridge.py) in sim time, the suite `uvss launch --vehicle
# external` composed, inside a loopback-only network namespace. Rows: odometry at 50 Hz exact
# with and without the `sensors` block (multirate against plain law), and 50 Hz odometry with
# noise plus a 200 Hz IMU in surge, heave and yaw. Prints a Markdown table of the model's true
# overshoot and static error and the tuner's C and μ_final; with `--markdown FILE` it replaces
# the table between FILE's `<!-- sensing-dds -->` markers.
#   launch-scripts/sensing-dds.sh [--markdown docs/sensing.md]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${UVSS_IN_NETNS:-}" != 1 ]; then exec launch-scripts/netns.sh "$0" "$@"; fi
out=""
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; fi
cargo build --release --locked -q
bridge=tests/peer/vehicle_bridge.py
noise="--velocity-noise 0.005 --angular-noise 0.002 --imu-rate 200 --imu-noise 0.02 --imu-gyro-noise 0.002"
rows=(
  "odometry 50 Hz exact, plain law (no sensors block)|surge=0.5@1.0||"
  "odometry 50 Hz exact, multirate law|surge=0.5@1.0|--sensors|"
  "50 Hz σ 5 mm/s, 0.002 rad/s + IMU 200 Hz σ_a 0.02, σ_ω 0.002|surge=0.5@1.0|--sensors $noise|$noise"
  "ditto|heave=0.2@1.0|--sensors $noise|$noise"
  "ditto|yaw=0.3@1.0|--sensors $noise|$noise"
)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in "${!rows[@]}"; do
  IFS='|' read -r _ step describe extra <<<"${rows[$i]}"
  d="$tmp/$i"
  mkdir -p "$d"
  # shellcheck disable=SC2086 # the options are words
  python3 "$bridge" describe --vehicle shoebox --rate 50 --step "$step" $describe >"$d/vehicle.yaml"
  target/release/uvss params derive "$d/vehicle.yaml" >"$d/params.yaml"
  target/release/uvss launch --vehicle external --json --duration 5 --layout composed \
    --params "$d/params.yaml" --logs "$d/logs" >"$d/suite.json" 2>"$d/suite.err" &
  suite=$!
  # shellcheck disable=SC2086
  python3 "$bridge" run --vehicle shoebox --rate 50 --duration 5 --step "$step" $extra >"$d/truth.json"
  wait "$suite"
done
table=$(python3 - "$tmp" "${rows[@]}" <<'PY'
import json, sys
tmp, rows = sys.argv[1], sys.argv[2:]
print("| feedback | step | overshoot | static error | C | μ_final | late steps |")
print("|---|---|---|---|---|---|---|")
for i, row in enumerate(rows):
    name, step = row.split("|")[:2]
    truth = json.load(open(f"{tmp}/{i}/truth.json"))
    suite = json.load(open(f"{tmp}/{i}/suite.json"))
    dof = step.split("=")[0]
    t = truth["steps"][0]
    tuned = max((r for r in suite["steps"] if r["dof"] == dof), key=lambda r: r["cycles"])
    print(f"| {name} | {step.split('@')[0]} | {100*t['overshoot']:.2f} % | {100*t['static_error']:.2f} % "
          f"| {tuned['c_final']:.2f} | {tuned['mu_final']:.3f} | {truth['late_steps']} |")
PY
)
stamp="Commit $(git rev-parse --short HEAD), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%Y-%m-%d); \`launch-scripts/sensing-dds.sh --markdown docs/sensing.md\`, seed 1."
if [[ -z "$out" ]]; then
  printf '%s\n\n%s\n' "$stamp" "$table"
  exit 0
fi
python3 launch-scripts/replace-table.py "$out" sensing-dds "$stamp" "$table"
