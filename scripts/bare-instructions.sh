#!/usr/bin/env bash
# Instructions per step of the closed loop and of the bare loop of `veer bench --bare`,
# counted by valgrind's callgrind, and their ratio. Both loops on the bench's like-for-like
# schedule (every sensor casts every step; docs/performance.md). Needs valgrind and python3.
#
# usage: scripts/bare-instructions.sh [VEER_BINARY] [SECONDS]
#   VEER_BINARY  default: target/release/veer (`cargo build --release -p veer-cli --locked`;
#                the release profile keeps `debug = 1`, so callgrind sees the functions)
#   SECONDS      `--seconds` of the bench, default 0.5 (time under valgrind; the counts per
#                step do not depend on it beyond the first episodes)
#
# closed/step   inclusive instructions of `bench::measure` (the closed loop's episodes)
#               over its physics steps (calls of `Simulator::step`: one physics step each
#               in the bench), and of that `Simulator::step`, `Assist::run_cycle` and the
#               sensor model (`Simulator::sample_sensors`) alone;
# bare/step     inclusive instructions of `bench::bare_rate` over its steps (its calls of
#               `VehicleModel::rk4_step`, over the RK4 steps per physics step);
# ratio         bare/step over closed/step: the closed loop's speed as a share of the bare
#               loop's, by instruction count.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-"${CARGO_TARGET_DIR:-$here/target}/release/veer"}
seconds=${2:-0.5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$work/cg" \
    "$bin" bench --bare --seconds "$seconds" >"$work/log" 2>&1 || { cat "$work/log" >&2; exit 1; }
python3 - "$work/cg" <<'PY'
import collections, re, sys
# Over every call site: (caller, callee) -> [calls, inclusive instructions]. Names are
# compressed as "(id) name" the first time, "(id)" after.
calls = collections.defaultdict(lambda: [0, 0])
names, caller, callee = {}, None, None
def name(field):
    m = re.match(r"\((\d+)\)(?: (.*))?", field)
    if not m:
        return field
    if m.group(2):
        names[m.group(1)] = m.group(2)
    return names.get(m.group(1), "")
with open(sys.argv[1]) as f:
    for line in f:
        if line.startswith("fn="):
            caller, callee = name(line[3:].rstrip("\n")), None
        elif line.startswith("cfn="):
            callee = name(line[4:].rstrip("\n"))
        elif line.startswith("calls=") and callee is not None:
            count = int(line[6:].split()[0])
            cost = int(next(f).split()[1])
            calls[(caller, callee)][0] += count
            calls[(caller, callee)][1] += cost
            callee = None
def total(callee, caller=None):
    n = ir = 0
    for (a, b), (c, i) in calls.items():
        if re.search(callee, b) and (caller is None or re.search(caller, a)):
            n, ir = n + c, ir + i
    return n, ir
_, closed = total(r"::bench::measure$")
_, bare = total(r"::bench::bare_rate$")
steps, step_ir = total(r"^veer_sim::sim::Simulator::step$")
cycles, assist = total(r"::run_cycle$", r"^veer_sim::sim::Simulator::step$")
samples, sensors = total(r"Simulator::sample_sensors$", r"^veer_sim::sim::Simulator::step$")
rk4_closed, _ = total(r"VehicleModel::rk4_step$", r"^veer_sim::sim::Simulator::step$")
rk4_bare, _ = total(r"VehicleModel::rk4_step$", r"::bench::bare_rate$")
if not (steps and cycles and rk4_closed and rk4_bare):
    sys.exit("no call of Simulator::step, run_cycle or rk4_step found (symbols? inlined?)")
bare_steps = rk4_bare / (rk4_closed / steps)
print(f"closed loop: {steps} steps, {closed / steps:.0f} instructions a step "
      f"(Simulator::step {step_ir / steps:.0f}: Assist::run_cycle {assist / cycles:.0f}, "
      f"sensor model {sensors / max(samples, 1):.0f})")
print(f"bare loop:   {bare_steps:.0f} steps, {bare / bare_steps:.0f} instructions a step")
print(f"ratio: {(bare / bare_steps) / (closed / steps):.2f} of the bare loop")
PY
