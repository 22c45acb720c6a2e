#!/usr/bin/env bash
# End to end: fixes from a second user walkthrough of `pfsph analyze`:
#  (a) contact-angle RUN_DIR of an inflow-fed run with output.solids_every_snapshot = false
#      takes the surface from snapshot 0, which holds the solids but no fluid yet (it skipped
#      that snapshot for its lack of fluid and then found no solids in the later ones), and
#      droplet-pressure RUN_DIR leaves that snapshot out (it had stopped at it);
#  (b) a 0 where it is no value but stood for the default is refused like a negative one:
#      front --link 0 (it measured with 1.5 dx) and roughness --dx 0 (the smallest gap);
#  (c) an empty file option (--json '', --csv '', --tips-csv '', --case '', ...) of every
#      analyze command is refused naming it, "expected a non-empty path" (--json '' exited 0
#      and wrote nothing); an empty --direction, --axis or --type (they took the default).
#
# Usage (ctest does this): bash tests/cli_analyze_walkthrough2_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-walkthrough2 "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3

step "(a) contact-angle over an inflow-fed run: the surface from the first snapshot's solids"
# A flat floor (576 solid particles) and no fluid body: a source above it drips water onto it
# (about 160 particles by 2 ms); 8 ms, 5 snapshots, about a second.
cat > pour.toml <<'EOF'
[case]
name = "pour"
description = "water poured onto a flat floor: the first snapshot holds the solids and no fluid"

[domain]
lo = [0.0, -8.0e-4, 0.0]
hi = [2.4e-3, 2.0e-3, 2.4e-3]
periodic = [true, false, true]

[particles]
dx = 2.0e-4
h = 6.84e-4
rho0 = 1000.0

[fluid]
c = 2.5
gamma = 7.0
mu = 1.296e-3
s_ff = 1.0e-5

[[material]]
name = "floor"
s_sf = 1.0e-5

[gravity]
g = [0.0, -9.81, 0.0]

[time]
end = 8.0e-3
dt = "auto"

[output]
snapshot_every = 2.0e-3
solids_every_snapshot = false

[[body]]
name = "floor"
kind = "solid"
shape = "box"
material = "floor"
lo = [0.0, -8.0e-4, 0.0]
hi = [2.4e-3, 0.0, 2.4e-3]

[[inflow]]
name = "drip"
lo = [8.0e-4, 1.0e-3, 8.0e-4]
hi = [1.6e-3, 1.6e-3, 1.6e-3]
Q = 6.4e-7
end = 2.0e-3
velocity = [0.0, -0.5, 0.0]
EOF
expect_rc 0 pour "$PFSPH" run pour.toml --out r --threads 2 --quiet
# (the set-up: snapshot 0 holds only the floor, the later ones only fluid)
$PY - <<'PY' || fail "(a) the run's snapshots are not as the test needs them"
import os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu
def fail(m): raise SystemExit(m)
for k in range(5):
    n, t, step, arr = read_vtu(f"r/snapshots/snap_{k:06d}.vtu", fail)
    solids = sum(1 for v in arr["type"] if v != 0)
    assert (solids, n - solids > 0) == ((576, False) if k == 0 else (0, True)), (k, solids, n)
PY
expect_rc 0 ca "$PFSPH" analyze contact-angle r --json ca.json
grep -q "no solid particles" ca.err && fail "(a) $(cat ca.err)"
$PY - <<'PY' || fail "(a) contact-angle over the run: $(cat ca.json)"
import json
j = json.load(open("ca.json"))
assert j["surface_y"] == 0, j["surface_y"]  # the top of the floor's cells
assert j["n_without_fit"] == 1 and j["n_fitted"] >= 1, j  # snapshot 0: no fluid
PY
# (droplet-pressure over the run leaves out the snapshot without a droplet, as contact-angle does)
expect_rc 0 dp "$PFSPH" analyze droplet-pressure r --json dp.json
grep -q "left out: 1 snapshot without a droplet of at least 10 fluid particles" dp.out || fail "(a) $(cat dp.out dp.err)"
$PY -c "import json; j = json.load(open('dp.json')); assert j['n_without_droplet'] == 1 and j['n_snapshots'] == 4, j" ||
  fail "(a) droplet-pressure over the run: $(cat dp.json)"
expect_error dp-none "no snapshot of the 1 in the window holds a droplet" -- \
  "$PFSPH" analyze droplet-pressure r --to 1e-3

step "(b) front --link 0 and roughness --dx 0 refused as --link -1 is"
"$PFSPH" export pour.toml --out floor.csv > /dev/null || fail "(b) export exited $?"
for v in 0 -1; do
  expect_error link$v "--link: expected a number > 0, got $v" -- "$PFSPH" analyze front r --link $v
  expect_error dx$v "--dx: expected a number > 0, got $v" -- "$PFSPH" analyze roughness floor.csv --dx $v
done
expect_error link-nan "--link: expected a number, got 'nan'" -- "$PFSPH" analyze front r --link nan
expect_rc 0 link-given "$PFSPH" analyze front r --link 3e-4 --no-plane --json front.json
$PY -c "import json; l = json.load(open('front.json'))['link']; assert l == 3e-4, l" || fail "(b) --link 3e-4 not used"

step "(c) empty values refused"
# Every analyze command and every file option its --help lists (a new one is covered too).
cmds=$("$PFSPH" analyze --help | sed -n '/^Subcommands:/,$p' | awk 'NR > 1 { print $1 }')
[[ $(wc -w <<< "$cmds") -ge 8 ]] || fail "(c) analyze --help lists: $cmds"
n=0
for cmd in $cmds; do
  for opt in $("$PFSPH" analyze "$cmd" --help | grep -oE -- '--[a-z-]*(csv|json)\b|--case\b' | sort -u); do
    expect_error "empty$n" "pfsph: error: $opt: expected a non-empty path" -- "$PFSPH" analyze "$cmd" r "$opt" ''
    [[ ! -s empty$n.out ]] || fail "(c) $cmd $opt '': it ran: $(cat empty$n.out)"
    n=$((n + 1))
  done
done
[[ $n -ge 20 ]] || fail "(c) only $n file options found"
expect_error dir "--direction: expected a non-empty value" -- "$PFSPH" analyze sliding r --direction ''
expect_error type "--type: expected a non-empty value" -- "$PFSPH" analyze roughness floor.csv --type ''
expect_error inf-axis "--axis: expected a non-empty value" -- "$PFSPH" analyze infiltration r --axis ''
expect_error hp-axis "--axis: expected a non-empty value" -- "$PFSPH" analyze head-profile r --axis ''

echo "PASS cli_analyze_walkthrough2"
