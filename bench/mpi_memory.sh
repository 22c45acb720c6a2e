#!/usr/bin/env bash
# Memory of several processes: the peak resident memory of each rank (run.json
# memory.peak_rss_bytes_per_rank) of a short run of the case on N MPI ranks, against the
# same case on one process, and the floor an MPI rank costs by itself (the test case
# tests/data/e2e-tiny.toml lengthened to 12 mm so that 8 ranks fit, 20 736 particles, on as
# many ranks). A rank builds (or reads from a checkpoint) only its own
# slab's particles, so the ranks other than the root need about 1/N of the one-process
# memory plus the floor; the root also gathers the whole set while it writes a snapshot or
# a checkpoint. Prints per rank count
#   bench: case=<name> ranks=<N> one_process_mb=<m> floor_mb=<m> root_mb=<m>
#          others_max_mb=<m> others_above_floor_vs_one_process=<ratio>
# Each run is then restarted on as many ranks from its last checkpoint, and that restart's
# peaks are printed the same way (restart=1). See bench/README.md.
#
#   bench/mpi_memory.sh [--steps N] [--ranks "2 4 8"] [CASE.toml]
#
# Default case: cases/bench-block.toml (185 000 particles). Env: PFSPH_BIN (default
# build/pfsph).
set -uo pipefail

SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
ROOT="$(dirname "$(dirname "$SELF")")"
source "$ROOT/bench/paths.sh"
cd "$ROOT" || exit 1
OUT="$(from_caller "${PFSPH_BENCH_OUT:-$ROOT/bench/out}")/mpi-memory"
PFSPH="$(pfsph_binary "$ROOT")"
STEPS=5
RANKS="2 4 8"
CASE=cases/bench-block.toml

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$SELF"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --steps) [[ $# -ge 2 ]] || { echo "bench: --steps needs a value"; exit 2; }; STEPS="$2"; shift ;;
        --ranks) [[ $# -ge 2 ]] || { echo "bench: --ranks needs a value"; exit 2; }; RANKS="$2"; shift ;;
        -h|--help) usage; exit 0 ;;
        -*) echo "bench: unknown option $1" >&2; usage >&2; exit 2 ;;
        *) CASE="$(from_caller "$1")" ;;
    esac
    shift
done
[[ $STEPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --steps expects a positive integer, got '$STEPS'"; exit 2; }
[[ -n "${RANKS// /}" ]] || { echo "bench: --ranks expects integers of at least 2, got '$RANKS'"; exit 2; }
for n in $RANKS; do
    [[ $n =~ ^([2-9]|[1-9][0-9]+)$ ]] || { echo "bench: --ranks expects integers of at least 2, got '$RANKS'"; exit 2; }
done
[[ -x "$PFSPH" ]] || { echo "bench: pfsph binary not found at $PFSPH (build it, or set PFSPH_BIN)"; exit 2; }
command -v mpirun >/dev/null || { echo "bench: mpirun not found (scripts/install-deps.sh installs openmpi-bin)"; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$OUT"
name=$(basename "$CASE" .toml)
SET=(--quiet --force --threads 1 --set "time.max_steps=$STEPS")
MPI=(mpirun --bind-to none --oversubscribe)

"$PFSPH" run "$CASE" --out "$OUT/$name-1" "${SET[@]}" || { echo "bench: $CASE on one process failed"; exit 1; }
status=0
for n in $RANKS; do
    "${MPI[@]}" -np "$n" "$PFSPH" run tests/data/e2e-tiny.toml --out "$OUT/floor-$n" "${SET[@]}" \
        --set "domain.hi=[1.2e-2,2.8e-3,2.8e-3]" ||
        { echo "bench: the tiny case on $n ranks failed"; status=1; continue; }
    "${MPI[@]}" -np "$n" "$PFSPH" run "$CASE" --out "$OUT/$name-$n" "${SET[@]}" ||
        { echo "bench: $CASE on $n ranks failed"; status=1; continue; }
    cp "$OUT/$name-$n/run.json" "$OUT/$name-$n/run-before-restart.json"
    "${MPI[@]}" -np "$n" "$PFSPH" run --restart "$OUT/$name-$n" --quiet --threads 1 \
        --set "time.max_steps=$((2 * STEPS))" ||
        { echo "bench: the restart on $n ranks failed"; status=1; continue; }
    python3 - "$OUT" "$name" "$n" <<'PY' || status=1
import json, sys
out, name, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
mb = 1 / 2**20
one = json.load(open(f"{out}/{name}-1/run.json"))["memory"]["peak_rss_bytes"] * mb
floor = max(json.load(open(f"{out}/floor-{n}/run.json"))["memory"]["peak_rss_bytes_per_rank"]) * mb
# (run-before-restart.json: the run's; run.json: the restarted processes')
for restart, f in ((0, "run-before-restart.json"), (1, "run.json")):
    j = json.load(open(f"{out}/{name}-{n}/{f}"))
    peaks = [p * mb for p in j["memory"]["peak_rss_bytes_per_rank"]]
    assert j["ranks"] == n and len(peaks) == n
    others = max(peaks[1:])
    print(f"bench: case={name} ranks={n} restart={restart} particles={j['particles']['total']} "
          f"one_process_mb={one:.1f} floor_mb={floor:.1f} root_mb={peaks[0]:.1f} "
          f"others_max_mb={others:.1f} others_above_floor_vs_one_process={(others - floor) / one:.3f}")
PY
done
exit $status
