#!/usr/bin/env bash
# End to end: the messages of contact-angle and droplet-pressure found in a user walkthrough,
# on small generated snapshots and run directories (no simulation):
#  (1) contact-angle SNAPSHOT --surface-y far from the solids under the droplet (or far below it
#      without solids under it): a warning naming --surface-y, the droplet's lowest point and
#      the solids' top; none for the right plane or a wall beside the droplet; a droplet that
#      has not landed (180 deg, no base): a warning that it does not touch the surface;
#  (2) a plane above the droplet: "--surface-y 1 m lies above the droplet (its top ...)", with
#      no function or internal option names, no repeated surface y, no "pass --surface-y";
#  (3) contact-angle RUN failures where the plane is not the problem: a window without
#      snapshots (the run's time range), one before landing (none touches the surface), no fluid;
#  (4) the single-snapshot CSVs' columns in the order docs/analysis.md lists;
#  (5) droplet-pressure's virial sphere of fewer than 100 particles: a warning with the count;
#  (6) contact-angle's unreliable fit: a puddle 3 layers high whose fitted base (2.6 mm) is far
#      from its footprint (1 mm), and a droplet of R = 3 dx (6 outline particles), are warned
#      of (plane, figures, "a finer dx"), the 8-layer cap is not; footprint_radius_x/_z beside
#      base_radius_x/_z in the text and the JSON; over a run the summary counts them
#      (n_unreliable); a droplet resting on the plane whose fitted circles miss it (180 deg) is
#      "just touching down", not "does not touch the surface".
#
# Usage (ctest does this): bash tests/cli_analyze_droplet_messages_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-droplet-messages "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3
A() { "$PFSPH" analyze "$@"; }

# dx = 0.1 mm, h = 0.342 mm (3 h = 1.026 mm); a slab y in [-0.4, 0) mm in the snapshots (the
# surface at y = 0; as in cli_analyze_droplets_test.sh the case's one body is the droplet).
cat > case.toml <<'EOF'
[case]
name = "messages"
[domain]
lo = [-1.6e-3, -4.0e-4, -1.6e-3]
hi = [1.6e-3, 3.6e-3, 1.6e-3]
[particles]
dx = 1.0e-4
h = 3.42e-4
rho0 = 1000.0
[fluid]
c = 2.5
gamma = 7.0
mu = 1.296e-3
s_ff = 1.0e-5
[[material]]
name = "slab"
s_sf = 1.0e-5
[gravity]
g = [0.0, -9.81, 0.0]
[time]
end = 1.0e-3
[[body]]
name = "water"
kind = "fluid"
shape = "sphere"
center = [0.0, 1.5e-3, 0.0]
radius = 5.0e-4
EOF

cat > make.py <<'PY'
import json, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu
dx, lo, n = 1e-4, -1.6e-3, 32
site = lambda i: lo + (i + 0.5) * dx
slab = [(site(i), -4e-4 + (j + 0.5) * dx, site(k)) for i in range(n) for j in range(4) for k in range(n)]
def ball(cy, R):
    return [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for j in range(36) for k in range(n)
            if site(i) ** 2 + ((j + 0.5) * dx - cy) ** 2 + site(k) ** 2 < R ** 2]
cap = ball(0.0, 8e-4)                 # a hemisphere on the slab: 90 deg
above = ball(1.5e-3, 5e-4)            # a droplet 1 mm above the slab: not landed
big = ball(1.6e-3, 1.0e-3)            # a free droplet (R = 10 dx), for the virial sphere
wall = [(site(30), (j + 0.5) * dx, site(k)) for j in range(10) for k in range(n)]  # beside the cap
def snap(path, fluid, solid=slab, t=0.0):
    vtu(path, t, solid + fluid, [1] * len(solid) + [0] * len(fluid), mat=[0] * (len(solid) + len(fluid)))
snap("cap.vtu", cap)
snap("above.vtu", above)
snap("wall.vtu", cap, slab + wall)
snap("nosolid.vtu", above, [])
snap("dry.vtu", [])
snap("big.vtu", big, [])
puddle = [p for p in ball(0.0, 1.0e-3) if p[1] < 3e-4]   # 3 layers, radius 10 dx: a flat top
snap("puddle.vtu", puddle)
snap("small.vtu", ball(0.0, 3e-4))                         # R = 3 dx: 6 outline particles
snap("touch.vtu", ball(5.4e-4, 5e-4))                      # resting on the plane, circles above it

def write_run(out, frames, case=None, toml=None):
    os.makedirs(os.path.join(out, "snapshots"), exist_ok=True)
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
    for k, (t, pos, typ, vel) in enumerate(frames):
        name = f"snapshots/snap_{k:06d}.vtu"
        vtu(os.path.join(out, name), t, pos, typ, vel=vel, mat=[0] * len(pos))
        lines.append(f'<DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["</Collection>", "</VTKFile>", ""]
    open(os.path.join(out, "snapshots.pvd"), "w").write("\n".join(lines))
    if case is not None:
        json.dump({"status": "finished", "case": case}, open(os.path.join(out, "run.json"), "w"), indent=2)
    if toml is not None:
        open(os.path.join(out, "case.toml"), "w").write(toml)
def frame(t, fluid, solid=slab):
    return (t, solid + fluid, [1] * len(solid) + [0] * len(fluid), [(0.0, 0.0, 0.0)] * (len(solid) + len(fluid)))
toml = open("case.toml").read()
# contact-angle over a run: above the slab at 0 and 1 ms, landed (the cap) at 2 and 3 ms
write_run("landing", [frame(0.0, above), frame(1e-3, above), frame(2e-3, cap), frame(3e-3, cap)], toml=toml)
write_run("thinrun", [frame(0.0, cap), frame(1e-3, puddle), frame(2e-3, puddle)], toml=toml)
write_run("dryrun", [frame(0.0, []), frame(1e-3, [])], toml=toml)

PY
$PY make.py

step "(1) contact-angle SNAPSHOT: --surface-y far from the surface; a droplet not landed"
expect_rc 0 low A contact-angle cap.vtu --case case.toml --surface-y -1.0 --json low.json
err_has low "pfsph: warning: --surface-y -1 m lies 1 m below the top of the solids under the droplet (y = 0 m; the droplet's lowest point is at y = 5e-05 m), more than 3 h (0.001026 m)" \
  "the droplet does not touch the surface"
json_warning low.json "--surface-y -1 m lies 1 m below"
expect_rc 0 right A contact-angle cap.vtu --case case.toml --surface-y 0 --json right.json
no_warning right
expect_rc 0 near A contact-angle cap.vtu --case case.toml --surface-y -5e-4   # (within 3 h: no warning)
no_warning near
expect_rc 0 beside A contact-angle wall.vtu --case case.toml --surface-y 0   # (a wall beside it: not under it)
no_warning beside
expect_rc 0 nosolid A contact-angle nosolid.vtu --case case.toml --surface-y -1.0
err_has nosolid "--surface-y -1 m lies 1.001 m below the droplet's lowest point (y = 0.00105 m), more than 3 h (0.001026 m), and no solid lies under the droplet"
expect_rc 0 above A contact-angle above.vtu --case case.toml --json above.json
err_has above "pfsph: warning: the droplet does not touch the surface: theta 180 deg and no base (its lowest point at y = 0.00105 m lies 0.00105 m above the surface y = 0 m)"
err_lacks above "--surface-y"
json_warning above.json "the droplet does not touch the surface"

step "(2) a plane above the droplet"
expect_error high "pfsph: error: cap.vtu: --surface-y 1 m lies above the droplet (its top at y = 0.00075 m, its lowest point at y = 5e-05 m)" -- \
  A contact-angle cap.vtu --case case.toml --surface-y 1.0
err_lacks high measure_contact_angle surface_y min_height "pass --surface-y" "surface y = 1 m"
# (the default surface, raised by a wall higher than the droplet: then --surface-y is the advice)
expect_error walltop "pfsph: error: wall.vtu: the surface y = 0.001 m (the top of all solid particles' cells) lies above the droplet (its top at y = 0.00075 m" \
  "pass --surface-y Y for the surface the droplet sits on" -- A contact-angle wall.vtu --case case.toml
expect_error dry "pfsph: error: dry.vtu: no fluid particles (4096 solid particles): no droplet to measure" -- \
  A contact-angle dry.vtu --case case.toml
err_lacks dry "--surface-y"

step "(3) contact-angle RUN: a window without snapshots, before landing, no fluid"
expect_error late "pfsph: error: landing: the window (--from 1 s) holds no snapshot: the run's 4 snapshots span t = 0 .. 0.003 s" -- \
  A contact-angle landing --from 1
expect_error early "pfsph: error: landing: the droplet does not touch the surface (y = 0 m, the top of all solid particles' cells) in the window's 2 snapshots (t = 0 .. 0.001 s)" \
  "the last, at t = 0.001 s: its lowest point at y = 0.00105 m lies 0.00105 m above the surface y = 0 m" \
  "the run's 4 snapshots span t = 0 .. 0.003 s; a later --to takes the snapshots after landing" -- A contact-angle landing --to 1.5e-3
expect_error dryrun "pfsph: error: dryrun: no fluid particles in the window's 2 snapshots (t = 0 .. 0.001 s): no droplet to measure" -- \
  A contact-angle dryrun
expect_error highrun "landing: no snapshot in the window's 4 snapshots (t = 0 .. 0.003 s) gave a contact angle (4 without a fit); the last, at t = 0.003 s: --surface-y 1 m lies above the droplet" -- \
  A contact-angle landing --surface-y 1
for l in late early dryrun highrun; do err_lacks $l "pass --surface-y" measure_contact_angle; done
expect_rc 0 landed A contact-angle landing --json landed.json
$PY -c "import json, sys; j = json.load(open('landed.json')); sys.exit(0 if j['n_fitted'] == 2 and j['n_not_touching'] == 2 else 1)" ||
  fail "(3) the landing run: $(cat landed.out)"

step "(4) the single-snapshot CSVs: the documented column order"
expect_rc 0 ca-csv A contact-angle cap.vtu --case case.toml --csv ca.csv
expect_rc 0 dp-csv A droplet-pressure big.vtu --case case.toml --csv dp.csv --json dp.json
$PY - "$SRC/docs/analysis.md" <<'PY' || fail "(7) the CSV columns are not the documented ones: $(head -1 ca.csv) / $(head -1 dp.csv)"
import csv, re, sys
docs = open(sys.argv[1]).read()
for cmd, f in (("contact-angle", "ca.csv"), ("droplet-pressure", "dp.csv")):
    row = next(l for l in docs.splitlines() if l.startswith(f"| `{cmd}` |"))
    documented = re.findall(r"`([^`]+)`", row.split("|")[2])
    head = next(csv.reader(open(f)))
    assert head == documented, (cmd, head, documented)
PY

step "(5) droplet-pressure's small virial sphere"
expect_rc 0 dp-big A droplet-pressure big.vtu --case case.toml
no_warning dp-big
expect_rc 0 dp-small A droplet-pressure big.vtu --case case.toml --core-fraction 0.25 --json dp-small.json
err_has dp-small "pfsph: warning: the virial sphere (r_v = " "0.25 R_eq) holds " " particles, fewer than 100: P_virial (Eq. 4.15), a sum over them, is noisy"
json_warning dp-small.json "fewer than 100"

step "(6) contact-angle: an unreliable fit; the footprint; a droplet just touching down"
expect_rc 0 puddle A contact-angle puddle.vtu --case case.toml --json puddle.json
err_has puddle "pfsph: warning: the circle fit is unreliable: in the xy-plane the fitted circle's base radius 0.002" \
  "m and the fluid's footprint radius 0.001 m differ by" "more than max(2 dx, 20 %) = 0.0002 m" "in the zy-plane" \
  "the droplet is only 3 layers (dx) high (fewer than 5)" "use a finer dx or a larger droplet"
json_warning puddle.json "the circle fit is unreliable"
grep -qF "footprint radius: x 0.001 m, z 0.001 m" puddle.out || fail "(6) no footprint in the text: $(cat puddle.out)"
$PY -c "import json, sys; j = json.load(open('puddle.json')); sys.exit(0 if abs(j['footprint_radius_x'] - 1e-3) < 1e-12 and j['base_radius_x'] > 2e-3 else 1)" ||
  fail "(6) the puddle's footprint/base in the JSON: $(cat puddle.json)"
expect_rc 0 small A contact-angle small.vtu --case case.toml
err_has small "the xy-plane fit has only 6 outline particles (fewer than 12)" "the zy-plane fit has only 6"
expect_rc 0 right2 A contact-angle cap.vtu --case case.toml --json right2.json
no_warning right2
$PY -c "import json, sys; j = json.load(open('right2.json')); sys.exit(0 if abs(j['footprint_radius_x'] - 8e-4) < 1e-12 and abs(j['base_radius_x'] - 8e-4) < 1e-4 else 1)" ||
  fail "(6) the cap's footprint/base in the JSON: $(cat right2.json)"
expect_rc 0 thinrun A contact-angle thinrun --json thinrun.json --csv thinrun.csv
grep -qF "2 of the 3 fitted snapshots have an unreliable fit (kept in the mean)" thinrun.out || fail "(6) the run's summary: $(cat thinrun.out)"
err_has thinrun "pfsph: warning: 2 of the 3 snapshots in the mean have an unreliable fit (kept in the mean; the last, at t = 0.002 s: the circle fit is unreliable"
$PY -c "import json, sys; j = json.load(open('thinrun.json')); sys.exit(0 if j['n_unreliable'] == 2 and [r['unreliable'] for r in j['series']] == [False, True, True] else 1)" ||
  fail "(6) the run's JSON: $(cat thinrun.json)"
head -1 thinrun.csv | grep -qF "base_radius_x,base_radius_z,footprint_radius_x,footprint_radius_z,height" || fail "(6) the run's CSV: $(head -1 thinrun.csv)"
# (each row says whether its fit is unreliable: the CSV's column before touching, the text table's fit column)
$PY -c "import csv, sys; r = list(csv.DictReader(open('thinrun.csv'))); sys.exit(0 if list(csv.reader(open('thinrun.csv')))[0][-2:] == ['unreliable', 'touching'] and [x['unreliable'] for x in r] == ['0', '1', '1'] else 1)" ||
  fail "(6) the run's CSV column unreliable: $(cat thinrun.csv)"
grep -qE " fit$" thinrun.out || fail "(6) the run's table has no fit column: $(cat thinrun.out)"
[[ $(grep -cE "^ +[0-9.e+-]+ .* ok$" thinrun.out) -eq 1 && $(grep -cE "^ +[0-9.e+-]+ .* unreliable$" thinrun.out) -eq 2 ]] ||
  fail "(6) the run's table rows' fit marks: $(cat thinrun.out)"
expect_rc 0 touch A contact-angle touch.vtu --case case.toml --json touch.json
err_has touch "pfsph: warning: the circles fitted to the droplet's outline do not reach the surface (theta 180 deg): a droplet just touching down" \
  "it rests on the surface y = 0 m: 4 of its particles lie less than 1.5 dx above it"
err_lacks touch "does not touch"
json_warning touch.json "a droplet just touching down"

echo "PASS: cli_analyze_droplet_messages"
