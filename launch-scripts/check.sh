#!/usr/bin/env bash
# The project's checks, as CI runs them: formatting, lints, every test. Cargo fetches the crates;
# pip installs the Cyclone DDS Python binding (the non-Rust DDS peer of the interop tests),
# mcap-ros2-support (the MCAP ecosystem's ROS 2 decoder) and rosbags (a rosbag2 reader), which
# must read the suite's bags. The
# tests run inside a loopback-only network namespace (launch-scripts/netns.sh) so that no DDS
# traffic they start can leave this machine, and one at a time, so that two suites never share
# a DDS domain (and the 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
# netns.sh needs ip and unshare; the tests use pkill/pgrep. Debian images have them; a bare one
# gets them here.
# The DDS Security build needs OpenSSL's development files and pkg-config; the keystore script
# the openssl command.
# The bag report's test renders the page in Debian's headless Chromium. The RustDDS patch check
# fetches the pristine crate with curl and applies the queue with patch.
if ! command -v ip >/dev/null || ! command -v unshare >/dev/null || ! command -v pkill >/dev/null \
  || ! command -v openssl >/dev/null || ! command -v pkg-config >/dev/null \
  || ! dpkg -s libssl-dev >/dev/null 2>&1 || ! command -v chromium >/dev/null \
  || ! command -v curl >/dev/null || ! command -v patch >/dev/null; then
  apt-get update -qq && apt-get install -y -qq iproute2 util-linux procps openssl pkg-config libssl-dev \
    chromium curl patch
fi
python3 -m pip install --quiet --disable-pip-version-check cyclonedds==11.0.1 mcap-ros2-support==0.6.0 rosbags==0.11.9 numpy
# The external-vehicle tests' vehicle model (shoeboxpy's 6-DOF Shoebox): its model needs only
# numpy; its declared scipy and matplotlib serve its plotting, which the bridge does not use.
python3 -m pip install --quiet --disable-pip-version-check --no-deps shoeboxpy==1.0.0
# auv-sim-bench's AUV (its dynamics.py is numpy only; its ROS node, which the bridge replaces,
# needs rclpy).
python3 -m pip install --quiet --disable-pip-version-check --no-deps auv-sim-bench==0.1.2
# Every mutation of launch-scripts/mutations.sh still applies (a refactor that moves a mutated
# line fails here, before any build).
launch-scripts/mutations.sh --check
# vendor/rustdds and vendor/ros2-client are exactly their pristine crates.io releases plus
# vendor/rustdds-patches and vendor/ros2-client-patches, in order.
launch-scripts/vendor-patches.sh check
cargo fmt --all -- --check
cargo clippy --all-targets --workspace --locked -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked
# Tests that retry a run say so in this file (nodes/uvss_nodes/tests/common: `note`), printed
# after the tests.
notes=target/tmp/test-notes.log
rm -f "$notes"
launch-scripts/netns.sh cargo test --workspace --locked -- --test-threads=1
if [ -s "$notes" ]; then echo "notes of the tests:"; cat "$notes"; fi
# RustDDS's own unit tests on the vendored copy (patch 0000 keeps the dev-dependencies they use;
# vendor/rustdds/Cargo.lock pins them). Its sockets stay in the namespace like ours, which has no
# route to crates.io: its dev-dependencies are fetched first.
cargo fetch --manifest-path vendor/rustdds/Cargo.toml --locked
launch-scripts/netns.sh cargo test --manifest-path vendor/rustdds/Cargo.toml --lib --locked \
  --target-dir target
# The DDS Security build: its lints and its end-to-end test (nodes/uvss_nodes/tests/security.rs).
# Last, since it rebuilds the node binaries with the feature.
cargo clippy -p uvss_nodes --features security --all-targets --locked -- -D warnings
launch-scripts/netns.sh cargo test -p uvss_nodes --features security --locked --test security \
  -- --test-threads=1
