#!/usr/bin/env bash
# The project's checks, as CI runs them: formatting, lints, every test. Cargo fetches the crates
# the tests need; nothing else is required yet. Tests run inside a loopback-only network
# namespace (launch-scripts/netns.sh) so that any DDS traffic they start stays on this machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --all-targets --workspace --locked -- -D warnings
launch-scripts/netns.sh cargo test --workspace --locked
