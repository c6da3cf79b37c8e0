#!/usr/bin/env bash
# The patched dependencies: vendor/CRATE is the crates.io release with uvss's changes
# (vendor/CRATE/PATCHED.md), and vendor/CRATE-patches holds the same changes as a queue of
# numbered patches over the pristine release (0000 trims Cargo.toml to the library, the rest are
# PATCHED.md's changes in its order). This script keeps the two in step. Besides the release's
# files, vendor/CRATE holds uvss's own: PATCHED.md, and for rustdds the Cargo.lock its unit
# tests build with (`cargo test --manifest-path vendor/rustdds/Cargo.toml --lib --locked`, in
# the test command).
#
#   vendor-patches.sh check [CRATE…]  for each CRATE (default: every one), download the
#                                     pristine crate (sha256 checked), delete what the vendored
#                                     copy leaves out, apply every patch in order and compare
#                                     with vendor/CRATE (uvss's own files aside): exit 0 if
#                                     equal, else print the difference and exit 1.
#   vendor-patches.sh apply CRATE DIR the same into DIR (which must not exist or be empty),
#                                     without comparing: a patched tree to rebase onto a newer
#                                     release.
#
# Needs curl, sha256sum, tar, patch and diff. Nothing is built.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
crates=(rustdds ros2-client)

# The release of CRATE, its sha256, what the vendored copy leaves out, and uvss's own files in it.
release() {
  case $1 in
    rustdds)
      version=0.15.1
      sha256=42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f
      left_out=(.cargo_vcs_info.json .github .gitignore Cargo.lock Cargo.toml.orig
        PANIC_HARDENING_TODO.md SECURITY.md examples interop pause-multicast.sh
        prepare-for-commit.sh run_cargo_tests.sh rustfmt.toml scripts tests)
      own=(PATCHED.md Cargo.lock)
      ;;
    ros2-client)
      version=0.12.1
      sha256=1fe08f96d441e37bffbfa487f3feebbdc5952ee6db2edc7861592913328f7031
      left_out=(.cargo .cargo_vcs_info.json .github .gitignore Cargo.lock Cargo.toml.orig docs
        examples interop prepare-for-commit.sh rustfmt.toml tests)
      own=(PATCHED.md)
      ;;
    *)
      echo "$0: no vendored crate $1 (known: ${crates[*]})" >&2
      exit 2
      ;;
  esac
  url=https://static.crates.io/crates/$1/$1-$version.crate
  vendor=$root/vendor/$1
  patches=$root/vendor/$1-patches
}

usage() {
  echo "usage: $0 check [CRATE…] | apply CRATE DIR" >&2
  exit 2
}

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The pristine release of crate $1, trimmed and patched, into $2 (an existing empty directory).
build() {
  local crate=$1 dest=$2 p queue
  release "$crate"
  curl -fsSL --retry 3 -o "$tmp/$crate.crate" "$url"
  echo "$sha256  $tmp/$crate.crate" | sha256sum --check --quiet -
  tar -xzf "$tmp/$crate.crate" -C "$dest" --strip-components=1
  for p in "${left_out[@]}"; do
    [[ -e "$dest/$p" ]] || { echo "$0: $crate: $p is not in the release" >&2; exit 1; }
    rm -rf "${dest:?}/$p"
  done
  shopt -s nullglob
  queue=("$patches"/[0-9][0-9][0-9][0-9]-*.patch)
  shopt -u nullglob
  [[ ${#queue[@]} -gt 0 ]] || { echo "$0: no patches in $patches" >&2; exit 1; }
  # Each patch must apply exactly (no fuzz) to the tree the ones before it left; a reject ends
  # the run with patch's own account of it.
  for p in "${queue[@]}"; do
    if ! patch -d "$dest" -p1 --forward --batch --fuzz=0 --no-backup-if-mismatch \
      --reject-file=- < "$p" > "$tmp/patch.log" 2>&1; then
      cat "$tmp/patch.log" >&2
      echo "$0: $crate: $(basename "$p") does not apply" >&2
      exit 1
    fi
  done
  applied=${#queue[@]}
}

check() {
  local crate=$1 out f
  mkdir "$tmp/$crate"
  build "$crate" "$tmp/$crate"
  local aside=()
  for f in "${own[@]}"; do aside+=(-e "Only in $vendor: $f"); done
  # diff -r exits 1 on any difference, uvss's own files included: judge by its output instead.
  out=$(diff -r "$tmp/$crate" "$vendor" | grep -vxF "${aside[@]}" || true)
  if [[ -n "$out" ]]; then
    printf '%s\n' "$out"
    return 1
  fi
  echo "vendor-patches: pristine $crate $version + $applied patches == vendor/$crate"
}

case ${1:-} in
  check)
    shift
    [[ $# -gt 0 ]] || set -- "${crates[@]}"
    failed=0
    for crate in "$@"; do check "$crate" || failed=1; done
    exit "$failed"
    ;;
  apply)
    [[ $# -eq 3 ]] || usage
    dir=$3
    if [[ -e "$dir" && -n "$(ls -A "$dir")" ]]; then
      echo "$0: $dir is not empty" >&2
      exit 1
    fi
    mkdir -p "$dir"
    build "$2" "$dir"
    echo "vendor-patches: patched $2 $version in $dir"
    ;;
  *) usage ;;
esac
