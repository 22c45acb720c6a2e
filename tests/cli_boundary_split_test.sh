#!/usr/bin/env bash
# End to end: series.csv splits water_boundary_in between the held-head (fixed_head) bodies,
# one column water_boundary_in.<body> each (docs/case-format.md, `fixed_head`), on a
# Richards-only column held at psi = -3 m below (it drains) and at a psi schedule from 0
# on top (it wets), tests/data/e2e-column-two-held.toml:
#  (a) the columns follow kSeriesColumns in file order; the top gives water, the bottom takes
#      it; at every row the shares add up to water_boundary_in (to round-off), and the
#      balance stays exact;
#  (b) a run restarted mid-way writes the uninterrupted run's series.csv byte for byte;
#  (c) on 2 ranks (slabs along z: each held body on its own rank) the shares match one
#      process's to 1e-5 (the ranks' heads differ from one process's at 1e-6 relative,
#      float pair positions from another origin) and add up to the total;
#  (d) a case without a held body has no such column.
#
# Usage (ctest does this): bash tests/cli_boundary_split_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-boundary-split "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
TWO="$SRC/tests/data/e2e-column-two-held.toml"
COMMON=(--quiet --set output.series_every=5 --set output.checkpoint_every=30)

step "(a) the split of water_boundary_in"
expect_rc 0 ref "$PFSPH" run "$TWO" --out ref --threads 2 "${COMMON[@]}"
/usr/bin/python3 - ref/series.csv <<'PY' || fail "(a) the per-body columns"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cols = list(rows[0].keys())
assert cols[-3:] == ["buffered_volume", "water_boundary_in.held-bottom", "water_boundary_in.held-top"], cols[-3:]
last = rows[-1]
top, bottom = float(last["water_boundary_in.held-top"]), float(last["water_boundary_in.held-bottom"])
assert top > 1e-7 and bottom < -1e-7, (top, bottom)
scale = max(abs(top), abs(bottom))
for r in rows:
    total = float(r["water_boundary_in"])
    parts = float(r["water_boundary_in.held-top"]) + float(r["water_boundary_in.held-bottom"])
    assert abs(total - parts) <= 1e-12 * scale, (r["step"], total, parts)
    assert abs(float(r["water_drift"])) < 1e-9, r["water_drift"]
print(f"top {top:.6g} m^3, bottom {bottom:.6g} m^3 over {len(rows)} rows")
PY

step "(a2) analyze infiltration names each body's share"
expect_rc 0 inf "$PFSPH" analyze infiltration ref --json inf.json
grep -q "^  body 'held-top': [0-9.e-]* m^3 ([0-9.e+-]* mm over the plan) (series.csv water_boundary_in.held-top)$" inf.out || fail "(a2) $(cat inf.out)"
grep -q "^  body 'held-bottom': -[0-9.e-]* m^3 (-[0-9.e+-]* mm over the plan) (series.csv water_boundary_in.held-bottom)$" inf.out || fail "(a2) $(cat inf.out)"
/usr/bin/python3 - inf.json ref/series.csv <<'PY' || fail "(a2) the JSON's shares"
import csv, json, sys
j = json.load(open(sys.argv[1]))["water_boundary_in_by_body"]
last = list(csv.DictReader(open(sys.argv[2])))[-1]
assert j == {b: float(last["water_boundary_in." + b]) for b in ("held-bottom", "held-top")}, j
PY

step "(b) restarted at step 40 against uninterrupted"
expect_rc 0 part "$PFSPH" run "$TWO" --out part --threads 2 "${COMMON[@]}" --set time.max_steps=40
# (the two held bodies listed the other way round in the run's case.toml: the checkpoint's
# particles carry their groups by place, so the restart refuses it, naming the body)
cp -r part swapped
/usr/bin/python3 - swapped/case.toml <<'PY' || fail "(b) swapping the held bodies"
import sys
text = open(sys.argv[1]).read()
blocks = text.split("[[body]]\n")
names = [b.split("\n", 1)[0] for b in blocks[1:]]
assert names == ['name = "held-bottom"', 'name = "column"', 'name = "held-top"'], names
open(sys.argv[1], "w").write("[[body]]\n".join([blocks[0], blocks[3], blocks[2], blocks[1].rstrip("\n") + "\n"]))
PY
expect_error swapped "swapped/case.toml" "'held.held-" "differs from the case that wrote the checkpoint" -- \
  "$PFSPH" run --restart swapped --threads 2 --quiet --set time.max_steps=0
expect_rc 0 part-restart "$PFSPH" run --restart part --threads 2 --quiet --set time.max_steps=0
cmp ref/series.csv part/series.csv || fail "(b) series.csv differs after the restart"

step "(c) 2 ranks against one process"
if command -v mpirun >/dev/null; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  expect_rc 0 ranks mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 \
    "$PFSPH" run "$TWO" --out ranks --threads 1 "${COMMON[@]}" --set run.decomposition_axis=z
  /usr/bin/python3 - ref/series.csv ranks/series.csv <<'PY' || fail "(c) 2 ranks"
import csv, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
assert len(a) == len(b), (len(a), len(b))
names = ["water_boundary_in", "water_boundary_in.held-bottom", "water_boundary_in.held-top"]
scale = max(abs(float(a[-1][n])) for n in names)
for x, y in zip(a, b):
    for n in names:
        assert abs(float(x[n]) - float(y[n])) <= 1e-5 * scale, (x["step"], n, x[n], y[n])
    assert abs(float(y[names[0]]) - float(y[names[1]]) - float(y[names[2]])) <= 1e-12 * scale, y["step"]
PY
else
  fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
fi

step "(d) no held body, no column"
expect_rc 0 free "$PFSPH" run "$SRC/tests/data/e2e-column.toml" --out free --threads 1 --quiet \
  --set body.held-bottom.fixed_head=false --set time.max_steps=5
! head -1 free/series.csv | grep -q "water_boundary_in\." || fail "(d) a free column has a per-body column"
echo "PASS"
