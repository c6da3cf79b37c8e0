#!/usr/bin/env bash
# One test run again and again, inside a loopback-only network namespace, optionally beside two
# CPU-bound loops (this script's own, ended by their PIDs): how often a DDS test passes when
# its messages are delivered in other orders. Prints each run's result and the numbers its
# output gives for KEYS (JSON keys, default overshoot,c_final,mu_final: the external tests'
# bridge and suite lines), each named by its line, its step's DOF and its key, then the
# passes and, for each, its range and how many distinct values it took. Exits 1 unless every
# run passed.
#
#   repeat-test.sh [--loaded] RUNS PACKAGE TEST FILTER
#   e.g. repeat-test.sh --loaded 48 uvss_cli external bad_imu
set -uo pipefail
cd "$(dirname "$0")/.."
loaded=0
if [[ "${1:-}" == "--loaded" ]]; then loaded=1; shift; fi
[[ $# -eq 4 ]] || { echo "usage: $0 [--loaded] RUNS PACKAGE TEST FILTER" >&2; exit 2; }
runs=$1 package=$2 test=$3 filter=$4
[[ $runs =~ ^[1-9][0-9]*$ ]] || { echo "$0: RUNS \`$runs\` is not a positive count" >&2; exit 2; }
keys=${KEYS:-overshoot,c_final,mu_final}
cargo test --locked -q -p "$package" --test "$test" --no-run || exit 2
loops=()
outputs=$(mktemp -d)
trap '[[ ${#loops[@]} -gt 0 ]] && kill "${loops[@]}" 2>/dev/null; rm -rf "$outputs"' EXIT
if [[ $loaded == 1 ]]; then
  bash -c 'while :; do :; done' & loops+=($!)
  bash -c 'while :; do :; done' & loops+=($!)
fi
for n in $(seq 1 "$runs"); do
  launch-scripts/netns.sh cargo test --locked -q -p "$package" --test "$test" "$filter" \
    -- --test-threads=1 --nocapture >"$outputs/$n.log" 2>&1
  echo $? >"$outputs/$n.rc"
done
python3 - "$outputs" "$runs" "$keys" <<'EOF'
import json, pathlib, re, sys
outputs, runs, keys = pathlib.Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3].split(",")
passed, seen = 0, {}
for n in range(1, runs + 1):
    log = (outputs / f"{n}.log").read_text(errors="replace")
    ok = (outputs / f"{n}.rc").read_text().strip() == "0"
    passed += ok
    values = {}
    # Each `NAME: bridge|suite JSON` line the external tests print; a figure is named by the
    # line, the step's DOF and its key, so that runs whose tables differ elsewhere still line up.
    for name, kind, text in re.findall(r"^(\S+): (bridge|suite) (.*)$", log, re.M):
        def walk(node, dof=""):
            if isinstance(node, list):
                for item in node:
                    walk(item, dof)
            elif isinstance(node, dict):
                dof = node.get("dof", dof)
                for k, v in node.items():
                    if k in keys and not isinstance(v, (dict, list)):
                        run_name = re.sub(r"^.*/uvss-external-|-[0-9]+$", "", name)
                        label = f"{run_name} {kind} {dof} {k}".replace("  ", " ")
                        while label in values:
                            label += "'"
                        # serde_json writes a non-finite number as null.
                        values[label] = float("nan") if v is None else float(v)
                    else:
                        walk(v, dof)
        try:
            walk(json.loads(text))
        except (ValueError, TypeError):
            pass
    for label, v in values.items():
        seen.setdefault(label, []).append(v)
    print(f"run {n}: {'ok' if ok else 'FAILED'} {json.dumps(values)}")
print(f"{passed} of {runs} passed")
for k, v in seen.items():
    print(f"{k}: {min(v)!r} to {max(v)!r} ({len(v)} runs, {len(set(map(repr, v)))} distinct)")
sys.exit(0 if passed == runs else 1)
EOF
