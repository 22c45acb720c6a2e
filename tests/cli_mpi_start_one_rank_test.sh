#!/usr/bin/env bash
# Start-up on several processes where one rank meets an error the others do not, after the
# case is read: the rank that fails alone is named, every rank exits 2 and nothing hangs
# (each hung for ever). A node that cannot see a file the others read: mpirun -wdir gives
# each rank its own working directory, as a node without the shared file system would.
#  (a) a restart whose checkpoint rank 1 cannot read (its run directory has the case, not
#      the checkpoint);
#  (b) a new run whose body's particle file rank 1 cannot read (read when the case is built);
#  (c) a restart on 2 ranks whose checkpoint holds a damaged neighbour structure for rank 1
#      only (zeroed, the checksum made again: a file of another build, or edited).
#
# Usage (ctest does this): bash tests/cli_mpi_start_one_rank_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-mpi-start-one-rank "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(timeout 60 mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1)
# once LABEL TEXT: TEXT exactly once in LABEL's stderr
once() { [[ $(grep -cF -- "$2" "$1.err") -eq 1 ]] || fail "$1: expected '$2' once in: $(cat "$1.err")"; }
# two_ranks DIR0 DIR1 ARGS...: pfsph ARGS on rank 0 in DIR0 and on rank 1 in DIR1
two_ranks() {
  local d0=$1 d1=$2
  shift 2
  "${MPIRUN[@]}" -np 1 -wdir "$PWD/$d0" "$PFSPH" "$@" : -np 1 -wdir "$PWD/$d1" "$PFSPH" "$@"
}

step "(a) a checkpoint rank 1 cannot read"
mkdir A B
(cd A && "$PFSPH" run "$CASE" --out r --threads 1 --quiet --set time.max_steps=50) || fail "(a) the first leg"
mkdir B/r
cp A/r/case.toml B/r/
[[ ! -f A/r/overrides.txt ]] || cp A/r/overrides.txt B/r/
expect_rc 2 unseen-checkpoint two_ranks A B run --restart r --threads 1 --quiet --set time.max_steps=60
once unseen-checkpoint "pfsph: error on rank 1: cannot read 'r/checkpoint.bin'"
once unseen-checkpoint "the start is refused on all 2 ranks"
python3 -c "import json, sys; j = json.load(open('A/r/run.json')); sys.exit(0 if j['step'] == 50 else j['step'])" ||
  fail "(a) the refused restart changed run.json"

step "(b) a particle file rank 1 cannot read"
mkdir C D
python3 - C/water.csv <<'PY'
import sys
dx = 2e-4  # (e2e-tiny's water block, 10 x 10 x 10 sites)
with open(sys.argv[1], "w") as f:
    f.write("x,y,z\n")
    for i in range(10):
        for j in range(10):
            for k in range(10):
                f.write(f"{(i + 0.5) * dx:.6g},{(j + 0.5) * dx:.6g},{(k + 0.5) * dx:.6g}\n")
PY
sed -e '/^\[\[body\]\]/,$d' "$CASE" > C/case.toml
cat >> C/case.toml <<'TOML'
[[body]]
name = "water"
kind = "fluid"
shape = "file"
file = "water.csv"

[[body]]
name = "walls"
kind = "solid"
shape = "box"
material = "wall"
overlap = "skip"
TOML
cp C/case.toml D/
expect_rc 2 unseen-file two_ranks C D run case.toml --out o --threads 1 --quiet --set time.max_steps=5
once unseen-file "pfsph: error on rank 1: "
err_has unseen-file "water.csv"
once unseen-file "the start is refused on all 2 ranks"
[[ ! -e C/o/run.json ]] || fail "(b) the refused start left C/o/run.json"
step "(c) rank 1's neighbour structure damaged in the checkpoint"
expect_rc 0 damaged-run "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out d --threads 1 --quiet --set time.max_steps=50
rm -f d/checkpoint.prev.bin
python3 - d/checkpoint.bin <<'PY' || fail "(c) damaging the checkpoint"
import struct, sys
path = sys.argv[1]
b = bytearray(open(path, "rb").read())
H = 32  # (src/io/checkpoint.hpp: the header, then n and the arrays, time .. next_id, rng)
n = struct.unpack_from("<Q", b, H)[0]
q = H + 8 + n * (10 * 8 + 1 + 2 + 8 + 8 + 8 + 1 + 4) + 32
k = struct.unpack_from("<Q", b, q)[0]; q += 8 + 8 * k
m = struct.unpack_from("<Q", b, q)[0]; q += 8 + m  # (the case record)
elen = struct.unpack_from("<Q", b, q)[0]; es = q + 8; ee = es + elen
assert struct.unpack_from("<I", b, es)[0] == 10, "engine state layout"
# The engine state ends with the ranks' structures: u64 count (2), then each as u64 length
# and bytes; rank 1's is the last.
found = None
for p in range(ee - 16, es, -1):
    if struct.unpack_from("<Q", b, p)[0] != ee - (p + 8): continue
    for p0 in range(p - 8, es + 8, -1):
        if struct.unpack_from("<Q", b, p0)[0] == p - (p0 + 8) and struct.unpack_from("<Q", b, p0 - 8)[0] == 2:
            found = (p + 8, ee)
            break
    if found: break
assert found, "rank 1's structure not found"
b[found[0]:found[1]] = bytes(found[1] - found[0])
h = 0xcbf29ce484222325
for c in bytes(b[H:]):
    h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
struct.pack_into("<Q", b, 24, h)
open(path, "wb").write(b)
PY
expect_rc 2 damaged "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart d --threads 1 --quiet
once damaged "pfsph: error on rank 1: checkpoint engine state does not match the case's grid"
echo "PASS"
