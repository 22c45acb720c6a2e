#!/usr/bin/env bash
# Cost of inflow and outflow (issue 3, "Scale and performance"): the same system run with an
# active source and sink and without, interleaved A B A B ..., medians; prints
#   bench: inflow_outflow_cost_ratio=<per-particle-step cost with / without>
#          buffer_cost_ratio=<the same with the source as an inlet buffer / without>
# See bench/README.md ("Inflow and outflow cost").
#
#   bench/inflow_cost.sh [--reps N] [--steps N] [--n NX,NY,NZ]
#
# The system: a water column (NX x NY x NZ particles, Chapter 5 parameters, dx = 2e-4 m)
# falling at 0.5 m/s in a domain periodic in x and z. "with": a source above the column
# feeds Q = 0.5 m/s x the cross-section (what the column carries away) and a sink removes
# what falls below the column's initial bottom, so the particle count stays about constant;
# "without": the same column, no source or sink; "buffer": as "with", the source an inlet
# buffer (mode = "buffer") 5 layers thick. The cost is wall time per particle-step of
# the step loop (run.json: performance.step_seconds / performance.particle_steps).
#
# Env: PFSPH_BIN (default build/pfsph), PFSPH_BENCH_THREADS (2).
set -uo pipefail

SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
ROOT="$(dirname "$(dirname "$SELF")")"
source "$ROOT/bench/paths.sh"
cd "$ROOT" || exit 1
OUT="$(from_caller "${PFSPH_BENCH_OUT:-$ROOT/bench/out}")/inflow"
PFSPH="$(pfsph_binary "$ROOT")"
THREADS="${PFSPH_BENCH_THREADS:-2}"
REPS=3
STEPS=300
N="30,50,30"

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$SELF"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --reps) [[ $# -ge 2 ]] || { echo "bench: --reps needs a value"; exit 2; }; REPS="$2"; shift ;;
        --steps) [[ $# -ge 2 ]] || { echo "bench: --steps needs a value"; exit 2; }; STEPS="$2"; shift ;;
        --n) [[ $# -ge 2 ]] || { echo "bench: --n needs a value"; exit 2; }; N="$2"; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "bench: unknown option $1" >&2; usage >&2; exit 2 ;;
    esac
    shift
done
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --reps expects a positive integer, got '$REPS'"; exit 2; }
[[ $STEPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --steps expects a positive integer, got '$STEPS'"; exit 2; }
[[ -x "$PFSPH" ]] || { echo "bench: pfsph binary not found at $PFSPH (build it, or set PFSPH_BIN)"; exit 2; }
IFS=',' read -r NX NY NZ <<< "$N"
[[ $NX =~ ^[1-9][0-9]*$ && $NY =~ ^[1-9][0-9]*$ && $NZ =~ ^[1-9][0-9]*$ ]] ||
    { echo "bench: --n expects three positive integers NX,NY,NZ, got '$N'"; exit 2; }
mkdir -p "$OUT"

# Geometry (m): dx = 2e-4; column x in [0, NX dx), z in [0, NZ dx), y in [Y0, Y0 + NY dx)
# with Y0 = 10 mm; the source box is the 2 layers above the column, the sink y < Y0. The
# domain leaves the falling column (without sink) room for the whole run below it.
python3 - "$OUT" "$NX" "$NY" "$NZ" "$STEPS" <<'PY' || { echo "bench: could not write the cases (check --n, --steps)"; exit 2; }
import sys
out, nx, ny, nz, steps = sys.argv[1], *map(int, sys.argv[2:6])
dx, v, dt = 2e-4, 0.5, 2e-5
fall = v * dt * steps + 0.5 * 9.81 * (dt * steps) ** 2   # m, over the run
y0 = max(10e-3, round((fall + 2e-3) / dx) * dx)
top = y0 + ny * dx
X, Z = nx * dx, nz * dx
q = v * X * Z
base = f"""[case]
name = "inflow-cost-{{which}}"
description = "falling periodic water column, {nx} x {ny} x {nz}, {{which}} source and sink"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [{X!r}, {top + 2e-3!r}, {Z!r}]
periodic = [true, false, true]
[particles]
dx = {dx!r}
h = 6.84e-4
[fluid]
c = 2.5
gamma = 7.0
mu = 1.296e-3
s_ff = 1.0e-5
[time]
max_steps = {steps}
dt = {dt!r}
[output]
snapshot_every = 0.0
series_every = 50
checkpoint_every = 0
[[body]]
name = "column"
lo = [0.0, {y0!r}, 0.0]
hi = [{X!r}, {top!r}, {Z!r}]
velocity = [0.0, {-v!r}, 0.0]
"""
flows = f"""
[[inflow]]
name = "top"
lo = [0.0, {top!r}, 0.0]
hi = [{X!r}, {top + 2 * dx!r}, {Z!r}]
Q = {q!r}
velocity = [0.0, {-v!r}, 0.0]
[[outflow]]
name = "bottom"
shape = "plane"
axis = "y"
position = {y0!r}
side = "below"
"""
# "buffer": the same Q fed through an inlet buffer (mode = "buffer", 5 layers, its layers
# moving at the column's speed) instead of poured particles.
buffer = flows.replace(f"hi = [{X!r}, {top + 2 * dx!r}, {Z!r}]", f"hi = [{X!r}, {top + 5 * dx!r}, {Z!r}]")
buffer = buffer.replace("velocity = [0.0,", 'mode = "buffer"\nvelocity = [0.0,', 1)
open(f"{out}/without.toml", "w").write(base.format(which="without"))
open(f"{out}/with.toml", "w").write(base.format(which="with") + flows)
open(f"{out}/buffer.toml", "w").write(base.format(which="buffer") + buffer)
PY

echo "bench: inflow/outflow cost, column ${NX}x${NY}x${NZ}, ${STEPS} steps, ${THREADS} threads, reps=${REPS}, load $(cut -d' ' -f1-3 /proc/loadavg)"
declare -a COST_WITH COST_WITHOUT COST_BUFFER
for r in $(seq 1 "$REPS"); do
    for which in without with buffer; do
        dir="$OUT/run-$which-$r"
        if ! "$PFSPH" run "$OUT/$which.toml" --out "$dir" --force --quiet --threads "$THREADS" > "$dir.log" 2>&1; then
            echo "bench: run $which $r failed (see $dir.log)"; exit 1
        fi
        line=$(python3 - "$dir/run.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
p = j["performance"]
inj = sum(s["n_injected"] for s in j["inflow"])
rem = sum(s["n_removed"] for s in j["outflow"])
stages = ",".join(f"{k}:{v:.3g}" for k, v in p.get("stage_seconds", {}).items()) or "-"
print(f'{p["step_seconds"] / p["particle_steps"]:.6e} {p["particle_steps"] / p["steps"]:.0f} {inj} {rem} {p["neighbour_rebuilds"]} {stages}')
PY
)
        read -r cost mean_n inj rem rebuilds stages <<< "$line"
        echo "bench: run=$r system=$which seconds_per_particle_step=$cost mean_particles=$mean_n injected=$inj removed=$rem rebuilds=$rebuilds stage_seconds=$stages"
        case $which in
            with) COST_WITH+=("$cost") ;;
            buffer) COST_BUFFER+=("$cost") ;;
            *) COST_WITHOUT+=("$cost") ;;
        esac
        rm -rf "$dir/snapshots"
    done
done
python3 - "${COST_WITH[*]}" "${COST_WITHOUT[*]}" "${COST_BUFFER[*]}" <<'PY'
import statistics, sys
w, wo, b = ([float(x) for x in a.split()] for a in sys.argv[1:4])
mw, mwo, mb = statistics.median(w), statistics.median(wo), statistics.median(b)
print(f"bench: median_seconds_per_particle_step with={mw:.4e} without={mwo:.4e} buffer={mb:.4e}")
print(f"bench: inflow_outflow_cost_ratio={mw / mwo:.3f} buffer_cost_ratio={mb / mwo:.3f}")
PY
