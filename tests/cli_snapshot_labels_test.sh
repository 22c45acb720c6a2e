#!/usr/bin/env bash
# End to end: every snapshot says where it came from, in FieldData String arrays that the
# project's readers and analyses pass over: PFSPH_VERSION (as `pfsph --version` gives it),
# CASE_NAME (the case's `name`, else its file name's stem, also after a restart from the run's
# case.toml) and CASE_FINGERPRINT (FNV-1a 64 of the case file's bytes, the run's case.toml:
# a snapshot copied away can be matched to its run). A restart's snapshots carry the same
# labels, so they stay the uninterrupted run's files byte for byte; interrupted_state.vtu
# carries them too.
#
# Usage (ctest does this): bash tests/cli_snapshot_labels_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-snapshot-labels "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
COMMON=(--threads 1 --quiet --set output.snapshot_every=0 --set output.checkpoint_every=0)

# (the case without its name: CASE_NAME is the file's stem)
grep -v '^name = "e2e-tiny"' "$CASE" > my-drop.toml
expect_rc 0 whole "$PFSPH" run my-drop.toml --out whole "${COMMON[@]}" --set time.max_steps=6
expect_rc 0 part "$PFSPH" run my-drop.toml --out part "${COMMON[@]}" --set time.max_steps=3
expect_rc 0 part-restart "$PFSPH" run --restart part --threads 1 --quiet --set time.max_steps=6
expect_rc 4 stopped "$PFSPH" run my-drop.toml --out stopped "${COMMON[@]}" --set time.end=0 --set time.max_steps=1000000 --max-wall-time 1
version=$("$PFSPH" --version | awk '{print $2}')

/usr/bin/python3 - "$version" <<'PY' || fail "the snapshots' labels"
import glob, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu

def fnv1a64(data):
    h = 0xcbf29ce484222325
    for c in data:
        h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"

want = {"PFSPH_VERSION": (sys.argv[1],), "CASE_NAME": ("my-drop",),
        "CASE_FINGERPRINT": (fnv1a64(open("my-drop.toml", "rb").read()),)}
files = sorted(glob.glob("*/snapshots/snap_*.vtu")) + glob.glob("stopped/interrupted_state.vtu")
if not any(f.startswith("part/") for f in files) or "stopped/interrupted_state.vtu" not in files:
    sys.exit(f"FAIL: the runs wrote {files}")
for f in files:
    n, t, s, arrays = read_vtu(f, lambda m: sys.exit("FAIL: " + m))
    got = {k: arrays.get(k) for k in want}
    if got != want: sys.exit(f"FAIL: {f}: labels {got}, expected {want}")
print(f"{len(files)} files carry {sorted(want)}")
PY
# (the restart's last snapshot is the uninterrupted run's, labels and all)
cmp -s whole/snapshots/snap_000001.vtu part/snapshots/snap_000002.vtu ||
  fail "part's restarted end snapshot differs from whole's"
# (a snapshot copied away is read as before by export and analyze)
cp whole/snapshots/snap_000001.vtu away.vtu
expect_rc 0 export "$PFSPH" export away.vtu --case my-drop.toml --out away.csv
expect_rc 0 analyze "$PFSPH" analyze droplet-pressure away.vtu --case my-drop.toml --json away.json

# (VTK's own reader, ParaView's, takes the labels as string arrays, where its Python module
# is installed (Debian's python3-vtk9; not needed otherwise, and CI does without it))
if /usr/bin/python3 -c "import vtk" 2> /dev/null; then
  /usr/bin/python3 - away.vtu <<'PY' || fail "VTK's reader did not read the labels"
import sys, vtk
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
g = r.GetOutput()
fd = g.GetFieldData()
labels = {fd.GetAbstractArray(i).GetName(): fd.GetAbstractArray(i) for i in range(fd.GetNumberOfArrays())}
assert g.GetNumberOfPoints() > 0 and g.GetPointData().GetArray("density") is not None
for k in ("PFSPH_VERSION", "CASE_NAME", "CASE_FINGERPRINT"):
    a = labels[k]
    assert a.GetClassName() == "vtkStringArray" and a.GetNumberOfValues() == 1, (k, a.GetClassName())
assert labels["CASE_NAME"].GetValue(0) == "my-drop", labels["CASE_NAME"].GetValue(0)
print("VTK", vtk.vtkVersion.GetVTKVersion(), "reads", sorted(labels))
PY
fi

echo "PASS"
