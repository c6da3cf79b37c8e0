"""Capture every packet on the loopback interface (a raw AF_PACKET socket; needs root, which the
tests have inside their network namespace) until stdin closes, then print JSON: packets, bytes,
and how many packets contain each marker given on the command line (e.g. a frame id that every
suite message carries in plaintext when DDS Security is off).

Usage: sniff.py MARKER...
"""
import json
import select
import socket
import sys


def main() -> int:
    markers = [m.encode() for m in sys.argv[1:]]
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
    s.bind(("lo", 0))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 24)
    print("capturing", file=sys.stderr, flush=True)
    packets, total = 0, 0
    found = {m.decode(): 0 for m in markers}
    while True:
        ready, _, _ = select.select([s, sys.stdin], [], [])
        if sys.stdin in ready and not sys.stdin.buffer.read1(4096):
            break
        if s in ready:
            data = s.recv(1 << 16)
            packets += 1
            total += len(data)
            for m in markers:
                if m in data:
                    found[m.decode()] += 1
    print(json.dumps({"packets": packets, "bytes": total, "found": found}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
