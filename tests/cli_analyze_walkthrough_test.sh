#!/usr/bin/env bash
# End to end: fixes from a user walkthrough of `pfsph analyze` (and of `run` and `check`):
#  (a) a path that does not exist: a message naming it and what was expected, exit 2, for
#      every analyze command, run, run --restart, check and export (not CLI11's "run: Path
#      does not exist");
#  (b) a surface at the lattice's 0 (a sum of offsets: 8.8e-20) is printed and written as 0
#      by infiltration and contact-angle (the first 3 ms of a droplet on a sandstone block);
#      infiltration's level counts the water over the plan only, the rest warned of, and
#      particles that escaped through a closed side are warned of (eta counts them retained);
#  on a Richards-only column over a held-head (fixed_head) bottom (864 particles, 20 s):
#  (c) infiltration's and head-profile's --axis against (head-profile: along) or across the
#      run's gravity: a warning naming --axis and g, on stderr and in the JSON's `warning`;
#      none for the default or a right --axis;
#  (d) --at outside the run's times by more than half an interval: exit 2 naming --at and the
#      range (head-profile: the snapshots, infiltration: series.csv's rows); within it:
#      accepted; two head-profile --at times picking one snapshot: listed once, a warning;
#  (e) infiltration reports the water the held-head boundary supplied (series.csv's
#      water_boundary_in) in its text, --series-csv and --json; a run without one does not.
#
# Usage (ctest does this): bash tests/cli_analyze_walkthrough_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-walkthrough "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3
jkey() { $PY -c "import json, sys; print(json.load(open(sys.argv[1])).get(sys.argv[2]))" "$1" "$2"; }

step "(a) a missing path names itself and what was expected"
RUNDIR="(expected a run directory holding snapshots.pvd, or its snapshots.pvd)"
for cmd in front sliding infiltration head-profile; do
  expect_error "missing-$cmd" "pfsph: error: no/such: no such file or directory $RUNDIR" -- "$PFSPH" analyze $cmd no/such
done
expect_error missing-ca "pfsph: error: no/such: no such file or directory (expected a snapshot .vtu, or a run directory" -- \
  "$PFSPH" analyze contact-angle no/such
expect_error missing-dp "pfsph: error: no/such.vtu: no such file or directory (expected a snapshot .vtu, or a run directory holding snapshots.pvd, or its snapshots.pvd)" -- \
  "$PFSPH" analyze droplet-pressure no/such.vtu
mkdir adir && : > afile.toml
expect_error dir-dp "pfsph: error: adir: no snapshots.pvd (give a run directory or a .pvd file)" -- "$PFSPH" analyze droplet-pressure adir
expect_error missing-vb "pfsph: error: no/such.vtu: no such file (expected a snapshot .vtu)" -- \
  "$PFSPH" analyze velocity-bands no/such.vtu --plane 0 --edges 0,1e-3
expect_error missing-ro "pfsph: error: no/such.csv: no such file (expected a particle file" -- \
  "$PFSPH" analyze roughness no/such.csv
expect_error missing-run "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" run no/such.toml --quiet
expect_error missing-check "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" check no/such.toml
expect_error dir-check "pfsph: error: adir: is a directory (expected a case file (TOML))" -- "$PFSPH" check adir
expect_error missing-export "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" export no/such.toml --out x.csv
expect_error missing-restart "pfsph: error: --restart no/such: no such directory (expected the output directory of an earlier run)" -- \
  "$PFSPH" run --restart no/such --quiet
expect_error file-restart "pfsph: error: --restart afile.toml: not a directory" -- "$PFSPH" run --restart afile.toml --quiet
! grep -q "Path does not exist\|File does not exist\|Directory does not exist" ./*.err || fail "(a) a CLI11 message is left"

step "(b) a surface at the lattice's 0 is 0"
# (the block's top particles at -0.6e-3 + 5.5 dx: top + dx/2 = 8.8e-20 in floating point)
cat > drop.toml <<'EOF'
[case]
name = "drop-on-sandstone"
[domain]
lo = [-1.5e-3, -0.6e-3, -1.5e-3]
hi = [1.5e-3, 1.8e-3, 1.5e-3]
escape = "remove"
[particles]
dx = 1.0e-4
h_factor = 3.42
[fluid]
c = 3.5
gamma = 7.0
s_ff = 7.0e-6
[[material]]
name = "sandstone"
porous = true
theta_s = 0.186
theta_r = 0.0
K_s = 6.39e-6
S_s = 3.09e-6
vg_alpha = 1.0
vg_n = 2.0
[gravity]
g = [0.0, -9.81, 0.0]
[time]
end = 0.003
[physics]
richards_every = "auto"
[output]
snapshot_every = 0.0015
series_every = 50
[[body]]
name = "block"
kind = "solid"
material = "sandstone"
lo = [-1.5e-3, -0.6e-3, -1.5e-3]
hi = [1.5e-3, 0.0, 1.5e-3]
psi = -3.8
[[body]]
name = "drop"
kind = "fluid"
shape = "sphere"
center = [0.0, 0.7e-3, 0.0]
radius = 0.6e-3
EOF
expect_rc 0 drop "$PFSPH" run drop.toml --out drop --threads 1 --quiet
expect_rc 0 inf-drop "$PFSPH" analyze infiltration drop --json inf-drop.json
grep -q "surface at y = 0 m;" inf-drop.out || fail "(b) infiltration's surface: $(cat inf-drop.out)"
grep -q '"surface": 0.0' inf-drop.json || fail "(b) inf-drop.json's surface: $(grep surface inf-drop.json)"
# (a plan smaller than the droplet: the water beside it is not in the level, and is warned of)
expect_rc 0 inf-plan "$PFSPH" analyze infiltration drop --lateral-lo -2e-4 -2e-4 --lateral-hi 2e-4 2e-4 --json inf-plan.json
grep -q "warning: fluid above the surface lies beside the plan (at most .* m^3, at t = .* s, against .* m^3 over it): the level counts the water over the plan only" inf-plan.err ||
  fail "(b) no warning of the water beside the plan: $(cat inf-plan.err)"
python3 - <<'PY' || fail "(b) inf-plan.json: the level is not the water over the plan"
import json
j = json.load(open("inf-plan.json"))
for s in j["snapshots"]:
    assert s["water_above_outside"] > 0, s
    assert abs(s["level"] - s["water_above"] / (4e-4 * 4e-4)) <= 1e-9 * s["level"], s
    assert s["water_above"] + s["water_above_outside"] <= s["water_fluid"] * (1 + 1e-12), s
full = json.load(open("inf-drop.json"))
for a, b in zip(j["snapshots"], full["snapshots"]):
    assert abs(a["water_above"] + a["water_above_outside"] - b["water_above"]) <= 1e-12 * b["water_above"], (a, b)
    assert b["water_above_outside"] == 0, b
PY
# (particles removed through a closed side: eta counts them as retained, and says so)
cp -r drop escaped
python3 - <<'PY'
import csv
rows = list(csv.reader(open("escaped/series.csv")))
k = rows[0].index("escaped")
rows[-1][k] = "3"
csv.writer(open("escaped/series.csv", "w", newline="")).writerows(rows)
PY
expect_rc 0 inf-escaped "$PFSPH" analyze infiltration escaped --no-snapshots
grep -q "warning: 3 fluid particles (3e-12 m^3) left the domain through a closed side by t = .* s and were removed (domain.escape = \"remove\"; series.csv escaped): eta counts them as retained, not as outflow" inf-escaped.err ||
  fail "(b) no warning of the escaped particles: $(cat inf-escaped.err)"
LAST=$(ls drop/snapshots/*.vtu | tail -1)
expect_rc 0 ca-drop "$PFSPH" analyze contact-angle "$LAST" --json ca-drop.json
grep -q "^surface y: 0 m$" ca-drop.out || fail "(b) contact-angle's surface: $(cat ca-drop.out)"
grep -q '"surface_y": 0.0' ca-drop.json || fail "(b) ca-drop.json's surface_y: $(grep surface ca-drop.json)"
expect_rc 0 ca-run "$PFSPH" analyze contact-angle drop
grep -q "^surface y: 0 m;" ca-run.out || fail "(b) contact-angle over the run: $(cat ca-run.out)"

cp "$SRC/tests/data/e2e-column.toml" column.toml
expect_rc 0 col "$PFSPH" run column.toml --out col --threads 1 --quiet

step "(c) --axis against or across gravity"
expect_rc 0 inf-default "$PFSPH" analyze infiltration col --json inf-default.json
no_warning inf-default
[[ $(jkey inf-default.json warning) == None ]] || fail "(c) a warning for the default axis"
expect_rc 0 inf-right "$PFSPH" analyze infiltration col --axis -z
no_warning inf-right
expect_rc 0 inf-up "$PFSPH" analyze infiltration col --axis +z --json inf-up.json
grep -qF "pfsph: warning: --axis +z: points against the run's gravity (0, 0, -9.81), expected the depth axis into the matrix, along gravity (-z, the default)" \
  inf-up.err || fail "(c) infiltration --axis +z: $(cat inf-up.err)"
[[ $(jkey inf-up.json warning) == "--axis +z: points against"* ]] || fail "(c) inf-up.json: no warning"
expect_rc 0 inf-across "$PFSPH" analyze infiltration col --axis x
grep -qF "pfsph: warning: --axis x: perpendicular to the run's gravity (0, 0, -9.81)" inf-across.err ||
  fail "(c) infiltration --axis x: $(cat inf-across.err)"
expect_rc 0 hp-default "$PFSPH" analyze head-profile col
no_warning hp-default
expect_rc 0 hp-right "$PFSPH" analyze head-profile col --axis +z
no_warning hp-right
expect_rc 0 hp-down "$PFSPH" analyze head-profile col --axis -z --json hp-down.json
grep -qF "pfsph: warning: --axis -z: points along the run's gravity (0, 0, -9.81), expected the up direction, against gravity (+z, the default)" \
  hp-down.err || fail "(c) head-profile --axis -z: $(cat hp-down.err)"
[[ $(jkey hp-down.json warning) == "--axis -z: points along"* ]] || fail "(c) hp-down.json: no warning"
expect_rc 0 hp-across "$PFSPH" analyze head-profile col --axis -y
grep -qF "pfsph: warning: --axis -y: perpendicular to the run's gravity (0, 0, -9.81)" hp-across.err ||
  fail "(c) head-profile --axis -y: $(cat hp-across.err)"

step "(d) --at and the run's time range"
# snapshots at 0, 5, ..., 20 s: up to 2.5 s beyond either end picks the end one
expect_error hp-late "--at 23: outside the run's time range: the snapshots of col/snapshots.pvd run from 0 to 20 s" -- \
  "$PFSPH" analyze head-profile col --at 5 23
expect_error hp-early "--at -3: outside the run's time range" "more than half an interval before the first" -- \
  "$PFSPH" analyze head-profile col --at -3
expect_rc 0 hp-edge "$PFSPH" analyze head-profile col --at -2 22 --json hp-edge.json
no_warning hp-edge
$PY -c "import json; t = [s['time'] for s in json.load(open('hp-edge.json'))['snapshots']]; assert t == [0, 20], t" ||
  fail "(d) --at -2 22: $(cat hp-edge.out)"
expect_rc 0 hp-twice "$PFSPH" analyze head-profile col --at 20 21 10 --json hp-twice.json
grep -qF "pfsph: warning: --at 20 and --at 21 pick the same snapshot, col/snapshots/" hp-twice.err ||
  fail "(d) no warning for a snapshot picked twice: $(cat hp-twice.err)"
$PY -c "import json; t = [s['time'] for s in json.load(open('hp-twice.json'))['snapshots']]; assert t == [20, 10], t" ||
  fail "(d) --at 20 21 10: $(cat hp-twice.out)"
[[ $(grep -c "^ *20 " hp-twice.out) -eq 1 ]] || fail "(d) the snapshot at 20 s printed more than once: $(cat hp-twice.out)"
# infiltration's --at interpolates eta between series.csv's rows (every 10 steps): one beyond them is refused
expect_error inf-late "--at 25: outside the run's time range: the rows of col/series.csv run from 0 to 20" -- \
  "$PFSPH" analyze infiltration col --at 25
expect_rc 0 inf-at "$PFSPH" analyze infiltration col --at 10
grep -q "^eta at t = 10 s: " inf-at.out || fail "(d) infiltration --at 10: $(cat inf-at.out)"

step "(e) the water the held-head boundary supplied"
expect_rc 0 dry "$PFSPH" run column.toml --out dry --threads 1 --quiet --set body.held-bottom.fixed_head=false
expect_rc 0 inf-held "$PFSPH" analyze infiltration col --series-csv held.csv --json held.json
grep -q "^held-head (fixed_head) or free-drainage boundary: water in [0-9.e-]* m^3 ([0-9.e+-]* mm over the plan) up to t = 20 s (series.csv water_boundary_in" \
  inf-held.out || fail "(e) no held-head line: $(cat inf-held.out)"
$PY - <<'PY' || fail "(e) water_boundary_in not carried on"
import csv, json
run = list(csv.DictReader(open("col/series.csv")))
out = list(csv.DictReader(open("held.csv")))
assert len(out) == len(run) and "water_boundary_in" in out[0], list(out[0])
assert all(float(a["water_boundary_in"]) == float(b["water_boundary_in"]) for a, b in zip(out, run))
last = float(run[-1]["water_boundary_in"])
assert last > 0, last                                  # the wet bottom fed the dry column
assert json.load(open("held.json"))["water_boundary_in"] == last
# The held bottom (4 of the column's 54 layers) is not the matrix infiltrated: the snapshots mark
# it (head_fixed) and the table leaves it out; without the hold the same particles count.
held, dry = json.load(open("held.json"))["snapshots"][0], None
assert held["n_porous"] == 4 * 4 * 50, held["n_porous"]
PY
expect_rc 0 inf-dry "$PFSPH" analyze infiltration dry --series-csv dry.csv --json dry.json
! grep -q "held-head" inf-dry.out || fail "(e) a held-head line without a held boundary: $(cat inf-dry.out)"
! head -1 dry.csv | grep -q water_boundary_in || fail "(e) dry.csv has water_boundary_in"
[[ $(jkey dry.json water_boundary_in) == None ]] || fail "(e) dry.json has water_boundary_in"
$PY -c "import json; n = json.load(open('dry.json'))['snapshots'][0]['n_porous']; assert n == 4 * 4 * 54, n" ||
  fail "(e) without the hold every porous particle counts"

echo "cli-analyze-walkthrough: ok"
