#!/usr/bin/env bash
# Side-by-side benchmark: pfsph (2 OpenMP threads) against LAMMPS' SPH package
# (mpirun -np 2) on the same "water block resting in a closed solid box", two sizes,
# runs interleaved A B A B A B, medians. See bench/README.md.
#
#   bench/run_bench.sh [--lammps-only] [--no-pairwise] [--reps N] [--sizes 100k,400k]
#
#   --lammps-only  LAMMPS side only (no pfsph binary needed)
#   --no-pairwise  pfsph without its pairwise force (default: on, with the wall treatment,
#                  the full model; LAMMPS runs its physics as it is, which has neither)
#
# Env: PFSPH_BIN (default build/pfsph), PFSPH_BENCH_THREADS (2), PFSPH_BENCH_RANKS (2),
#      PFSPH_BENCH_SET ("key=value ..." extra --set overrides for pfsph),
#      PFSPH_BENCH_TIMEOUT (seconds per run, 1800), PFSPH_LAMMPS_CACHE (see build_lammps.sh),
#      PFSPH_BENCH_KEEP=1 (keep pfsph's snapshots and checkpoint under bench/out/).
set -uo pipefail

SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
ROOT="$(dirname "$(dirname "$SELF")")"
source "$ROOT/bench/paths.sh"
cd "$ROOT" || exit 1
BENCH="$ROOT/bench"
OUT="$BENCH/out"
CSV="$OUT/bench.csv"
PY=python3

LAMMPS_ONLY=0
PAIRWISE=(--pairwise)
REPS=3
SIZES="100k,400k"
WARMUP=20
STEPS=200
THREADS="${PFSPH_BENCH_THREADS:-2}"
RANKS="${PFSPH_BENCH_RANKS:-2}"
TMO="${PFSPH_BENCH_TIMEOUT:-1800}"
PFSPH="$(pfsph_binary "$ROOT")"

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$SELF"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --lammps-only) LAMMPS_ONLY=1 ;;
        --no-pairwise) PAIRWISE=() ;;
        --pairwise) PAIRWISE=(--pairwise) ;;
        --reps) [[ $# -ge 2 ]] || { echo "bench: --reps needs a value"; exit 2; }; REPS="$2"; shift ;;
        --reps=*) REPS="${1#*=}" ;;
        --sizes) [[ $# -ge 2 ]] || { echo "bench: --sizes needs a value"; exit 2; }; SIZES="$2"; shift ;;
        --sizes=*) SIZES="${1#*=}" ;;
        -h|--help) usage; exit 0 ;;
        *) echo "bench: unknown option $1" >&2; usage >&2; exit 2 ;;
    esac
    shift
done
[[ $REPS =~ ^[1-9][0-9]*$ ]] || { echo "bench: --reps expects a positive integer, got '$REPS'"; exit 2; }
[[ -n ${SIZES// /} ]] || { echo "bench: --sizes expects one or more of 100k, 400k, nfN"; exit 2; }

# Size name -> fluid cube edge nf; totals (nf+10)^3 nearest 100 000 and 400 000:
#   100k: nf=36 -> 46 656 fluid + 50 680 wall =  97 336
#   400k: nf=64 -> 262 144 fluid + 143 080 wall = 405 224
nf_of() {
    case "$1" in
        100k) echo 36 ;;
        400k) echo 64 ;;
        nf[0-9]*) echo "${1#nf}" ;;     # e.g. nf8 for a quick test
        *) echo "bench: unknown size $1 (100k, 400k or nfN)" >&2; return 1 ;;
    esac
}

IFS=',' read -r -a SIZE_LIST <<< "$SIZES"
for s in "${SIZE_LIST[@]}"; do nf_of "$s" >/dev/null || exit 2; done
LARGE="${SIZE_LIST[-1]}"

cores="$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 0)"
echo "bench: host cores=$cores pfsph_threads=$THREADS lammps_ranks=$RANKS reps=$REPS sizes=$SIZES" \
     "warmup=$WARMUP steps=$STEPS pfsph_pairwise_force=$([[ ${#PAIRWISE[@]} -gt 0 ]] && echo on || echo off)"
if [[ "$cores" -lt 2 ]]; then echo "bench: WARNING fewer than 2 cores online; per-core figures are not meaningful"; fi

# --- pfsph present? --------------------------------------------------------------------
if [[ $LAMMPS_ONLY -eq 0 && ! -x "$PFSPH" ]]; then
    echo "bench: pfsph binary not found at $PFSPH: build it first (cmake -S . -B build && cmake --build build)," \
         "set PFSPH_BIN, or run bench/run_bench.sh --lammps-only"
    exit 2
fi

# --- LAMMPS with SPH -------------------------------------------------------------------
echo "bench: building/checking LAMMPS with SPH (bench/build_lammps.sh; first time 7-8 min)"
LMP="$("$BENCH/build_lammps.sh" | tail -n 1)"
if [[ -z "$LMP" || ! -x "$LMP" ]]; then echo "bench: LAMMPS build failed"; exit 1; fi
command -v mpirun >/dev/null || { echo "bench: mpirun not found (apt-get install openmpi-bin)"; exit 1; }
echo "bench: lammps=$LMP"

mkdir -p "$OUT"
[[ -f "$CSV" ]] && mv -f "$CSV" "$CSV.prev"
read -r -a EXTRA_SET <<< "${PFSPH_BENCH_SET:-}"
SET_ARGS=()
for kv in "${EXTRA_SET[@]}"; do SET_ARGS+=(--set "$kv"); done

run_lammps() {  # size nf rep
    local size="$1" nf="$2" rep="$3" dir="$OUT/lammps-$1"
    local log="$dir/log.rep$rep"
    rm -f "$log"
    ( cd "$dir" && OMP_NUM_THREADS=1 timeout "$TMO" \
        mpirun --allow-run-as-root -np "$RANKS" "$LMP" -in in.block -log "log.rep$rep" -screen none \
        > "stdout.rep$rep" 2>&1 )
    local rc=$?
    if [[ $rc -ne 0 ]]; then
        $PY "$BENCH/bench_results.py" fail "$CSV" --size "$size" --rep "$rep" --nf "$nf" --engine lammps \
            --why "mpirun exit $rc, see $dir/stdout.rep$rep and $log"
        tail -n 5 "$dir/stdout.rep$rep" "$log" 2>/dev/null | sed 's/^/bench:   | /'
        return 1
    fi
    $PY "$BENCH/bench_results.py" add-lammps "$CSV" --size "$size" --rep "$rep" --nf "$nf" \
        --log "$log" --steps "$STEPS"
}

run_pfsph() {  # size nf rep
    local size="$1" nf="$2" rep="$3"
    local dir="$OUT/pfsph-$size-rep$rep"
    rm -rf "$dir"
    OMP_NUM_THREADS="$THREADS" timeout "$TMO" \
        "$PFSPH" run "$OUT/block-$size.toml" --out "$dir" --threads "$THREADS" "${SET_ARGS[@]}" \
        > "$OUT/pfsph-$size-rep$rep.log" 2>&1
    local rc=$?
    if [[ $rc -ne 0 ]]; then
        $PY "$BENCH/bench_results.py" fail "$CSV" --size "$size" --rep "$rep" --nf "$nf" --engine pfsph \
            --why "pfsph exit $rc, see $OUT/pfsph-$size-rep$rep.log"
        tail -n 5 "$OUT/pfsph-$size-rep$rep.log" | sed 's/^/bench:   | /'
        return 1
    fi
    $PY "$BENCH/bench_results.py" add-pfsph "$CSV" --size "$size" --rep "$rep" --nf "$nf" \
        --run-json "$dir/run.json" --threads "$THREADS"
    local ok=$?
    # snapshots and checkpoint are ~90 MB a run at 400k: keep only the small files
    if [[ "${PFSPH_BENCH_KEEP:-0}" != 1 ]]; then
        find "$dir" -mindepth 1 -maxdepth 1 ! -name run.json ! -name series.csv ! -name case.toml \
            ! -name overrides.txt -exec rm -rf -- {} +
    fi
    return $ok
}

t0=$SECONDS
for size in "${SIZE_LIST[@]}"; do
    nf="$(nf_of "$size")"
    read -r fluid wall total <<< "$($PY "$BENCH/lammps_block.py" counts --nf "$nf")"
    echo "bench: size=$size nf=$nf expected particles=$total (fluid=$fluid wall=$wall) in both the LAMMPS input and the pfsph case"
    mkdir -p "$OUT/lammps-$size"
    $PY "$BENCH/lammps_block.py" gen --nf "$nf" --warmup "$WARMUP" --steps "$STEPS" -o "$OUT/lammps-$size/in.block"
    $PY "$BENCH/lammps_block.py" pfsph-case --nf "$nf" --steps $((WARMUP + STEPS)) "${PAIRWISE[@]}" \
        -o "$OUT/block-$size.toml"
    for ((rep = 1; rep <= REPS; rep++)); do
        if [[ $LAMMPS_ONLY -eq 0 ]]; then run_pfsph "$size" "$nf" "$rep"; fi
        run_lammps "$size" "$nf" "$rep"
    done
done
echo "bench: raw table $CSV; took $((SECONDS - t0)) s"
summary_args=(--large "$LARGE")
[[ $LAMMPS_ONLY -eq 1 ]] && summary_args+=(--lammps-only)
$PY "$BENCH/bench_results.py" summary "$CSV" "${summary_args[@]}"
