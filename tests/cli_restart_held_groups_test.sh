#!/usr/bin/env bash
# A restart from a checkpoint written before every held body was a group of its own
# (Richards state version 4 and before: Particles::head_fixed was 1 for a fixed_head body
# without a psi schedule, 2 + k for the k-th body with one), on the column held at a
# constant head below and at a psi schedule on top (tests/data/e2e-column-two-held.toml).
# The checkpoint is made old here from one of this build (its held particles renumbered,
# the Richards state cut to version 4, the checksum made again). The restart must read the
# old numbering: the top slab follows its schedule to psi(20 s) = -0.5 m as in the
# uninterrupted run (it took the old 2 for the bottom body's group and stayed at its
# checkpoint's head), and both bodies' shares of water_boundary_in count from the restart.
#
# Usage (ctest does this): bash tests/cli_restart_held_groups_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-restart-held-groups "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
TWO="$SRC/tests/data/e2e-column-two-held.toml"

expect_rc 0 ref "$PFSPH" run "$TWO" --out ref --threads 2 --quiet --set output.checkpoint_every=30
expect_rc 0 part "$PFSPH" run "$TWO" --out part --threads 2 --quiet --set output.checkpoint_every=30 --set time.max_steps=60
rm -f part/checkpoint.prev.bin
python3 - part/checkpoint.bin <<'PY' || fail "making the checkpoint old"
import struct, sys
path = sys.argv[1]
b = bytearray(open(path, "rb").read())
assert b[:8] == b"PFSPHCKP" and struct.unpack_from("<I", b, 8)[0] == 4
H = 32
n = struct.unpack_from("<Q", b, H)[0]
at = H + 8 + n * (10 * 8 + 1 + 2 + 8 + 8 + 8)  # x..rho, kind, material, id, theta, psi
# held-bottom (group 0, no schedule): 2 -> 1; held-top (group 1, the one schedule): 3 -> 2
renumbered = {2: 1, 3: 2}
held = [b[at + i] for i in range(n)]
assert set(held) == {0, 2, 3}, set(held)
for i in range(n):
    b[at + i] = renumbered.get(b[at + i], b[at + i])
q = at + n + 4 * n  # (head_fixed, proximity_ratio)
q += 8 + 8 + 8 + 8  # time dt step next_id
k = struct.unpack_from("<Q", b, q)[0]; q += 8 + 8 * k
for _ in range(2):  # extra_json, engine_state
    m = struct.unpack_from("<Q", b, q)[0]; q += 8 + m
m = struct.unpack_from("<Q", b, q)[0]
rs = q + 8
assert rs + m == len(b)
version, = struct.unpack_from("<I", b, rs)
assert version >= 5, version  # (versions 5 on add to the end: version 4 is their prefix)
ranks, = struct.unpack_from("<I", b, rs + 4 + 6 * 8)
v4 = 4 + 6 * 8 + 4 + ranks * 3 * 8 + 8  # (version 4 ends with the largest Theta_f)
struct.pack_into("<I", b, rs, 4)
b = b[:rs + v4]
struct.pack_into("<Q", b, q, v4)
payload = bytes(b[H:])
h = 0xcbf29ce484222325
for c in payload:
    h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
struct.pack_into("<Q", b, 16, len(payload))
struct.pack_into("<Q", b, 24, h)
open(path, "wb").write(b)
PY
expect_rc 0 restart "$PFSPH" run --restart part --threads 2 --quiet --set time.max_steps=0
/usr/bin/python3 - ref part "$PFSPH_TEST_DATA" <<'PY' || fail "the restart of the old checkpoint"
import csv, glob, sys
sys.path.insert(0, sys.argv[3])
from vtu_reader import read_vtu
def die(m): sys.exit(m)
def top_psi(run):
    last = sorted(glob.glob(run + "/snapshots/snap_*.vtu"))[-1]
    n, t, step, a = read_vtu(last, die)
    z = [a["Points"][3 * k + 2] for k in range(n)]
    return t, [a["psi"][k] for k in range(n) if z[k] > 0.25]
t_ref, ref = top_psi(sys.argv[1])
t, got = top_psi(sys.argv[2])
assert abs(t - t_ref) < 1e-9 and abs(t - 20) < 1e-6, (t, t_ref)
print(f"top psi at t = {t:g} s: uninterrupted {min(ref):.6g} .. {max(ref):.6g}, restarted {min(got):.6g} .. {max(got):.6g}")
# (the snapshot's heads are those of the last step's start, a step before 20 s)
assert max(abs(p + 0.5) for p in ref) < 0.01, ref[:3]
assert max(abs(p - q) for p, q in zip(got, ref)) < 1e-6, "the top slab left its schedule"
rows = list(csv.DictReader(open(sys.argv[2] + "/series.csv")))
r0 = next(r for r in rows if int(r["step"]) == 60)
r1 = rows[-1]
d_total = float(r1["water_boundary_in"]) - float(r0["water_boundary_in"])
# (an old checkpoint holds no shares: they count from 0 at the restart, docs/output.md)
d_parts = sum(float(r1[c]) for c in ["water_boundary_in.held-bottom", "water_boundary_in.held-top"])
print(f"boundary water since the restart: total {d_total:.6g}, the bodies' shares {d_parts:.6g} m^3")
assert abs(d_total - d_parts) <= 1e-9 * abs(d_total), (d_total, d_parts)
assert float(r1["water_boundary_in.held-top"]) != 0 and float(r1["water_boundary_in.held-bottom"]) < 0, r1
PY
echo "PASS"
