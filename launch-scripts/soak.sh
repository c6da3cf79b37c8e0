#!/usr/bin/env bash
# Soak, inside a loopback-only network namespace: the suite in realtime at 1 kHz for 30 minutes
# (SOAK_SECONDS) with the recorder on, a surge step at 0.5 s. Prints a Markdown table of the
# launcher's JSON (out/soak/soak.json): the children's memory in the second and in the last minute,
# the plant's missed steps, and C when adaptation froze against C at the end, with the targets. The bag is split every 300 s, as a long `ros2 bag record`
# is (`--max-bag-duration`): an MCAP file's chunk index stays in memory until the file ends,
# about 1.2 KB per second of recording here, which an unsplit 30-minute bag adds to the growth.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
rm -rf out/soak/bag
mkdir -p out/soak
launch-scripts/netns.sh target/release/uvss launch --json --mode realtime --thrusters ideal \
  --step surge=-1@0.5 --duration "${SOAK_SECONDS:-1800}" --record out/soak/bag --record-arg --max-bag-duration --record-arg "${SOAK_SPLIT_SECONDS:-300}" \
  --logs out/soak/logs > out/soak/soak.json
python3 launch-scripts/bench_tables.py soak out/soak/soak.json
