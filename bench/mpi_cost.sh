#!/usr/bin/env bash
# Several processes against threads on one machine: the same case run as 1 process with
# N OpenMP threads and as N MPI ranks with 1 thread each (slabs, core/decomposition.hpp),
# interleaved A B A B ..., medians of the step loop's particle-steps per second (run.json:
# performance.particle_steps / step_seconds, the slowest rank's seconds). Prints per case
#   bench: case=<name> ranks=<N> mpi_vs_threads_ratio=<MPI throughput / threads throughput>
# and checks that both runs end with the same particle counts. See bench/README.md.
#
#   bench/mpi_cost.sh [--reps N] [--steps N] [--ranks N] [--set KEY=VALUE ...] [CASE.toml ...]
#
# --set (repeatable) passes a case override to every run, e.g. --set run.decomposition_axis=x.
#
# Default cases: cases/bench-block.toml (a water block resting in a closed box, 185 000
# particles), cases/fracture-rough-small.toml (a rough fracture fed from the top, slabs
# along the flow: the fluid sits in the top slab at first, so the ranks' loads differ) and
# cases/droplet-imbibition.toml (a droplet over a sandstone block: the Richards stage).
# Env: PFSPH_BIN (default build/pfsph).
set -uo pipefail

SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
ROOT="$(dirname "$(dirname "$SELF")")"
source "$ROOT/bench/paths.sh"
cd "$ROOT" || exit 1
OUT="$(from_caller "${PFSPH_BENCH_OUT:-$ROOT/bench/out}")/mpi"
PFSPH="$(pfsph_binary "$ROOT")"
REPS=3
STEPS=200
RANKS=2
CASES=()
EXTRA=()

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$SELF"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --reps) [[ $# -ge 2 ]] || { echo "bench: --reps needs a value"; exit 2; }; REPS="$2"; shift ;;
        --steps) [[ $# -ge 2 ]] || { echo "bench: --steps needs a value"; exit 2; }; STEPS="$2"; shift ;;
        --ranks) [[ $# -ge 2 ]] || { echo "bench: --ranks needs a value"; exit 2; }; RANKS="$2"; shift ;;
        --set) [[ $# -ge 2 ]] || { echo "bench: --set needs a value"; exit 2; }; EXTRA+=(--set "$2"); shift ;;
        -h|--help) usage; exit 0 ;;
        -*) echo "bench: unknown option $1" >&2; usage >&2; exit 2 ;;
        *) CASES+=("$(from_caller "$1")") ;;
    esac
    shift
done
((${#CASES[@]})) || CASES=(cases/bench-block.toml cases/fracture-rough-small.toml cases/droplet-imbibition.toml)
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --reps expects a positive integer, got '$REPS'"; exit 2; }
[[ $STEPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --steps expects a positive integer, got '$STEPS'"; exit 2; }
[[ $RANKS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --ranks expects a positive integer, got '$RANKS'"; exit 2; }
[[ -x "$PFSPH" ]] || { echo "bench: pfsph binary not found at $PFSPH (build it, or set PFSPH_BIN)"; exit 2; }
command -v mpirun >/dev/null || { echo "bench: mpirun not found (scripts/install-deps.sh installs openmpi-bin)"; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$OUT"
SET=(--quiet --force --set "time.max_steps=$STEPS" --set output.snapshot_every=0 --set output.checkpoint_every=0 ${EXTRA[@]+"${EXTRA[@]}"})

status=0
for c in "${CASES[@]}"; do
    name=$(basename "$c" .toml)
    case_failed=0
    for rep in $(seq 1 "$REPS"); do
        # (an earlier invocation's runs must not stand in for a run that fails now)
        rm -rf "$OUT/$name-threads-$rep" "$OUT/$name-ranks-$rep"
        "$PFSPH" run "$c" --out "$OUT/$name-threads-$rep" --threads "$RANKS" "${SET[@]}" ||
            { echo "bench: $c on $RANKS threads failed"; status=1; case_failed=1; }
        mpirun -np "$RANKS" --bind-to none "$PFSPH" run "$c" --out "$OUT/$name-ranks-$rep" --threads 1 "${SET[@]}" ||
            { echo "bench: $c on $RANKS ranks failed"; status=1; case_failed=1; }
    done
    [[ $case_failed -eq 0 ]] || continue
    python3 - "$OUT" "$name" "$REPS" "$RANKS" <<'PY' || status=1
import json, statistics, sys
out, name, reps, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
def rate(kind, r):
    j = json.load(open(f"{out}/{name}-{kind}-{r}/run.json"))
    p = j["performance"]
    return p["particle_steps"] / p["step_seconds"], j["particles"], j["ranks"]
t = [rate("threads", r) for r in range(1, reps + 1)]
m = [rate("ranks", r) for r in range(1, reps + 1)]
assert all(x[2] == 1 for x in t) and all(x[2] == ranks for x in m), "rank counts"
assert all(x[1] == t[0][1] for x in t + m), f"particle counts differ: {t[0][1]} / {m[0][1]}"
rt, rm = statistics.median(x[0] for x in t), statistics.median(x[0] for x in m)
print(f"bench: case={name} ranks={ranks} particles={t[0][1]['total']} "
      f"threads_particle_steps_per_s={rt:.4g} mpi_particle_steps_per_s={rm:.4g} "
      f"mpi_vs_threads_ratio={rm / rt:.3f}")
PY
done
exit $status
