#!/usr/bin/env bash
# End to end: a held head that varies in time (a fixed-head body's psi = { schedule = ... },
# docs/case-format.md) through `pfsph run` and `--restart`, on the richards-column case at a
# coarse spacing (4 400 particles, Richards-only):
#  (a) a run across the schedule's kinks restarted mid-way is byte-identical to an
#      uninterrupted one (checkpoint and series);
#  (b) a restart may change the schedule's points: the held heads follow the new one (the
#      column drains further), the balance stays exact, run.json echoes the new points;
#  (c) a restart may not give a schedule to a held body that had none, nor take one away:
#      exit 2, the body named, the run directory unchanged;
#  (d) `pfsph analyze head-profile` of a hydrostatic column: layer means psi = 0.3 m - z,
#      H uniform, the water table at z = 0.3 m.
#
# Usage (ctest does this): bash tests/cli_water_table_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-water-table "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
COLUMN="$SRC/validation/cases/richards-column.toml"
N=200  # steps of every run (about 16 s each)
M=90   # the first leg of a restarted run (not a multiple of the checkpoint interval)
S1='{ schedule = [[0.0, -0.5], [1000.0, 0.0], [3000.0, -1.0]] }'
S2='{ schedule = [[0.0, -0.5], [1000.0, 0.0], [1500.0, -2.0]] }'
COMMON=(--threads 2 --quiet --set particles.dx=0.05 --set particles.h=0.171
        --set 'domain.lo=[0.0, 0.0, -0.2]' --set 'body.held-bottom.lo=[0.0, 0.0, -0.2]'
        --set output.checkpoint_every=40 --set output.series_every=10 --set output.snapshot_every=1e9)

# last_column DIR NAME: NAME of the last row of DIR/series.csv.
last_column() {
  python3 -c "import csv,sys; print(list(csv.DictReader(open(sys.argv[1] + '/series.csv')))[-1][sys.argv[2]])" "$1" "$2"
}

step "(a) uninterrupted against restarted at step $M, held head following $S1"
expect_rc 0 ref "$PFSPH" run "$COLUMN" --out ref "${COMMON[@]}" --set "body.held-bottom.psi=$S1" --set time.max_steps=$N
expect_rc 0 part "$PFSPH" run "$COLUMN" --out part "${COMMON[@]}" --set "body.held-bottom.psi=$S1" --set time.max_steps=$M
expect_rc 0 part-restart "$PFSPH" run --restart part --threads 2 --quiet --set time.max_steps=$N
cmp ref/checkpoint.bin part/checkpoint.bin || fail "(a) checkpoint.bin at step $N differs after the restart"
cmp ref/series.csv part/series.csv || fail "(a) series.csv differs after the restart"
python3 - ref <<'PY' || fail "(a) the held head did not move the water as its schedule says"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
b = [float(r["water_boundary_in"]) for r in rows]
t = [float(r["time"]) for r in rows]
drift = max(abs(float(r["water_drift"])) for r in rows)
assert drift < 1e-9, drift
rise = max(v for v, tt in zip(b, t) if tt <= 1000.0)
assert rise > 0, rise                                  # the rising table fed the column
assert b[-1] < rise and t[-1] > 2000.0, (b[-1], rise, t[-1])  # the falling one drained it
PY

step "(b) a restart that changes the schedule's points to $S2"
expect_rc 0 part2 "$PFSPH" run "$COLUMN" --out part2 "${COMMON[@]}" --set "body.held-bottom.psi=$S1" --set time.max_steps=$M
expect_rc 0 part2-restart "$PFSPH" run --restart part2 --threads 2 --quiet --set time.max_steps=$N \
  --set "body.held-bottom.psi=$S2"
python3 - ref part2 <<'PY' || fail "(b) the changed schedule was not followed"
import csv, json, sys
ref, new = (list(csv.DictReader(open(d + "/series.csv"))) for d in sys.argv[1:3])
assert int(new[-1]["step"]) == int(ref[-1]["step"]), (new[-1]["step"], ref[-1]["step"])
assert max(abs(float(r["water_drift"])) for r in new) < 1e-9
# the lower, earlier-falling table drained more
assert float(new[-1]["water_boundary_in"]) < float(ref[-1]["water_boundary_in"]), (new[-1], ref[-1])
body = next(b for b in json.load(open(sys.argv[2] + "/run.json"))["case"]["body"] if b["name"] == "held-bottom")
assert body["psi_schedule"] == [[0.0, -0.5], [1000.0, 0.0], [1500.0, -2.0]], body
PY

step "(c) a restart may not add or remove a held head's schedule"
expect_rc 0 plain "$PFSPH" run "$COLUMN" --out plain "${COMMON[@]}" --set time.max_steps=$M
cp plain/run.json plain.runjson
expect_rc 2 add "$PFSPH" run --restart plain --threads 2 --quiet --set "body.held-bottom.psi=$S1"
grep -qF "'body.held-bottom' cannot change on a restart" add.err && grep -qF "which cannot be added to a constant psi nor taken away" add.err || fail "(c) adding a schedule: $(cat add.err)"
cmp -s plain.runjson plain/run.json || fail "(c) the refused restart changed plain/run.json"
expect_rc 2 remove "$PFSPH" run --restart part --threads 2 --quiet --set body.held-bottom.psi=-0.5
grep -qF "'body.held-bottom' cannot change on a restart" remove.err || fail "(c) removing a schedule: $(cat remove.err)"
# nor a porous parameter that says what the stored water means (theta_s), while K_s may change
MAT=$(python3 -c "import json; print(json.load(open('plain/run.json'))['case']['material'][0]['name'])")
expect_rc 2 theta-s "$PFSPH" run --restart plain --threads 2 --quiet --set "material.$MAT.theta_s=0.3"
grep -qF "'material.$MAT.theta_s' cannot change on a restart" theta-s.err || fail "(c) theta_s on a restart: $(cat theta-s.err)"

step "(d) analyze head-profile: a hydrostatic column (psi = 0.3 m - z, held bottom alike) at rest"
expect_rc 0 still "$PFSPH" run "$COLUMN" --out still "${COMMON[@]}" --set time.max_steps=5 --set output.snapshot_every=1 \
  --set body.column.psi=0.3 --set 'body.column.psi_gradient=[0.0, 0.0, -1.0]' \
  --set body.held-bottom.psi=0.3 --set 'body.held-bottom.psi_gradient=[0.0, 0.0, -1.0]'
expect_rc 0 profile "$PFSPH" analyze head-profile still --csv profile.csv --json profile.json
grep -q "elevation e along +z" profile.out || fail "(d) the up axis is not +z (against gravity): $(cat profile.out)"
python3 - <<'PY' || fail "(d) the head profile of the hydrostatic column is wrong: $(cat profile.out)"
import csv, json
j = json.load(open("profile.json"))
assert j["up_axis"] == "+z" and len(j["snapshots"]) >= 2, (j["up_axis"], len(j["snapshots"]))
for s in j["snapshots"]:
    assert abs(s["water_table"] - 0.3) < 1e-5, s["water_table"]       # psi = 0 at z = 0.3 m
    layers = s["layers"]
    assert len(layers) == 44 and all(l["n"] == 100 for l in layers), len(layers)  # 40 free + 4 held
    assert max(abs(l["head_mean"] - 0.3) for l in layers) < 1e-5      # H = psi + z uniform
    assert max(abs(l["psi_mean"] - (0.3 - l["elevation"])) for l in layers) < 1e-5
rows = list(csv.DictReader(open("profile.csv")))
assert len(rows) == 44 * len(j["snapshots"]), len(rows)
PY
expect_rc 2 profile-none "$PFSPH" analyze head-profile still --axis w
grep -q "error" profile-none.err || fail "(d) a bad --axis: $(cat profile-none.err)"

step "(e) Richards-only steps land on the snapshot times: every snapshot is at a multiple of snapshot_every"
expect_rc 0 snaps "$PFSPH" run "$COLUMN" --out snaps "${COMMON[@]}" --set time.max_steps=0 --set time.end=700 \
  --set output.snapshot_every=100
python3 - <<'PY' || fail "(e) snapshot times off the requested ones"
import xml.etree.ElementTree as ET
times = [float(d.get("timestep")) for d in ET.parse("snaps/snapshots.pvd").getroot().iter("DataSet")]
assert len(times) == 8, times                                  # t = 0, 100, ..., 700 s
for k, t in enumerate(times):
    assert abs(t - 100.0 * k) < 1e-9 * 700, times
PY

echo "PASS: a held head's schedule through run and restart; the head profile; snapshot times"
