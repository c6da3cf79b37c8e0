#!/usr/bin/env bash
# Mutation checks: break a property the tests claim, on purpose, one at a time, and show that the
# test guarding it fails. Each mutation is a text replacement in one file (which must match
# exactly once); the file is restored from git afterwards, whatever happens. Prints a Markdown
# table; exits non-zero if any mutation survived (its test still passed) or did not apply.
# DDS tests run inside the loopback-only namespace. Takes about 20 minutes (a rebuild each);
# ONLY=text runs the mutations whose name contains the text; --check only checks that each applies.
set -uo pipefail
cd "$(dirname "$0")/.."
mkdir -p out/mutations
current=""
trap '[ -n "$current" ] && git checkout -- "$current"' EXIT

# name @@ file @@ old text @@ new text @@ test (cargo test arguments after --release)
mutations=(
  "a NaN thruster command at step 700 @@ nodes/uvss_nodes/src/components/thruster_controller.rs @@                 command: out.command, @@                 command: if k == 700 { f64::NAN } else { out.command }, @@ -p uvss_nodes --test hostile_input a_flood"
  "the recorder drops the first message of every batch @@ nodes/uvss_nodes/src/bag/writer.rs @@                 for m in &batch.messages { @@                 for m in batch.messages.iter().skip(1) { @@ -p uvss_nodes --test recorder a_recorded_run"
  "the recorder reports one message more flushed than it flushed @@ nodes/uvss_nodes/src/bag/writer.rs @@ flushed.store(handed, Ordering::Relaxed); @@ flushed.store(handed + 1, Ordering::Relaxed); @@ -p uvss_nodes --test recorder sigkill"
  "the Cyclone peer reads no odometry @@ tests/peer/interop_peer.py @@ Topic(dp, \"rt/uuv/odometry\", Odometry) @@ Topic(dp, \"rt/uuv/no_odometry\", Odometry) @@ -p uvss_nodes --test interop_cyclone composed_suite_light"
  "the plant stops reporting a zeroed thruster on /diagnostics @@ nodes/uvss_nodes/src/components/plant_simulator.rs @@ format!(\"thrusters zeroed by the watchdog: {names}\") @@ format!(\"thrusters off: {names}\") @@ -p uvss_nodes --test faults watchdogs"
  "a node leaves its rejections of linear.y uncounted @@ nodes/uvss_nodes/src/node/shell/log.rs @@ self.rejected.set(self.rejected.get() + 1); @@ self.rejected.set(self.rejected.get() + u64::from(!what.contains(\"linear.y\"))); @@ -p uvss_nodes --test hostile_input a_flood"
  "the recorder loses each DDS writer's 500th sample @@ nodes/uvss_nodes/src/components/recorder/dds.rs @@ || !seen.fresh(writer, id.sequence_number.into()) @@ || !seen.fresh(writer, id.sequence_number.into()) || i64::from(id.sequence_number) == 500 @@ -p uvss_nodes --test hostile_input a_flood"
  "figures draw the μ_max line as a point (its legend entry kept) @@ nodes/uvss_cli/src/plot.rs @@ [(x0, level.at), (x1, level.at)] @@ [(x0, level.at), (x0, level.at)] @@ -p uvss_cli --test bag figures_of_the_reference_bag"
  "the bag report leaves its figures out @@ nodes/uvss_cli/src/report.rs @@         page += &format!(\"<figure>\\n{}\\n</figure>\\n\", inline_svg(svg)); @@         let _ = svg; @@ -p uvss_cli --test bag the_reference_bag_report"
  "rejected inputs are not counted @@ nodes/uvss_nodes/src/node/shell/log.rs @@ self.rejected.set(self.rejected.get() + 1); @@ self.rejected.set(self.rejected.get()); @@ -p uvss_nodes --test hostile_input hostile_input_is_rejected"
)

# --check: only that every mutation's text occurs exactly once in its file (no build, a second):
# the test command runs it, so a refactor that moves a mutated line fails at once.
if [[ "${1:-}" == "--check" ]]; then
  bad=0
  for m in "${mutations[@]}"; do
    name=${m%% @@ *}; rest=${m#* @@ }
    file=${rest%% @@ *}; rest=${rest#* @@ }
    old=${rest%% @@ *}
    if ! python3 - "$file" "$old" <<'PY'; then
import sys
path, old = sys.argv[1:]
try:
    n = open(path).read().count(old)
except OSError as e:
    sys.exit(f"{path}: {e.strerror}")
if n != 1:
    sys.exit(f"{path}: the text to replace occurs {n} times")
PY
      echo "mutations.sh --check: \"$name\" does not apply" >&2
      bad=1
    fi
  done
  [[ $bad == 0 ]] && echo "mutations.sh --check: all ${#mutations[@]} mutations apply"
  exit $bad
fi

echo "| mutation | test | result |"
echo "|---|---|---|"
survived=0
for m in "${mutations[@]}"; do
  name=${m%% @@ *}; rest=${m#* @@ }
  # ONLY=text runs just the mutations whose name contains it.
  [[ -n "${ONLY:-}" && "$name" != *"$ONLY"* ]] && continue
  file=${rest%% @@ *}; rest=${rest#* @@ }
  old=${rest%% @@ *}; rest=${rest#* @@ }
  new=${rest%% @@ *}; test=${rest#* @@ }
  if ! git diff --quiet -- "$file"; then
    echo "mutations.sh: $file has changes of yours; commit them first (it is restored from git)" >&2
    exit 2
  fi
  current=$file
  if ! python3 - "$file" "$old" "$new" <<'PY'; then
import sys
path, old, new = sys.argv[1:]
text = open(path).read()
if text.count(old) != 1:
    sys.exit(f"{path}: the text to replace occurs {text.count(old)} times")
open(path, "w").write(text.replace(old, new))
PY
    echo "| $name | \`cargo test --release $test\` | **did not apply** |"
    survived=1
    continue
  fi
  log="out/mutations/$(echo "$name" | tr -c 'a-zA-Z0-9' '_').log"
  # shellcheck disable=SC2086
  if launch-scripts/netns.sh cargo test --release $test -- --test-threads=1 >"$log" 2>&1; then
    echo "| $name | \`cargo test --release $test\` | **survived** (test passed) |"
    survived=1
  else
    echo "| $name | \`cargo test --release $test\` | failed, as it must: $(grep -m1 -A1 'panicked at' "$log" | tail -1 | cut -c1-140 | tr '|' '/') |"
  fi
  git checkout -- "$file"
  current=""
done
exit $survived
