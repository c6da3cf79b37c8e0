"""Decode CDR messages with the MCAP ecosystem's ROS 2 decoder (mcap-ros2-support), given their
ros2msg schema: what Foxglove and the Python mcap tools do with a recorded bag.

Usage: decode_ros2msg.py TYPE SCHEMA_FILE CDR_FILE...   (prints one JSON object per message)
"""
import json
import sys

from mcap_ros2._dynamic import generate_dynamic


def plain(value):
    if hasattr(value, "__slots__"):
        return {k: plain(getattr(value, k)) for k in value.__slots__}
    if isinstance(value, (list, tuple, bytes)):
        return [plain(v) for v in value]
    return value


def main() -> int:
    name, schema = sys.argv[1], open(sys.argv[2]).read()
    decode = generate_dynamic(name, schema)[name]
    for path in sys.argv[3:]:
        print(json.dumps(plain(decode(open(path, "rb").read()))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
