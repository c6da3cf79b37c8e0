#!/usr/bin/env bash
# The test command (`.ci/run`) on fresh clones of one commit, one run after another: each run a
# new clone with a new target directory, so the build is timed too. LOADS is one word per run:
# `none`, or `loaded` for a run beside two CPU-bound loops (this script's own, ended by their
# PIDs). Stops at the first red run. Prints a Markdown table, or with --markdown FILE writes it
# between FILE's `<!-- test-command-runs -->` markers. Each run's log is kept in
# out/test-command-runs/.
#
#   test-command-runs.sh [--markdown FILE] COMMIT LOAD...
#   e.g. test-command-runs.sh --markdown docs/testing.md HEAD none none none loaded loaded loaded
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; shift 2; fi
commit=$(git rev-parse --short "${1:?usage: $0 [--markdown FILE] COMMIT LOAD...}") || exit 2
shift
loads="$*"
[[ $# -gt 0 ]] || { echo "$0: name at least one run's load (none or loaded)" >&2; exit 2; }
for load in "$@"; do
  [[ $load == none || $load == loaded ]] || { echo "$0: load $load: none or loaded" >&2; exit 2; }
done
mkdir -p out/test-command-runs
clone=$(mktemp -d)
loops=()
trap '[[ ${#loops[@]} -gt 0 ]] && kill "${loops[@]}" 2>/dev/null; rm -rf "$clone"' EXIT
rows=("| commit | load | result | wall |" "|---|---|---|---|")
# After every run, so that the runs so far are written even if a later one is cut short.
write_table() {
  local table
  table=$(printf '%s\n' "${rows[@]}")
  if [[ -n "$out" ]]; then
    local stamp
    stamp="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%Y-%m-%d); \`launch-scripts/test-command-runs.sh --markdown $out $commit $loads\`: each run a fresh clone with a fresh target directory (the build included); \"loaded\" is beside two \`while :; do :; done\` loops"
    python3 launch-scripts/replace-table.py "$out" test-command-runs "$stamp" "$table" >/dev/null
  else
    echo "$table"
  fi
}
red=0
n=0
for load in "$@"; do
  n=$((n + 1))
  rm -rf "$clone" && git clone -q "$root" "$clone" && git -C "$clone" checkout -q "$commit" || exit 2
  if [[ $load == loaded ]]; then
    bash -c 'while :; do :; done' & loops+=($!)
    bash -c 'while :; do :; done' & loops+=($!)
  fi
  log=$root/out/test-command-runs/$n-$load.log
  start=$(date +%s)
  (cd "$clone" && CI=true bash .ci/run) >"$log" 2>&1
  rc=$?
  wall=$(($(date +%s) - start))
  [[ ${#loops[@]} -gt 0 ]] && kill "${loops[@]}" && loops=()
  passed=$(grep -o '[0-9]* passed' "$log" | awk '{s += $1} END {print s + 0}')
  failed=$(grep -o '[0-9]* failed' "$log" | awk '{s += $1} END {print s + 0}')
  rows+=("| $commit | $load | $passed passed, $failed failed (exit $rc) | $(sed ':a;s/\B[0-9]\{3\}\>/,&/;ta' <<<"$wall") s |")
  echo "${rows[-1]}" >&2
  write_table
  if [[ $rc != 0 ]]; then red=1; break; fi
done
exit $red
