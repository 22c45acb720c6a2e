#!/usr/bin/env bash
# End to end: `pfsph analyze` on damaged or odd input (tiny files made here): exit code 2 and
# one message naming the file and the array, key, option or column, never a crash or a
# result of nan; outputs through a symlink, a FIFO or a device are written in place.
#
# Usage (ctest does this): bash tests/cli_analyze_robustness_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-robustness "$@"

failures=0
bad() { echo "FAIL [$1]: $2" >&2; failures=$((failures + 1)); }
# expect_bad LABEL NEEDLE... -- COMMAND...: exit 2 (WANT_RC=5 expect_bad ...: an output not
# written), every NEEDLE on stderr, no crash.
expect_bad() {
  local label=$1 needles=() rc=0 want=${WANT_RC:-2}
  shift
  while [[ $1 != -- ]]; do needles+=("$1"); shift; done
  shift
  "$@" > "$label.stdout" 2> "$label.stderr" || rc=$?
  local err before=$failures n
  err=$(cat "$label.stderr")
  [[ $rc -eq $want ]] || bad "$label" "exit code $rc, expected $want; stderr: $err"
  if grep -Eqi 'segmentation|terminate called|core dumped|aborted|what\(\)|json\.exception' "$label.stderr"; then
    bad "$label" "crashed: $err"
  fi
  for n in "${needles[@]}"; do
    grep -qF -- "$n" "$label.stderr" || bad "$label" "message does not contain '$n': $err"
  done
  [[ $failures -eq $before ]] && echo "ok   [$label] $err"
  return 0
}
expect_ok() {
  local label=$1 rc=0
  shift
  "$@" > "$label.stdout" 2> "$label.stderr" || rc=$?
  [[ $rc -eq 0 ]] && echo "ok   [$label]" || bad "$label" "exit code $rc: $(cat "$label.stderr")"
}
A() { "$PFSPH" analyze "$@"; }

# Inputs: VTU snapshots in the pfsph layout (optionally without type, with a nan or a bad
# material), run directories with run.json and series.csv, roughness point files.
cat > make.py <<'PY'
import json, math, os, struct

import sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu  # tests/data/vtu_writer.py

dx = 2e-4
# a cap of fluid on a 10 x 10 solid plate
solid = [(i * dx, 0.0, k * dx) for i in range(10) for k in range(10)]
fluid = [(i * dx, j * dx, k * dx) for i in range(3, 7) for j in range(1, 4) for k in range(3, 7)]
pos, typ = solid + fluid, [1] * len(solid) + [0] * len(fluid)
vtu("good.vtu", 0.0, pos, typ)
vtu("notype.vtu", 0.0, pos)
vtu("nanvel.vtu", 0.0, pos, typ, vel=[(0, 0, 0)] * (len(pos) - 1) + [(math.nan, 0, 0)])
vtu("nantime.vtu", math.nan, pos, typ)
vtu("mathuge.vtu", 0.0, pos, typ, mat=[65535] * len(pos))
vtu("nofluid.vtu", 0.0, solid, [1] * len(solid))

def run(d, frames, case, series=None):
    os.makedirs(f"{d}/snapshots", exist_ok=True)
    lines = []
    for k, (t, p, ty, kw) in enumerate(frames):
        vtu(f"{d}/snapshots/snap_{k:06d}.vtu", t, p, ty, **kw)
        lines.append(f'<DataSet timestep="{t!r}" group="" part="0" file="snapshots/snap_{k:06d}.vtu"/>')
    open(f"{d}/snapshots.pvd", "w").write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
        'byte_order="LittleEndian">\n<Collection>\n' + "\n".join(lines) + "\n</Collection>\n</VTKFile>\n")
    json.dump({"status": "finished", "case": case}, open(f"{d}/run.json", "w"))
    if series is not None: open(f"{d}/series.csv", "w").write(series)

case = {"particles": {"dx": dx, "rho0": 1000.0}, "gravity": {"g": [0.0, -9.81, 0.0]},
        "domain": {"lo": [0, 0, 0], "hi": [2e-3, 2e-3, 2e-3], "periodic": [False, False, False]}}
drop = lambda t, **kw: (t, [(x + 0.01 * t, y, z) for x, y, z in fluid], [0] * len(fluid), kw)
run("slide", [drop(0.0), drop(0.1), drop(0.2)], case)
run("nandens", [drop(0.0), drop(0.1, rho=[math.nan] * len(fluid)), drop(0.2)], case)
run("per0", [drop(0.0), drop(0.1)], dict(case, domain=dict(case["domain"], periodic=[])))
run("gstring", [drop(0.0), drop(0.1)], dict(case, gravity={"g": "down"}))
run("zero", [drop(0.1), drop(0.1)], case)
# scattered single particles: every cluster is smaller than --min-cluster 5
run("specks", [(t, [(i * 5 * dx, -t * 1e-3 - i * dx, 0.0) for i in range(4)], [0] * 4, {}) for t in (0.0, 0.1)], case)
head = "time,requested_volume,injected_volume,removed_volume,water_fluid,water_matrix,water_drift\n"
run("serieshead", [drop(0.0)], case, head)
run("seriesnan", [drop(0.0)], case, head + "0,0,0,0,0,0,0\nnan,1,1,0,1,0,0\n")

# roughness: a covered 8 x 8 lattice, then one point far away, then a jittered copy
grid = [(i * dx, 0.0, k * dx) for i in range(8) for k in range(8)]
def csv(path, pts):
    open(path, "w").write("x,y,z,type\n" + "".join(f"{x!r},{y!r},{z!r},rock\n" for x, y, z in pts))
csv("far.csv", grid + [(1e300, 0.0, 0.0)])
csv("jitter.csv", grid + [(dx + 1e-11, 0.0, 0.0)])
PY
/usr/bin/python3 make.py

# 1. no 'type' array: one check for every analysis
expect_bad notype-ca "notype.vtu: no per-particle 'type' array" -- A contact-angle notype.vtu --case "$CASE"
expect_bad notype-dp "notype.vtu: no per-particle 'type' array" -- A droplet-pressure notype.vtu --case "$CASE"
expect_bad notype-vb "notype.vtu: no per-particle 'type' array" -- A velocity-bands notype.vtu --plane 1e-3 --edges 0,1e-3
# 2. non-finite values where the analysis reads them; a non-finite time
expect_bad nan-velocity "nanvel.vtu" "array 'velocity'" -- A velocity-bands nanvel.vtu --plane 1e-3 --edges 0,1e-3
expect_bad nan-time "nantime.vtu" "TIME" -- A contact-angle nantime.vtu --case "$CASE"
expect_bad nan-density "snap_000001.vtu" "array 'density'" -- A sliding nandens --direction x
# a listed time that is not one; run.json that is not JSON (no parser tag in the message)
cp -r slide pvdnan && sed -i 's/timestep="0.1"/timestep="nan"/' pvdnan/snapshots.pvd
grep -q 'timestep="nan"' pvdnan/snapshots.pvd || bad pvdnan "test setup: the edit did not apply"
expect_bad pvdnan "pvdnan/snapshots.pvd" "timestep" -- A contact-angle pvdnan --case "$CASE"
cp -r slide badjson && printf '{"case": {' > badjson/run.json
expect_bad badjson "badjson/run.json: not JSON" -- A sliding badjson --direction x
# 3. a lattice larger than the particles can cover
expect_bad rough-far "far.csv" "columns at dx" -- A roughness far.csv --normal y
expect_bad rough-jitter "jitter.csv" "columns at dx" -- A roughness jitter.csv --normal y
# 4. malformed run.json
expect_bad per0 "per0/run.json" "case.domain.periodic" -- A sliding per0 --direction x
expect_bad gstring "gstring/run.json" "case.gravity.g" -- A front gstring --no-tips
# 6. nan/inf options
expect_bad opt-origin "--origin" "finite" -- A front slide --origin nan
expect_bad opt-mu "--mu" -- A sliding slide --mu nan
expect_bad opt-wet "--wet" -- A infiltration slide --wet nan
expect_bad opt-at "--at" -- A head-profile slide --at inf
expect_bad opt-plane "--plane" -- A velocity-bands good.vtu --plane nan --edges 0,1e-3
expect_bad opt-surface-y "--surface-y" -- A contact-angle good.vtu --case "$CASE" --surface-y nan
# 7, 8. counts
expect_bad sections "--sections" -- A front slide --no-tips --sections 100000000
expect_bad min-cluster "--min-cluster" -- A front slide --min-cluster -1
expect_bad min-cluster-all "min_cluster = 5" -- A front specks --no-tips --min-cluster 5
# 9. --direction
expect_bad dir-partial "--direction '1,0x,0'" -- A sliding slide --direction 1,0x,0
expect_bad dir-nan "--direction 'nan,0,0'" -- A sliding slide --direction nan,0,0
expect_ok dir-huge A sliding slide --direction 1e308,-1e308,0  # (downhill: an uphill one is refused)
# 10. series.csv without rows or with a nan
expect_bad series-head "serieshead/series.csv" "no rows" -- A infiltration serieshead --no-snapshots
expect_bad series-nan "seriesnan/series.csv" "column 'time'" -- A infiltration seriesnan --no-snapshots
# 11. out of range
expect_bad sliding-dx "not finite" -- A sliding slide --direction x --dx 1e300
expect_bad sliding-alpha "--alpha" -- A sliding slide --direction x --alpha 1000
expect_bad core-radius "good.vtu" "R_eq" -- A droplet-pressure good.vtu --case "$CASE" --core-radius 1
# 12. messages that name the file
expect_bad material "mathuge.vtu" "material index 65535" -- A droplet-pressure mathuge.vtu --case "$CASE"
expect_bad nofluid "nofluid.vtu" -- A contact-angle nofluid.vtu --case "$CASE"
expect_bad zero-time "zero/snapshots/snap_000001.vtu" -- A front zero --no-tips
WANT_RC=5 expect_bad write-fail "/nonexistent/a.json" -- A front slide --no-tips --json /nonexistent/a.json
# 13. outputs that would overwrite an input or each other
cp good.vtu victim.vtu
expect_bad out-input "--csv victim.vtu" "snapshot" -- A velocity-bands victim.vtu --plane 1e-3 --edges 0,1e-3 --csv victim.vtu
cmp -s good.vtu victim.vtu || bad out-input "the snapshot was overwritten"
expect_bad out-same "--csv same.out" "--json same.out" -- A front slide --no-tips --csv same.out --json same.out

# 5. outputs: a symlink is followed (the link stays), a FIFO and a device are written in place
echo old > target.json
ln -s target.json link.json
expect_ok symlink A front slide --no-tips --json link.json
[[ -L link.json ]] || bad symlink "the link was replaced"
grep -q '"sections"' target.json || bad symlink "the link's target was not written"
mkfifo fifo.csv
cat fifo.csv > fifo.got &
expect_ok fifo A front slide --no-tips --csv fifo.csv
wait
[[ -p fifo.csv ]] || bad fifo "the FIFO was replaced"
grep -q '^section,' fifo.got || bad fifo "nothing came through the FIFO"
# A private copy of /dev/full (root only): the write error is reported, the node stays.
if [[ $(id -u) -eq 0 ]] && mknod full c 1 7 2> /dev/null; then
  WANT_RC=5 expect_bad devfull "cannot write" "full" "No space left" -- A front slide --no-tips --csv full
  [[ -c full ]] || bad devfull "the device node was replaced"
fi

if [[ $failures -ne 0 ]]; then
  echo "FAIL: cli_analyze_robustness: $failures check(s) failed" >&2
  exit 1
fi
echo "PASS: cli_analyze_robustness"
