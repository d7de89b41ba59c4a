#!/usr/bin/env bash
# Instructions per closed-loop control cycle of each assist law on `veer run course-fig4`
# (or the scenario `VEER_SCENARIO` names, e.g. `VEER_SCENARIO=lidar-corridor-straight`),
# counted by valgrind's callgrind: the inclusive instruction count of
# `veer_assist::Assist::run_cycle` (the assist's control cycle through the `hal` traits:
# read the inputs, the fail-safe layer and the law, drive the actuators), as the simulator
# calls it, divided by its number of calls. Needs valgrind and python3.
#
# usage: scripts/cycle-instructions.sh [VEER_BINARY] [PRESET...]
#   VEER_BINARY  default: target/release/veer (`cargo build --release -p veer-cli --locked`;
#                the release profile keeps `debug = 1`, so callgrind sees the functions)
#   PRESET       default: paper-table1 veer-calibrated recommended zones ttc-brake barrier window
#
# Per control cycle (10 ms, ten 1 ms physics steps), instructions:
#   assist/cycle   the assist alone (`Assist::run_cycle`);
#   loop/cycle     the simulator's step (`Simulator::step`: the assist, then the ten physics
#                  steps with their ray casts and contact tests);
#   episode/cycle  the whole closed loop as `veer run` drives it (`episode::run_explained`
#                  over the cycles: the step, the operator, the trajectory row and the
#                  clearance track);
#   /first         episode/cycle over the first preset's (paper-table1 by default);
#   scan           with a laser scanner, the instructions of one scan (`LidarState::scan`,
#                  the beams cast through the world), 0 without one; a cycle with a scan
#                  costs about this much more than the average.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-"${CARGO_TARGET_DIR:-$here/target}/release/veer"}
shift || true
presets=("$@")
if [ ${#presets[@]} -eq 0 ]; then
    presets=(paper-table1 veer-calibrated recommended zones ttc-brake barrier window)
fi
scenario=${VEER_SCENARIO:-course-fig4}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%-16s %7s %13s %11s %14s %9s %10s\n' \
    preset cycles assist/cycle loop/cycle episode/cycle /first scan
first=""
for p in "${presets[@]}"; do
    valgrind --tool=callgrind --callgrind-out-file="$work/$p.cg" \
        "$bin" run "$scenario" --assist-preset "$p" --out "$work/$p" \
        >"$work/$p.log" 2>&1 || { cat "$work/$p.log" >&2; exit 1; }
    row=$(python3 - "$work/$p.cg" <<'PY'
import re, sys
# Over every call site of a function: its calls and inclusive instructions (the cost line
# after `calls=`). Names are compressed as "(id) name" the first time, "(id)" after.
targets = {
    "assist": re.compile(r"veer_assist::hal::<impl veer_assist::assist::Assist<_>>::run_cycle$"),
    "loop": re.compile(r"^veer_sim::sim::Simulator::step$"),
    "episode": re.compile(r"^veer_sim::episode::run_explained$"),
    "scan": re.compile(r"^veer_sim::lidar::LidarState::scan$"),
}
totals = {k: [0, 0] for k in targets}
names, pending = {}, None
with open(sys.argv[1]) as f:
    for line in f:
        if line.startswith(("fn=", "cfn=")):
            key, _, field = line.rstrip("\n").partition("=")
            m = re.match(r"\((\d+)\)(?: (.*))?", field)
            if m and m.group(2):
                names[m.group(1)] = m.group(2)
            n = names.get(m.group(1), "") if m else field
            pending = n if key == "cfn" else None
        elif line.startswith("calls=") and pending is not None:
            count = int(line[6:].split()[0])
            cost = int(next(f).split()[1])
            for k, t in targets.items():
                if t.search(pending):
                    totals[k][0] += count
                    totals[k][1] += cost
            pending = None
(ac, ai), (lc, li), (ec, ei) = totals["assist"], totals["loop"], totals["episode"]
if ac == 0 or lc == 0 or ec == 0:
    sys.exit("no call of Assist::run_cycle, Simulator::step or run_explained found (symbols?)")
# The episode's instructions per control cycle (one assist cycle per control cycle).
sc, si = totals["scan"]
print(ac, round(ai / ac), round(li / lc), round(ei / ac), round(si / sc) if sc else 0)
PY
)
    read -r cycles assist loop episode scan <<<"$row"
    [ -z "$first" ] && first=$episode
    printf '%-16s %7d %13d %11d %14d %9.2f %10d\n' "$p" "$cycles" "$assist" "$loop" "$episode" \
        "$(python3 -c "print($episode / $first)")" "$scan"
done
