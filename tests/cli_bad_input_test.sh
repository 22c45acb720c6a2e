#!/usr/bin/env bash
# End to end: bad input the probe of session 36 found accepted (/tmp/h3-report.md), refused
# with messages naming the file and what was expected.
# - A FIFO given as an input (a body's particle file, a snapshot, a .pvd entry, a restart's
#   checkpoint.bin) is refused before it is opened: the open blocked for ever (and
#   `run` ignored SIGTERM while it waited). Each command runs under `timeout`.
# - A snapshot whose `type` holds 7 (not 0 fluid or 1 solid) is refused by export and analyze,
#   and so is a compressed one (its blocks were read as raw arrays); analyze refuses a .pvd that
#   lists one snapshot twice (it was counted twice).
# - `export SNAPSHOT --case OTHER.toml` checks the snapshot against the other case: a box that
#   does not hold its particles, another dx, a material porous where the run's was
#   impermeable are errors naming --case (the file held atoms outside its box, walls as rock).
#
# Usage (ctest does this): bash tests/cli_bad_input_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-bad-input "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PY=/usr/bin/python3
T="timeout -k 5 20"  # (a reader blocked on a FIFO: 124 or 137, not a hang)

"$PFSPH" run "$CASE" --out run1 --quiet --threads 1 --set time.max_steps=2 --set output.snapshot_every=0 \
  --set output.checkpoint_every=1 || fail "run1: exit $?"
last=$(ls run1/snapshots/snap_*.vtu | tail -1)

# --- FIFOs as inputs
mkfifo w.fifo.data
sed -e '/^\[\[body\]\]/,$d' "$CASE" > fifo-body.toml
cat >> fifo-body.toml <<'TOML'
[[body]]
name = "water"
shape = "file"
file = "w.fifo.data"
kind = "fluid"
TOML
expect_error check-fifo "fifo-body.toml:" "body 'water': w.fifo.data: cannot open the particle file: not a regular file (a FIFO" -- \
  $T "$PFSPH" check fifo-body.toml --threads 1
expect_error run-fifo "w.fifo.data: cannot open the particle file: not a regular file (a FIFO" -- \
  $T "$PFSPH" run fifo-body.toml --threads 1 --quiet --out run-fifo
mkfifo s.fifo.vtu
expect_error analyze-fifo "cannot open 's.fifo.vtu': not a regular file (a FIFO" -- $T "$PFSPH" analyze contact-angle s.fifo.vtu
expect_error export-fifo "cannot open 's.fifo.vtu': not a regular file (a FIFO" -- \
  $T "$PFSPH" export s.fifo.vtu --out s.csv --case "$CASE"
# A .pvd entry that is a FIFO (a copy of the run whose last snapshot is one).
cp -r run1 run2
rm "run2/snapshots/$(basename "$last")"
mkfifo "run2/snapshots/$(basename "$last")"
expect_error analyze-pvd-fifo "not a regular file (a FIFO" -- $T "$PFSPH" analyze droplet-pressure run2
# A run directory whose run.json is a FIFO: analyze reads it for the case (front, infiltration).
cp -r run1 run4
rm run4/run.json
mkfifo run4/run.json
expect_error analyze-runjson-fifo "run4/run.json': not a regular file (a FIFO" -- \
  $T "$PFSPH" analyze infiltration run4 --no-snapshots
# A restart whose run.json is a FIFO: refused before anything is opened (the restart writes it
# in place, and the open for writing would wait for a reader for ever).
cp -r run1 run5
rm run5/run.json
mkfifo run5/run.json
before=$(cd run5 && find . -printf "%p %y %s %T@\n" | sort)
expect_error restart-runjson-fifo "run5/run.json: not a regular file (a FIFO" "move it away" -- \
  $T "$PFSPH" run --restart run5 --threads 1 --quiet --set time.max_steps=4
[[ $(cd run5 && find . -printf "%p %y %s %T@\n" | sort) == "$before" ]] || fail "restart-runjson-fifo: run5 changed"
# A restart whose checkpoint.bin is a FIFO (and no checkpoint.prev.bin).
cp -r run1 run3
rm -f run3/checkpoint.bin run3/checkpoint.prev.bin
mkfifo run3/checkpoint.bin
expect_error restart-fifo "run3/checkpoint.bin: not a regular file (a FIFO" -- \
  $T "$PFSPH" run --restart run3 --threads 1 --quiet --set time.max_steps=4

# --- A snapshot type other than 0 or 1 (every fluid particle's type byte set to 7)
"$PY" - "$last" type7.vtu <<'PY' || fail "type7.vtu: not written"
import re, struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
head = b[:b.index(b'<AppendedData')].decode()
n = int(re.search(r'NumberOfPoints="(\d+)"', head).group(1))
off = int(re.search(r'<DataArray type="UInt8" Name="type"[^>]*offset="(\d+)"', head).group(1))
data0 = b.index(b'_', b.index(b'<AppendedData')) + 1
assert struct.unpack_from('<Q', b, data0 + off)[0] == n
for i in range(n):
    if b[data0 + off + 8 + i] == 0:
        b[data0 + off + 8 + i] = 7
open(sys.argv[2], 'wb').write(b)
PY
expect_error type7-export "read_vtu 'type7.vtu': array 'type' holds 7 at particle" "expected 0 (fluid) or 1 (solid)" -- \
  "$PFSPH" export type7.vtu --out t7.csv --case "$CASE"
[[ ! -e t7.csv ]] || fail "type7: t7.csv written"
expect_error type7-analyze "array 'type' holds 7 at particle" -- "$PFSPH" analyze droplet-pressure type7.vtu --case "$CASE"

# --- export SNAPSHOT --case OTHER: the other case checked against the snapshot
expect_rc 0 own "$PFSPH" export "$last" --out own.csv --case "$CASE"  # (its own case: fine)
sed -e 's/^hi = \[2.8e-3, 2.8e-3, 2.8e-3\] .*/hi = [2.0e-3, 2.8e-3, 2.8e-3]/' "$CASE" > small-box.toml
expect_error small-box "--case small-box.toml: the solid particle" "lies outside its domain along x [-0.0008, 0.002]" \
  "expected the snapshot's own case, or one whose box holds its particles" -- \
  "$PFSPH" export "$last" --out small.data --case small-box.toml
[[ ! -e small.data ]] || fail "small-box: small.data written"
sed -e 's/^dx = 2.0e-4/dx = 1.0e-4/' -e 's/^h = 6.84e-4/h = 3.42e-4/' "$CASE" > fine.toml
expect_error fine-dx "--case fine.toml: its particles.dx = 0.0001 m, but the particles of $last lie 0.0002 m apart" -- \
  "$PFSPH" export "$last" --out fine.data --case fine.toml
sed -e 's/^s_sf = 1.0e-5$/s_sf = 1.0e-5\nporous = true\ntheta_s = 0.2\nK_s = 1e-6\nS_s = 1e-6\nvg_alpha = 1.0\nvg_n = 2.0/' \
  -e 's/^material = "wall"$/material = "wall"\npsi = -1.0/' "$CASE" > porous-wall.toml
expect_error porous-wall "--case porous-wall.toml: its material index 0 is \"wall\", porous, but the snapshot's solid particle" \
  "carries no water, as an impermeable solid of its run" -- "$PFSPH" export "$last" --out pw.data --case porous-wall.toml
# --- A compressed VTU (a `compressor` attribute: its blocks are not raw arrays) is refused.
sed -e 's/header_type="UInt64"/header_type="UInt64" compressor="vtkZLibDataCompressor"/' "$last" > zlib.vtu
expect_error zlib-vtu "compressed (compressor=\"vtkZLibDataCompressor\")" "save it uncompressed" -- \
  "$PFSPH" analyze droplet-pressure zlib.vtu --case "$CASE"

# --- A .pvd that lists one snapshot twice (it would be counted twice) is refused by analyze.
cp -r run1 run6
"$PY" - run6/snapshots.pvd <<'PY' || fail "run6: pvd not edited"
import sys
p = sys.argv[1]
lines = open(p).read().splitlines(keepends=True)
k = max(i for i, l in enumerate(lines) if "<DataSet" in l)
open(p, "w").write("".join(lines[:k + 1] + [lines[k].replace('timestep="', 'timestep="9')] + lines[k + 1:]))
PY
expect_error pvd-twice "run6/snapshots.pvd: lists snapshots/$(basename "$last") twice" "expected each snapshot once" -- \
  "$PFSPH" analyze droplet-pressure run6

# --- A .pvd whose list goes back in time (two entries swapped) is refused by analyze.
cp -r run1 run-order
"$PY" - run-order/snapshots.pvd <<'PY' || fail "run-order: pvd not edited"
import sys
p = sys.argv[1]
lines = open(p).read().splitlines(keepends=True)
k = [i for i, l in enumerate(lines) if "<DataSet" in l]
lines[k[0]], lines[k[1]] = lines[k[1]], lines[k[0]]
open(p, "w").write("".join(lines))
PY
expect_error pvd-order "run-order/snapshots.pvd: lists snapshots/snap_000000.vtu at t = 0 s after snap_000001.vtu" \
  "expected the snapshots in time order" -- "$PFSPH" analyze droplet-pressure run-order

# --- A .pvd timestep that differs from its snapshot's TIME (the list edited, or the snapshot
# replaced by another) is refused by analyze, naming the .pvd, the file and both times.
cp -r run1 run7
"$PY" - run7/snapshots.pvd <<'PY' || fail "run7: pvd not edited"
import re, sys
p = sys.argv[1]
lines = open(p).read().splitlines(keepends=True)
k = max(i for i, l in enumerate(lines) if "<DataSet" in l)
lines[k] = re.sub(r'timestep="[^"]*"', 'timestep="7"', lines[k])
open(p, "w").write("".join(lines))
PY
for cmd in droplet-pressure contact-angle; do
  expect_error pvd-time-$cmd "run7/snapshots.pvd: lists run7/snapshots/$(basename "$last") at t = 7 s (its timestep), but the snapshot's TIME is " \
    "s: expected the same time (the .pvd edited, or the snapshot replaced by another)" -- "$PFSPH" analyze $cmd run7
done

# --- A snapshot without TIME field data: read alone, its time is 0 s, with a warning naming it;
# over a run it takes the .pvd's timestep (no warning). A snapshot without its `material` array:
# its solids are material 0 in a case of one [[material]]; with two, droplet-pressure (their
# s_sf) refuses it.
sed -e '/Name="TIME"/d' "$last" > notime.vtu
expect_rc 0 notime "$PFSPH" analyze droplet-pressure notime.vtu --case "$CASE" --json notime.json
err_has notime "pfsph: warning: notime.vtu: no TIME field data (the snapshot's time, which pfsph run writes): its time is taken as 0 s"
json_warning notime.json "no TIME field data"
grep -qF "snapshot: notime.vtu (t = 0 s)" notime.out || fail "notime: $(cat notime.out)"
expect_rc 0 notime-vb "$PFSPH" analyze velocity-bands notime.vtu --axis y --plane 3e-3 --edges 0,1e-2 --json notime-vb.json
json_warning notime-vb.json "no TIME field data"
cp -r run1 run8
for f in run8/snapshots/snap_*.vtu; do sed -i -e '/Name="TIME"/d' "$f"; done
expect_rc 0 notime-run "$PFSPH" analyze droplet-pressure run8 --json notime-run.json
err_lacks notime-run "TIME"
"$PY" - <<'PY' || fail "notime-run: the .pvd's times not taken: $(cat notime-run.out)"
import json, re
pvd = [float(t) for t in re.findall(r'timestep="([^"]*)"', open("run8/snapshots.pvd").read())]
got = [r["time"] for r in json.load(open("notime-run.json"))["series"]]
assert got == pvd and got[-1] > 0, (got, pvd)
PY
sed -e '/Name="material"/d' "$last" > nomat.vtu
expect_rc 0 nomat "$PFSPH" analyze droplet-pressure nomat.vtu --case "$CASE"
sed -e 's/^\[\[material\]\]$/[[material]]\nname = "other"\ns_sf = 2.0e-5\n\n[[material]]/' "$CASE" > two-mat.toml
expect_rc 0 two-mat "$PFSPH" analyze droplet-pressure "$last" --case two-mat.toml
expect_error nomat-two "nomat.vtu: no per-particle 'material' array, and the case has 2 [[material]]: expected one" \
  "the s_sf of their wall forces" -- "$PFSPH" analyze droplet-pressure nomat.vtu --case two-mat.toml
# (an integer array of two components had been read as two values per particle, misaligned)
sed -e 's/Name="material" NumberOfComponents="1"/Name="material" NumberOfComponents="2"/' "$last" > mat2.vtu
expect_error mat2 "mat2.vtu': array 'material' has 2 components: expected 1 (one value per particle)" -- \
  "$PFSPH" analyze contact-angle mat2.vtu --case "$CASE"

echo "cli_bad_input_test: PASS"
