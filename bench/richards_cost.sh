#!/usr/bin/env bash
# Cost of the Richards coupling (issue 4, "Performance"): the same system run with a porous
# slab and with the same slab impermeable, interleaved A B A B ..., medians; prints
#   bench: richards_coupling_cost_ratio=<per-particle-step cost porous / impermeable>
# (the issue's limit: 1.5). See bench/README.md ("Richards coupling cost").
#
#   bench/richards_cost.sh [--reps N] [--steps N] [--n NX,NF,NZ] [--slab NS]
#
# The system (Chapter 6 parameters, dx = 2e-4 m, dt = 2e-5 s): a water block of NX x NF x NZ
# particles resting on a slab NX x NS x NZ sites deep, periodic in x and z. "porous": the
# slab is Seeberger sandstone (Ch. 6.3.2: theta_s 0.186, K_s 6.39e-6 m/s, S_s 3.09e-6 1/Pa,
# van Genuchten 1.0 1/m, 2.0) at psi = -3.8 m, so water imbibes, fluid particles desaturate
# and are refilled or removed; "impermeable": the same slab without the porous keys. Both
# count every particle (fluid and solid) in the particle-steps; the cost is wall time per
# particle-step of the step loop (run.json: performance.step_seconds / particle_steps).
#
# Env: PFSPH_BIN (default build/pfsph), PFSPH_BENCH_THREADS (2).
set -uo pipefail

SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
ROOT="$(dirname "$(dirname "$SELF")")"
source "$ROOT/bench/paths.sh"
cd "$ROOT" || exit 1
OUT="$(from_caller "${PFSPH_BENCH_OUT:-$ROOT/bench/out}")/richards"
PFSPH="$(pfsph_binary "$ROOT")"
THREADS="${PFSPH_BENCH_THREADS:-2}"
REPS=3
STEPS=300
N="30,20,30"
SLAB=8

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$SELF"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --reps) [[ $# -ge 2 ]] || { echo "bench: --reps needs a value"; exit 2; }; REPS="$2"; shift ;;
        --steps) [[ $# -ge 2 ]] || { echo "bench: --steps needs a value"; exit 2; }; STEPS="$2"; shift ;;
        --n) [[ $# -ge 2 ]] || { echo "bench: --n needs a value"; exit 2; }; N="$2"; shift ;;
        --slab) [[ $# -ge 2 ]] || { echo "bench: --slab needs a value"; exit 2; }; SLAB="$2"; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "bench: unknown option $1" >&2; usage >&2; exit 2 ;;
    esac
    shift
done
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --reps expects a positive integer, got '$REPS'"; exit 2; }
[[ $STEPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --steps expects a positive integer, got '$STEPS'"; exit 2; }
[[ $SLAB =~ ^[1-9][0-9]*$ ]] || { echo "bench: --slab expects a positive integer, got '$SLAB'"; exit 2; }
[[ -x "$PFSPH" ]] || { echo "bench: pfsph binary not found at $PFSPH (build it, or set PFSPH_BIN)"; exit 2; }
IFS=',' read -r NX NF NZ <<< "$N"
[[ $NX =~ ^[1-9][0-9]*$ && $NF =~ ^[1-9][0-9]*$ && $NZ =~ ^[1-9][0-9]*$ ]] ||
    { echo "bench: --n expects three positive integers NX,NF,NZ, got '$N'"; exit 2; }
mkdir -p "$OUT"

python3 - "$OUT" "$NX" "$NF" "$NZ" "$SLAB" "$STEPS" <<'PY' || { echo "bench: could not write the cases (check --n, --steps)"; exit 2; }
import sys
out, nx, nf, nz, ns, steps = sys.argv[1], *map(int, sys.argv[2:7])
dx = 2e-4
X, Z = nx * dx, nz * dx
bottom, top = -ns * dx, nf * dx
base = f"""[case]
name = "richards-cost-{{which}}"
description = "water block {nx} x {nf} x {nz} on a {{which}} slab {nx} x {ns} x {nz}"
[domain]
lo = [0.0, {bottom!r}, 0.0]
hi = [{X!r}, {top + 6 * dx!r}, {Z!r}]
periodic = [true, false, true]
[particles]
dx = {dx!r}
h = 6.84e-4
[fluid]
c = 2.5
gamma = 7.0
mu = 1.296e-3
s_ff = 1.4e-5
[[material]]
name = "slab"
s_sf = 5.2e-6
{{porous}}
[time]
max_steps = {steps}
dt = 2.0e-5
[output]
snapshot_every = 0.0
series_every = 50
checkpoint_every = 0
[[body]]
name = "slab"
kind = "solid"
material = "slab"
lo = [0.0, {bottom!r}, 0.0]
hi = [{X!r}, 0.0, {Z!r}]
{{water}}
[[body]]
name = "water"
lo = [0.0, 0.0, 0.0]
hi = [{X!r}, {top!r}, {Z!r}]
"""
porous = "porous = true\ntheta_s = 0.186\nK_s = 6.39e-6\nS_s = 3.09e-6\nvg_alpha = 1.0\nvg_n = 2.0"
open(f"{out}/impermeable.toml", "w").write(base.format(which="impermeable", porous="", water=""))
open(f"{out}/porous.toml", "w").write(base.format(which="porous", porous=porous, water="psi = -3.8"))
PY

echo "bench: richards coupling cost, water ${NX}x${NF}x${NZ} on slab ${NX}x${SLAB}x${NZ}, ${STEPS} steps, ${THREADS} threads, reps=${REPS}, load $(cut -d' ' -f1-3 /proc/loadavg)"
declare -a COST_P COST_I
for r in $(seq 1 "$REPS"); do
    for which in impermeable porous; do
        dir="$OUT/run-$which-$r"
        if ! OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}" "$PFSPH" run "$OUT/$which.toml" --out "$dir" --force --quiet --threads "$THREADS" > "$dir.log" 2>&1; then
            echo "bench: run $which $r failed (see $dir.log)"; exit 1
        fi
        line=$(python3 - "$dir" <<'PY'
import csv, json, sys
j = json.load(open(sys.argv[1] + "/run.json"))
p = j["performance"]
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
first, last = rows[0], rows[-1]
absorbed = float(last["water_matrix"]) - float(first["water_matrix"])
st = p.get("stage_seconds", {})
stages = ",".join(f"{k}:{v:.3g}" for k, v in st.items()) or "-"
print(f'{p["step_seconds"] / p["particle_steps"]:.6e} {p["particle_steps"] / p["steps"]:.0f} '
      f'{int(float(first["n_fluid"])) - int(float(last["n_fluid"]))} {absorbed:.3e} {p["neighbour_rebuilds"]} {stages}')
PY
)
        read -r cost mean_n gone absorbed rebuilds stages <<< "$line"
        echo "bench: run=$r system=$which seconds_per_particle_step=$cost mean_particles=$mean_n fluid_removed=$gone water_absorbed_m3=$absorbed rebuilds=$rebuilds stage_seconds=$stages"
        if [[ $which == porous ]]; then COST_P+=("$cost"); else COST_I+=("$cost"); fi
        rm -rf "$dir/snapshots"
    done
done
python3 - "${COST_P[*]}" "${COST_I[*]}" <<'PY'
import statistics, sys
p = [float(x) for x in sys.argv[1].split()]
i = [float(x) for x in sys.argv[2].split()]
mp, mi = statistics.median(p), statistics.median(i)
print(f"bench: median_seconds_per_particle_step porous={mp:.4e} impermeable={mi:.4e}")
print(f"bench: richards_coupling_cost_ratio={mp / mi:.3f}")
PY
