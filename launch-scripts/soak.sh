#!/usr/bin/env bash
# Soak, inside a loopback-only network namespace: the suite in realtime at 1 kHz for 30 minutes
# (SOAK_SECONDS) with the recorder on, a surge step at 0.5 s. Prints the launcher's JSON: the
# children's memory in the second and in the last minute, the plant's missed steps, and C when
# adaptation froze against C at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
rm -rf out/soak/bag
mkdir -p out/soak
launch-scripts/netns.sh target/release/uvss launch --json --mode realtime --thrusters ideal \
  --step surge=-1@0.5 --duration "${SOAK_SECONDS:-1800}" --record out/soak/bag --logs out/soak/logs
