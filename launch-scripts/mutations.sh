#!/usr/bin/env bash
# Mutation checks: break a property the tests claim, on purpose, one at a time, and show that the
# test guarding it fails. Each mutation is a text replacement in one file (which must match
# exactly once); the file is restored from git afterwards, whatever happens. Each mutant is built
# whole (the workspace's binaries too: the system tests launch them) before its test runs, so a
# mutant that does not build is told apart from a test that failed. Prints a Markdown table, or
# with `--markdown FILE` writes it between FILE's `<!-- mutations -->` markers; exits non-zero if
# any mutation survived (its test still passed), did not apply or did not build. DDS tests run
# inside the loopback-only namespace. Takes about an hour (a rebuild each); ONLY=text runs the
# mutations whose name contains the text; --check only checks that each applies.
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
  "the plant stops reporting a zeroed thruster on /diagnostics @@ nodes/uvss_nodes/src/components/plant_simulator/report.rs @@ format!(\"thrusters zeroed by the watchdog: {names}\") @@ format!(\"thrusters off: {names}\") @@ -p uvss_nodes --test faults watchdogs"
  "a node leaves its rejections of linear.y uncounted @@ nodes/uvss_nodes/src/node/shell/log.rs @@ self.rejected.set(self.rejected.get() + 1); @@ self.rejected.set(self.rejected.get() + u64::from(!what.contains(\"linear.y\"))); @@ -p uvss_nodes --test hostile_input a_flood"
  "the recorder loses each DDS writer's 500th sample @@ nodes/uvss_nodes/src/components/recorder/dds.rs @@ || !seen.fresh(writer, id.sequence_number.into()) @@ || !seen.fresh(writer, id.sequence_number.into()) || i64::from(id.sequence_number) == 500 @@ -p uvss_nodes --test hostile_input a_flood"
  "figures draw the μ_max line as a point (its legend entry kept) @@ nodes/uvss_cli/src/plot.rs @@ [(x0, level.at), (x1, level.at)] @@ [(x0, level.at), (x0, level.at)] @@ -p uvss_cli --test bag figures_of_the_reference_bag"
  "the bag report leaves its figures out @@ nodes/uvss_cli/src/report.rs @@         page += &format!(\"<figure>\\n{}\\n</figure>\\n\", inline_svg(svg)); @@         let _ = svg; @@ -p uvss_cli --test bag the_reference_bag_report"
  "rejected inputs are not counted @@ nodes/uvss_nodes/src/node/shell/log.rs @@ self.rejected.set(self.rejected.get() + 1); @@ self.rejected.set(self.rejected.get()); @@ -p uvss_nodes --test hostile_input hostile_input_is_rejected"
  "the tuner raises C while μ is above μ_max @@ nodes/uvss_core/src/control/vss.rs @@ let mut rate = p.tuning_gain * (p.mu_max - mu.max(p.mu_floor)); @@ let mut rate = p.tuning_gain * (mu.max(p.mu_floor) - p.mu_max); @@ -p uvss --test paper ideal_thrusters_meet_the_paper_bounds"
  "the tuner never sees a stalled error @@ nodes/uvss_core/src/control/vss.rs @@ } else if st.sliding && t - st.min_error_at_s @@ } else if false && t - st.min_error_at_s @@ -p uvss_core --lib control::vss::tests::an_actuator_that_weakens"
  "an overshoot freezes C without backing it off @@ nodes/uvss_core/src/control/vss.rs @@ self.c = (self.c * p.back_off_factor).clamp(p.c_min, p.c_max); @@ self.c = self.c.clamp(p.c_min, p.c_max); @@ -p uvss_core --lib control::vss::tests::an_overshoot"
  "the tuner uses μ below its floor @@ nodes/uvss_core/src/control/vss.rs @@ (p.mu_max - mu.max(p.mu_floor)) @@ (p.mu_max - mu) @@ -p uvss_core --lib control::vss::tests::a_mu_far_below"
  "increases of C do not fade while s is held outside the band @@ nodes/uvss_core/src/control/vss.rs @@ rate *= self.meter.increase_allowance(t); @@ rate *= 1.0; @@ -p uvss_core --lib control::vss::tests::increases_of_c_fade"
  "the plant node integrates with one substep more than the core @@ nodes/uvss_nodes/src/components/plant_simulator.rs @@ plant.step(&run.applied, dt, suite.plant_substeps); @@ plant.step(&run.applied, dt, suite.plant_substeps + 1); @@ -p uvss_nodes --test lockstep_reproduces_core lockstep_light_equals_the_core_composed"
  "a respawned velocity controller starts from c_initial @@ nodes/uvss_nodes/src/components/velocity_controller.rs @@ controller.set_c(c); @@ let _ = c; @@ -p uvss_nodes --test faults killed_nodes"
  "derive leaves T_d out of k_u1 @@ nodes/uvss_core/src/derive.rs @@ k_u1: LOOP_GAIN * t_d_s * dof.inertia / k_d, @@ k_u1: LOOP_GAIN * dof.inertia / k_d, @@ -p uvss_core --lib derive::tests::the_derived_file_reads_back"
  "the allocator scales by the largest ratio, not the smallest @@ nodes/uvss_core/src/control/allocation.rs @@ .fold(1.0, f64::min); @@ .fold(1.0, f64::max); @@ -p uvss_core --lib control::allocation::tests::saturation_keeps"
  "the allocator clips each thruster to its limits instead of scaling all @@ nodes/uvss_core/src/control/allocation.rs @@ thrusts: thrusts.iter().map(|t| t * scale).collect(), @@ thrusts: thrusts.iter().zip(&self.limits).map(|(t, (lo, hi))| t.clamp(*lo, *hi)).collect(), @@ -p uvss_cli --test external bluerov2_through_the_allocator"
  "FRD odometry taken as FLU @@ nodes/uvss_core/src/external.rs @@ BodyFrame::Frd => std::array::from_fn(|i| v[i] * BODY_SIGN[i]), @@ BodyFrame::Frd => v, @@ -p uvss_cli --test external shoebox_heave_step_at_1khz"
  "the keystore's governance protects nothing (every ENCRYPT made NONE) @@ launch-scripts/make-keystore.sh @@ openssl smime -sign -in governance.xml @@ sed -i 's/ENCRYPT/NONE/' governance.xml; openssl smime -sign -in governance.xml @@ --features security -p uvss_nodes --test security"
  "the player plays at twice the asked rate @@ nodes/uvss_nodes/src/bag/play.rs @@ as f64 * 1e-9 / opts.rate) @@ as f64 * 1e-9 / opts.rate / 2.0) @@ -p uvss_nodes --test recorder sigterm_finishes"
  "the predictor's jerk does not fade in a hold @@ nodes/uvss_core/src/control/predictor.rs @@ let q = p.jerk_density * self.jerk_share(); @@ let q = p.jerk_density; @@ -p uvss_core --lib control::predictor::tests::a_hold_lengthens"
  "a missed manoeuvre leaves the predictor's covariance small @@ nodes/uvss_core/src/control/predictor.rs @@             self.p = self.p_full; @@             self.p = self.p; @@ -p uvss_core --lib control::predictor::tests::a_hold_lengthens"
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

out=
if [[ "${1:-}" == "--markdown" ]]; then out="${2:?--markdown needs a file}"; fi
if [[ -n "$out" && -n "${ONLY:-}" ]]; then
  echo "mutations.sh: --markdown writes the table of every mutation; leave ONLY out" >&2
  exit 2
fi
rows=("| mutation | test | result |" "|---|---|---|")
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
  cell="\`cargo test --release $test\`"
  if ! python3 - "$file" "$old" "$new" <<'PY'; then
import sys
path, old, new = sys.argv[1:]
text = open(path).read()
if text.count(old) != 1:
    sys.exit(f"{path}: the text to replace occurs {text.count(old)} times")
open(path, "w").write(text.replace(old, new))
PY
    rows+=("| $name | $cell | **did not apply** |")
    survived=1
    continue
  fi
  log="out/mutations/$(echo "$name" | tr -c 'a-zA-Z0-9' '_').log"
  # shellcheck disable=SC2086
  if ! { cargo build --release --workspace --bins && cargo test --release $test --no-run; } >"$log" 2>&1; then
    rows+=("| $name | $cell | **did not build** |")
    survived=1
  # shellcheck disable=SC2086
  elif launch-scripts/netns.sh cargo test --release $test -- --test-threads=1 >>"$log" 2>&1; then
    rows+=("| $name | $cell | **survived** (test passed) |")
    survived=1
  else
    rows+=("| $name | $cell | failed, as it must: $(grep -m1 -A1 'panicked at' "$log" | tail -1 | cut -c1-140 | tr '|' '/') |")
  fi
  echo "${rows[-1]}" >&2
  git checkout -- "$file"
  current=""
done
table=$(printf '%s\n' "${rows[@]}")
if [[ -n "$out" ]]; then
  stamp="Commit $(git rev-parse --short HEAD), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%Y-%m-%d); \`${ONLY:+ONLY=\"$ONLY\" }launch-scripts/mutations.sh --markdown $out\`"
  python3 launch-scripts/replace-table.py "$out" mutations "$stamp" "$table"
else
  echo "$table"
fi
exit $survived
