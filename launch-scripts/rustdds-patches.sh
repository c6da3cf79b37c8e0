#!/usr/bin/env bash
# vendor/rustdds is the crates.io release rustdds 0.15.1 with uvss's changes (PATCHED.md);
# vendor/rustdds-patches holds the same changes as a queue of numbered patches over the pristine
# release: 0000 trims Cargo.toml to the library and its unit tests, 0001..0011 are PATCHED.md's
# eleven changes in its order. This script keeps the two in step. vendor/rustdds also holds two
# files of uvss's own: PATCHED.md, and the Cargo.lock its unit tests build with
# (`cargo test --manifest-path vendor/rustdds/Cargo.toml --lib --locked`, in the test command).
#
#   rustdds-patches.sh check      download the pristine crate (sha256 checked), delete what the
#                                 vendored copy leaves out, apply every patch in order and compare
#                                 with vendor/rustdds (PATCHED.md and Cargo.lock aside): exit 0
#                                 if equal, else print the difference and exit 1.
#   rustdds-patches.sh apply DIR  the same into DIR (which must not exist or be empty), without
#                                 comparing: a patched tree to rebase onto a newer release.
#
# Needs curl, sha256sum, tar, patch and diff. Nothing is built.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
vendor=$root/vendor/rustdds
patches=$root/vendor/rustdds-patches
version=0.15.1
url=https://static.crates.io/crates/rustdds/rustdds-$version.crate
sha256=42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f
# What the release has and vendor/rustdds does not (the library is all uvss vendors).
left_out=(
  .cargo_vcs_info.json
  .github
  .gitignore
  Cargo.lock
  Cargo.toml.orig
  PANIC_HARDENING_TODO.md
  SECURITY.md
  examples
  interop
  pause-multicast.sh
  prepare-for-commit.sh
  run_cargo_tests.sh
  rustfmt.toml
  scripts
  tests
)

usage() {
  echo "usage: $0 check | apply DIR" >&2
  exit 2
}

shopt -s nullglob
queue=("$patches"/[0-9][0-9][0-9][0-9]-*.patch)
shopt -u nullglob

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The pristine release, trimmed and patched, into $1 (an existing empty directory).
build() {
  local dest=$1 p
  curl -fsSL --retry 3 -o "$tmp/rustdds.crate" "$url"
  echo "$sha256  $tmp/rustdds.crate" | sha256sum --check --quiet -
  tar -xzf "$tmp/rustdds.crate" -C "$dest" --strip-components=1
  for p in "${left_out[@]}"; do
    [[ -e "$dest/$p" ]] || { echo "$0: $p is not in the release" >&2; exit 1; }
    rm -rf "${dest:?}/$p"
  done
  [[ ${#queue[@]} -gt 0 ]] || { echo "$0: no patches in $patches" >&2; exit 1; }
  # Each patch must apply exactly (no fuzz) to the tree the ones before it left; a reject ends
  # the run with patch's own account of it.
  for p in "${queue[@]}"; do
    if ! patch -d "$dest" -p1 --forward --batch --fuzz=0 --no-backup-if-mismatch \
      --reject-file=- < "$p" > "$tmp/patch.log" 2>&1; then
      cat "$tmp/patch.log" >&2
      echo "$0: $(basename "$p") does not apply" >&2
      exit 1
    fi
  done
}

case ${1:-} in
  check)
    [[ $# -eq 1 ]] || usage
    mkdir "$tmp/tree"
    build "$tmp/tree"
    # diff -r exits 1 on any difference, uvss's own files included: judge by its output instead.
    out=$(diff -r "$tmp/tree" "$vendor" \
      | grep -vxF -e "Only in $vendor: PATCHED.md" -e "Only in $vendor: Cargo.lock" || true)
    if [[ -z "$out" ]]; then
      echo "rustdds-patches: pristine rustdds $version + ${#queue[@]} patches == vendor/rustdds"
    else
      printf '%s\n' "$out"
      exit 1
    fi
    ;;
  apply)
    [[ $# -eq 2 ]] || usage
    dir=$2
    if [[ -e "$dir" && -n "$(ls -A "$dir")" ]]; then
      echo "$0: $dir is not empty" >&2
      exit 1
    fi
    mkdir -p "$dir"
    build "$dir"
    echo "rustdds-patches: patched rustdds $version in $dir"
    ;;
  *) usage ;;
esac
