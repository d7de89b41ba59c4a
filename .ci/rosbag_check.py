"""Check that a bag written by `veer ros --record` is rosbag2-compatible MCAP that other
tools decode: profile `ros2`, `ros2msg` schemas, CDR messages decoded by the
`mcap-ros2-support` package, the topics the node used, stamps in order.

Usage: python rosbag_check.py FILE.mcap
"""

import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != "ros2":
            return f"profile is {header.profile!r}, not 'ros2'"
        summary = reader.get_summary()
        schemas = {s.id: s for s in summary.schemas.values()}
        channels = list(summary.channels.values())
        for c in channels:
            s = schemas.get(c.schema_id)
            if s is None or s.encoding != "ros2msg" or not s.data:
                return f"channel {c.topic}: no ros2msg schema"
            if c.message_encoding != "cdr":
                return f"channel {c.topic}: encoding {c.message_encoding!r}"
        topics = {c.topic for c in channels}
        want = {"/range/lf", "/range/lr", "/range/rf", "/range/rr", "/odom", "/cmd_in", "/cmd", "/veer/state", "/diagnostics"}
        if not want <= topics:
            return f"missing topics: {sorted(want - topics)}"
        counts = Counter()
        last = {}
        for schema, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            if channel.topic == "/cmd":
                t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                if channel.topic in last and t < last[channel.topic]:
                    return "/cmd stamps go backwards"
                last[channel.topic] = t
            if channel.topic == "/veer/state" and len(msg.sensor_names) != 4:
                return "/veer/state without four sensors"
        if min(counts[t] for t in want) == 0:
            return f"a topic has no messages: {dict(counts)}"
    print(f"rosbag check: {len(channels)} channels, {sum(counts.values())} messages decoded")
    return None


if __name__ == "__main__":
    problem = main(sys.argv[1])
    if problem:
        print(f"rosbag check: {sys.argv[1]}: {problem}", file=sys.stderr)
        sys.exit(1)
