#!/usr/bin/env bash
# The multirate law over DDS on vehicles uvss did not write: shoeboxpy's Shoebox and
# auv-sim-bench's AUV behind the Cyclone bridge (tests/peer/vehicle_bridge.py) in sim time, the suite `uvss launch --vehicle
# external` composed, inside a loopback-only network namespace. Rows: odometry at 50 Hz exact
# with and without the `sensors` block (multirate against plain law), and 50 Hz odometry with
# noise plus a 200 Hz IMU in surge, heave and yaw; auv-sim-bench with its DVL at 8 Hz (5 mm/s)
# and its IMU at 100 Hz, its linear steps after 5 s at rest (the accelerometer's offset is
# found from the DVL first). Each run ends 8 s after its step (the static error is the
# last 0.2 s's, once the estimator's memory has grown in the hold). Prints a Markdown table of the model's true
# overshoot and static error and the tuner's C and μ_final; with `--markdown FILE` it replaces
# the table between FILE's `<!-- sensing-dds -->` markers. SEED (default 1) seeds the bridge's
# noise.
#   [SEED=N] launch-scripts/sensing-dds.sh [--markdown docs/sensing.md]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${UVSS_IN_NETNS:-}" != 1 ]; then exec launch-scripts/netns.sh "$0" "$@"; fi
out=""
seed=${SEED:-1}
[[ $seed =~ ^[0-9]+$ ]] || { echo "$0: SEED \`$seed\` is not a whole number" >&2; exit 2; }
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; fi
cargo build --release --locked -q
bridge=tests/peer/vehicle_bridge.py
noise="--velocity-noise 0.005 --angular-noise 0.002 --imu-rate 200 --imu-noise 0.02 --imu-gyro-noise 0.002"
asb="--velocity-noise 0.005 --imu-rate 100"
# name|vehicle|odometry rate|step|describe options|run options
rows=(
  "Shoebox, odometry 50 Hz exact, plain law (no sensors block)|shoebox|50|surge=0.5@1.0||"
  "Shoebox, odometry 50 Hz exact, multirate law|shoebox|50|surge=0.5@1.0|--sensors|"
  "Shoebox, 50 Hz σ 5 mm/s, 0.002 rad/s + IMU 200 Hz σ_a 0.02, σ_ω 0.002|shoebox|50|surge=0.5@1.0|--sensors $noise|$noise"
  "ditto|shoebox|50|heave=0.2@1.0|--sensors $noise|$noise"
  "ditto|shoebox|50|yaw=0.3@1.0|--sensors $noise|$noise"
  "auv-sim-bench, DVL 8 Hz σ 5 mm/s + its IMU 100 Hz|auv-sim-bench|8|surge=0.3@5.0|--sensors $asb|$asb"
  "ditto|auv-sim-bench|8|heave=0.2@5.0|--sensors $asb|$asb"
  "ditto|auv-sim-bench|8|yaw=0.3@1.0|--sensors $asb|$asb"
)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in "${!rows[@]}"; do
  IFS='|' read -r _ vehicle rate step describe extra <<<"${rows[$i]}"
  d="$tmp/$i"
  mkdir -p "$d"
  duration=$(awk -v at="${step#*@}" 'BEGIN { print at + 8 }')
  # shellcheck disable=SC2086 # the options are words
  python3 "$bridge" describe --vehicle "$vehicle" --rate "$rate" --step "$step" $describe >"$d/vehicle.yaml"
  target/release/uvss params derive "$d/vehicle.yaml" >"$d/params.yaml"
  target/release/uvss launch --vehicle external --json --duration "$duration" --layout composed \
    --params "$d/params.yaml" --logs "$d/logs" >"$d/suite.json" 2>"$d/suite.err" &
  suite=$!
  # shellcheck disable=SC2086
  python3 "$bridge" run --vehicle "$vehicle" --rate "$rate" --duration "$duration" --step "$step" \
    --seed "$seed" $extra >"$d/truth.json"
  wait "$suite"
done
table=$(python3 - "$tmp" "${rows[@]}" <<'PY'
import json, sys
tmp, rows = sys.argv[1], sys.argv[2:]
print("| feedback | step | overshoot | static error | C | μ_final | late steps |")
print("|---|---|---|---|---|---|---|")
for i, row in enumerate(rows):
    name, _, _, step = row.split("|")[:4]
    truth = json.load(open(f"{tmp}/{i}/truth.json"))
    suite = json.load(open(f"{tmp}/{i}/suite.json"))
    dof = step.split("=")[0]
    t = truth["steps"][0]
    tuned = max((r for r in suite["steps"] if r["dof"] == dof), key=lambda r: r["cycles"])
    print(f"| {name} | {step.split('@')[0]} | {100*t['overshoot']:.2f} % | {100*t['static_error']:.2f} % "
          f"| {tuned['c_final']:.2f} | {tuned['mu_final']:.3f} | {truth['late_steps']} |")
PY
)
stamp="Commit $(git rev-parse --short HEAD), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%Y-%m-%d); \`SEED=$seed launch-scripts/sensing-dds.sh --markdown docs/sensing.md\`."
if [[ -z "$out" ]]; then
  printf '%s\n\n%s\n' "$stamp" "$table"
  exit 0
fi
python3 launch-scripts/replace-table.py "$out" sensing-dds "$stamp" "$table"
