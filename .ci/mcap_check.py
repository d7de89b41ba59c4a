#!/usr/bin/env python3
"""Reads an MCAP log of `veer run SCENARIO --mcap FILE` with the `mcap` package (PyPI) and
checks what Foxglove needs of it (docs/mcap.md):

- a summary with at least four channels, each with a non-empty JSON schema;
- the topics and schema names veer writes, every message JSON, log times in order, one
  message per trajectory row on each per-row topic and one scene;
- the first /tf transform is the scenario's start pose;
- with --trajectory, as many rows as trajectory.csv and the same first command.

    python3 .ci/mcap_check.py FILE.mcap --scenario scenarios/course-fig4.toml \
        [--trajectory out/run/course-fig4/trajectory.csv]

Exits 1 if a check fails, 2 on bad arguments.
"""

import argparse
import csv
import json
import math
import sys
import tomllib

from mcap.reader import make_reader

PER_ROW = {
    "/tf": "foxglove.FrameTransform",
    "/veer/beams": "foxglove.SceneUpdate",
    "/veer/command": "veer.Command",
    "/veer/sensors": "veer.Sensors",
    "/veer/flags": "veer.Flags",
}
ONCE = {"/scene": "foxglove.SceneUpdate"}

failed = []
passed = 0


def check(ok, what):
    global passed
    if ok:
        passed += 1
    else:
        failed.append(what)
        print(f"FAIL: {what}", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mcap")
    ap.add_argument("--scenario", required=True, help="the scenario's TOML file")
    ap.add_argument("--trajectory", help="the run's trajectory.csv")
    args = ap.parse_args()

    with open(args.scenario, "rb") as f:
        start = tomllib.load(f).get("start", {})
    x0, y0, h0 = (start.get(k, 0.0) for k in ("x_m", "y_m", "heading_rad"))

    with open(args.mcap, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        check(summary is not None, "the file has a summary section")
        if summary is None:
            return
        channels = summary.channels
        check(len(channels) >= 4, f">= 4 channels (has {len(channels)})")
        by_topic = {}
        for cid, ch in channels.items():
            schema = summary.schemas.get(ch.schema_id)
            ok = (
                schema is not None
                and schema.name != ""
                and schema.encoding == "jsonschema"
                and len(schema.data) > 0
            )
            check(ok, f"{ch.topic}: a non-empty JSON schema")
            if ok:
                doc = json.loads(schema.data)
                check(
                    isinstance(doc.get("properties"), dict) and doc["properties"],
                    f"{ch.topic}: the schema has properties",
                )
            check(ch.message_encoding == "json", f"{ch.topic}: JSON messages")
            by_topic[ch.topic] = (schema.name if schema else "", cid)
        for topic, name in {**PER_ROW, **ONCE}.items():
            check(
                by_topic.get(topic, ("",))[0] == name,
                f"{topic} with schema {name} (has {by_topic.get(topic)})",
            )

        counts = {}
        first = {}
        last_time = -1
        in_order = True
        decoded = True
        for _schema, ch, msg in reader.iter_messages(log_time_order=False):
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
            if msg.log_time < last_time:
                in_order = False
            last_time = msg.log_time
            try:
                value = json.loads(msg.data)
            except ValueError:
                decoded = False
                continue
            first.setdefault(ch.topic, value)
        check(decoded, "every message is JSON")
        check(in_order, "log times never go back")
        rows = counts.get("/tf", 0)
        check(rows > 0, "some rows")
        for topic in PER_ROW:
            check(counts.get(topic) == rows, f"{topic}: {rows} messages (has {counts.get(topic)})")
        check(counts.get("/scene") == 1, f"/scene: one message (has {counts.get('/scene')})")

        tf = first.get("/tf", {})
        t = tf.get("translation", {})
        q = tf.get("rotation", {})
        check(
            t.get("x") == x0 and t.get("y") == y0,
            f"first /tf translation is the start ({x0}, {y0}) (has {t})",
        )
        yaw = 2.0 * math.atan2(q.get("z", 0.0), q.get("w", 1.0))
        check(abs(yaw - h0) < 1e-9, f"first /tf rotation is the start heading {h0} (has {yaw})")
        check(
            tf.get("parent_frame_id") == "world" and tf.get("child_frame_id") == "base_link",
            "/tf is world -> base_link",
        )
        ids = [e.get("id") for e in first.get("/scene", {}).get("entities", [])]
        check(ids == ["world", "footprint"], f"/scene holds the world and the footprint (has {ids})")

        if args.trajectory:
            with open(args.trajectory, newline="") as f:
                table = list(csv.DictReader(f))
            check(len(table) == rows, f"one row per trajectory row ({rows} vs {len(table)})")
            cmd = first.get("/veer/command", {})
            want = float(table[0]["force_operator_n"])
            got = cmd.get("operator", {}).get("force_n")
            check(got == want, f"first operator force {got} is trajectory.csv's {want}")


if __name__ == "__main__":
    main()
    print(f"mcap check: {passed} passed, {len(failed)} failed")
    sys.exit(1 if failed else 0)
