#!/usr/bin/env bash
# Run a command inside a private network namespace that has only loopback, with multicast routed
# to it, so DDS discovery cannot leave this machine. Every DDS process of this project, tests
# included, starts through this script.
#   launch-scripts/netns.sh CMD [ARGS...]
set -euo pipefail
if [ "$#" -eq 0 ]; then
  echo "usage: $0 CMD [ARGS...]" >&2
  exit 2
fi
if [ "${UVSS_IN_NETNS:-}" = 1 ]; then
  exec "$@"
fi
exec unshare -n -- env UVSS_IN_NETNS=1 bash -c '
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  exec "$@"' bash "$@"
