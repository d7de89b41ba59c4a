#!/usr/bin/env python3
"""Sensitivity of the course suite's figures to the recommended law's parameters.

For each parameter, the suite and the held-out suite are run with the recommended preset
at the parameter's default times 0.75 and 1.25 (clamped to its declared range), set through
the scenario overlay (`[assist.lookahead]`, `[assist.range_guard]`, or the `[assist]`
scalars) on a copy of every course, and once at the defaults. The defaults and ranges are
read from the generated tables of docs/scenarios.md, which a test keeps equal to the
declarations in the code. Each run is small (few seeds, one trial per series, no
comparison presets), so the figures are for ranking the parameters, not for the checks.

    cargo build --release -p veer-cli
    python3 scripts/sensitivity.py --seeds 1 --out out/sensitivity --doc docs/sensitivity.md

`--params a,b` sweeps only those; `--veer PATH` names the binary (default
target/release/veer, or $CARGO_TARGET_DIR/release/veer). Writes one folder per run under
`--out` and the Markdown table to `--doc` (the rows only, between the markers
`<!-- BEGIN sensitivity -->` and `<!-- END sensitivity -->` if the file has them).
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# What is swept: the table each parameter is in, and its name. The body's extents
# (`front_m`, `rear_m`, `half_width_m`, `wheelbase_m`, `rear_axle_m`) are not swept: they
# are set from the robot's footprint. `bridge_m` and `memory_gap_s` act only with forward
# sensors and with gaps between control steps, which the suite does not have; the fold
# holds and the pair rule of the range guard are off for this law; the other `[assist]`
# scalars act only on faults, link loss or in reverse.
SWEPT = [
    ("assist.lookahead", n)
    for n in [
        "comfort_m", "margin_m", "headway_s", "stop_margin_m", "memory_m", "spacing_m",
        "fit_m", "extrapolate_m", "lane_preview_m", "lane_max_rad", "lane_hold_m",
        "intent_rad", "conflict_rad", "conflict_speed_mps", "longer_m",
        "extrapolate_speed_mps", "track_jump_m", "fit_span_m", "fit_across_m", "steep_rad",
        "lane_parallel_rad", "lane_bend_rad", "lane_settle_m", "grazing_sin",
        "fold_carry_s", "fold_carry_m",
    ]
] + [
    ("assist.range_guard", n)
    for n in ["max_range_rate_mps", "noise_margin_m", "hold_s", "fold_band_m"]
] + [("assist", "brake_fade_speed_mps")]

FACTORS = (0.75, 1.25)


def declared():
    """{(table, name): (default, lo, lo_open, hi)} from docs/scenarios.md's tables."""
    text = (ROOT / "docs" / "scenarios.md").read_text()
    out = {}
    for m in re.finditer(r"<!-- BEGIN params (\S+) -->\n(.*?)<!-- END params -->", text, re.S):
        table = m.group(1)
        for row in m.group(2).splitlines():
            cells = [c.strip() for c in row.strip("|").split("|")]
            if len(cells) < 3 or not cells[0].startswith("`"):
                continue
            rng = re.match(r"([\[(])([^,]+), ([^\]]+)\]", cells[2])
            if not rng:
                continue  # a switch
            out[(table, cells[0].strip("`"))] = (
                float(cells[1]),
                float(rng.group(2)),
                rng.group(1) == "(",
                float(rng.group(3)),
            )
    return out


def levels(default, lo, lo_open, hi):
    vals = []
    for f in FACTORS:
        v = default * f
        v = min(max(v, lo), hi)
        if lo_open and v <= lo:
            v = default
        vals.append(v)
    return vals


def course_files(config):
    """The scenario files of an experiment configuration's courses."""
    text = config.read_text()
    names = re.search(r"courses\s*=\s*\[(.*?)\]", text, re.S).group(1)
    files = []
    for n in re.findall(r'"([^"]+)"', names):
        p = (config.parent / n) if n.endswith(".toml") else ROOT / "scenarios" / f"{n}.toml"
        files.append(p.resolve())
    return files


def with_key(text, table, name, value):
    """A scenario's text with `name = value` set in `table` (a table each suite file lacks,
    or, for `assist`, the key added to its `[assist]` table)."""
    line = f"{name} = {value!r}\n"
    if table == "assist":
        return re.sub(r"^\[assist\]\n", "[assist]\n" + line, text, count=1, flags=re.M)
    return text.rstrip("\n") + f"\n\n[{table}]\n" + line


def run(veer, suite, key, value, seeds, out):
    """Runs one suite (`suite` or `heldout`) with `key` = `value` (None: the defaults)."""
    config = ROOT / "experiments" / ("suite.toml" if suite == "suite" else "suite-heldout.toml")
    out.mkdir(parents=True, exist_ok=True)
    courses = []
    for f in course_files(config):
        text = f.read_text()
        if key is not None:
            text = with_key(text, key[0], key[1], value)
        dst = out / "courses" / f.name
        dst.parent.mkdir(exist_ok=True)
        dst.write_text(text)
        courses.append(str(dst))
    cfg = out / "config.toml"
    cfg.write_text(
        "courses = [" + ", ".join(f'"{c}"' for c in courses) + "]\n"
        'operators = ["operator-1", "operator-2", "operator-3", "operator-4", "operator-5", "operator-6"]\n'
        f"seeds = {seeds}\nmax_trials = 1\nmaster_seed = 2026\npreset = \"recommended\"\n"
        "compare_presets = []\nbeside = []\nhuman_assisted = true\non_off_force_n = 0.5405\n"
        "bootstrap_resamples = 200\nbootstrap_seed = 7\n"
    )
    res = out / "result"
    subprocess.run(
        [str(veer), "experiment", "--config", str(cfg), "--out", str(res)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=False,
    )
    d = json.loads((res / "results.json").read_text())
    every = [r for r in d["suite"] if r["operator"] == "all"]
    ratio = next(
        (float(re.match(r"([0-9.]+)", c["detail"]).group(1))
         for c in d["suite_checks"] if "mean time" in c["name"]),
        float("nan"),
    )
    return {
        "people": sum(r["assisted_collisions"] for r in every),
        "manual": sum(r["manual_collisions"] for r in every),
        "on_off": sum(r["on_off_collisions"] for r in every),
        "ratio": ratio,
    }


def cell(r):
    return f"{r['people']} / {r['on_off']} / {r['ratio']:.3f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--out", default="out/sensitivity")
    ap.add_argument("--doc", default="docs/sensitivity.md")
    ap.add_argument("--params", default="")
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    ap.add_argument("--veer", default=str(Path(target) / "release" / "veer"))
    a = ap.parse_args()
    decl = declared()
    wanted = [p for p in a.params.split(",") if p]
    swept = [k for k in SWEPT if not wanted or k[1] in wanted]
    out = Path(a.out)
    start = time.time()
    base = {s: run(a.veer, s, None, None, a.seeds, out / "default" / s) for s in ("suite", "heldout")}
    rows = []
    for key in swept:
        default, lo, lo_open, hi = decl[key]
        got = []
        for v in levels(default, lo, lo_open, hi):
            got.append((v, {s: run(a.veer, s, key, v, a.seeds, out / f"{key[1]}-{v:g}" / s)
                            for s in ("suite", "heldout")}))
        rows.append((key, default, got))
        print(f"{key[1]}: done ({time.time() - start:.0f} s)", file=sys.stderr)
    lines = [
        f"Seeds {a.seeds}, one trial per series, six operators and the on/off operator, 23 "
        f"courses each; manual collisions: suite {base['suite']['manual']}, held-out "
        f"{base['heldout']['manual']}. Each cell: people's collisions with the assist / "
        "on/off collisions / time with the assist over manual.",
        "",
        "| parameter | default | suite x0.75 | suite default | suite x1.25 | held-out x0.75 | held-out default | held-out x1.25 |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (table, name), default, got in rows:
        (lv, l), (hv, h) = got
        lines.append(
            f"| `{table}.{name}` | {default:g} | {cell(l['suite'])} ({lv:g}) | {cell(base['suite'])} "
            f"| {cell(h['suite'])} ({hv:g}) | {cell(l['heldout'])} | {cell(base['heldout'])} "
            f"| {cell(h['heldout'])} |"
        )
    lines.append("")
    lines.append(f"Run time: {time.time() - start:.0f} s wall.")
    table = "\n".join(lines) + "\n"
    doc = Path(a.doc)
    text = doc.read_text() if doc.exists() else ""
    m = re.search(r"<!-- BEGIN sensitivity -->\n.*?<!-- END sensitivity -->", text, re.S)
    if m:
        text = text[: m.start()] + "<!-- BEGIN sensitivity -->\n" + table + "<!-- END sensitivity -->" + text[m.end():]
    else:
        text = "<!-- BEGIN sensitivity -->\n" + table + "<!-- END sensitivity -->\n"
    doc.write_text(text)
    print(table)


if __name__ == "__main__":
    main()
