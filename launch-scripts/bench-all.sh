#!/usr/bin/env bash
# Runs the benchmarks, one script each, and prints their Markdown tables; with `--markdown FILE`
# each table replaces the one between FILE's `<!-- bench-NAME -->` markers, under one stamp line
# (commit, CPU model, cores, date, the command with the settings it ran with), so a rerun leaves
# one table per benchmark. NAMEs (default all, in this order): core suite fleet soak
# launcher-memory demo recorder timer-floor. Each script's own settings (REALTIME_SECONDS,
# FLEET_MAX, SOAK_SECONDS, ...) pass through the environment and appear in the stamp. A run of
# every benchmark into a file also writes README.md's headline figures from their JSON in out/.
#   launch-scripts/bench-all.sh [--markdown docs/benchmarks.md] [NAME ...]
set -euo pipefail
cd "$(dirname "$0")/.."
out=
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; shift 2; fi
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(core suite fleet soak launcher-memory demo recorder timer-floor)
declare -A script=([core]=bench-core.sh [suite]=bench-suite.sh [fleet]=bench-fleet.sh
  [soak]=soak.sh [launcher-memory]=launcher-memory.sh [demo]=bench-demo.sh
  [recorder]=bench-recorder.sh [timer-floor]=timer-floor.sh)
# The settings each script reads, for the stamp.
declare -A settings=([core]="CORE_STEPS" [suite]="LAYOUTS LOCKSTEP_SECONDS REALTIME_SECONDS MULTIRATE_RATES LOAD_SECONDS"
  [fleet]="FLEET_MAX FLEET_SECONDS" [soak]="SOAK_SECONDS SOAK_SPLIT_SECONDS"
  [launcher-memory]="RUN_SECONDS SAMPLE_SECONDS" [demo]="" [recorder]="BENCH_SECONDS"
  [timer-floor]="TIMER_FLOOR_LOOPS")
for name in "${names[@]}"; do
  [ -n "${script[$name]:-}" ] || { echo "bench-all.sh: no benchmark named $name" >&2; exit 2; }
done
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
for name in "${names[@]}"; do
  env_used=""
  for v in ${settings[$name]}; do [ -n "${!v:-}" ] && env_used+="$v=\"${!v}\" "; done
  table=$(launch-scripts/"${script[$name]}")
  stamp="Commit $(git rev-parse --short HEAD), $cpu, $(nproc) cores, $(date -u +%Y-%m-%d); \`${env_used}launch-scripts/${script[$name]}\`"
  if [ -n "$out" ]; then
    python3 launch-scripts/replace-table.py "$out" "bench-$name" "$stamp" "$table"
  else
    printf '%s\n\n%s\n\n' "$stamp" "$table"
  fi
done
if [ -n "$out" ] && [ $# -eq 0 ]; then
  # On its own line, so that a failure stops the script (set -e) instead of emptying the table.
  headline=$(python3 launch-scripts/bench_tables.py headline out)
  python3 launch-scripts/replace-table.py README.md bench-headline \
    "Commit $(git rev-parse --short HEAD), $cpu, $(nproc) cores, $(date -u +%Y-%m-%d); \`launch-scripts/bench-all.sh --markdown docs/benchmarks.md\`" \
    "$headline"
fi
