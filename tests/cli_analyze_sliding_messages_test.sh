#!/usr/bin/env bash
# End to end: the messages of `pfsph analyze sliding` found in a user walkthrough, on small
# generated run directories (a rigid block sliding along +x on a horizontal floor; no simulation):
#  (1) no gravity / gravity normal to the surface: the error says which, naming run.json (not
#      "gravity is zero or normal to the surface"); a run without fluid: says so; --direction on
#      g = 0: a warning that Bo = 0 (and alpha = 0 with --g but no gravity);
#  (2) an uphill --direction (e . g < 0) is refused, naming --direction, gravity and the downhill
#      direction; one off the surface (along its normal) or across gravity is warned about;
#  (3) an accelerating slide: "not steady", judged by dv/dt against g sin(alpha) whatever the
#      window (a later --from once gave "steady velocity"), advising a longer run, not a later
#      --from; a droplet that slides, then comes to rest: pinned, not "steady velocity";
#  (4) too few snapshots in the window: no "[-inf, inf]", the run's time range;
#  (5) a falling droplet (no fluid particle within h of the floor's solids): its snapshots are
#      left out of the window with a warning;
#  (6) unit slips: --sigma in mN/m, --mu in mPa s, --alpha off the run's gravity;
#  (7) the Example of docs/case-format.md: its droplet starts on the incline (within h).
#
# Usage (ctest does this): bash tests/cli_analyze_sliding_messages_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-sliding-messages "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3
A() { "$PFSPH" analyze "$@"; }
num() { $PY -c "import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

cat > make.py <<'PY'
import json, math, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu
def write_run(out, frames, case):
    os.makedirs(os.path.join(out, "snapshots"), exist_ok=True)
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
    for k, (t, pos, typ, vel) in enumerate(frames):
        name = f"snapshots/snap_{k:06d}.vtu"
        vtu(os.path.join(out, name), t, pos, typ, vel=vel, mat=[0] * len(pos))
        lines.append(f'<DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
    lines += ["</Collection>", "</VTKFile>", ""]
    open(os.path.join(out, "snapshots.pvd"), "w").write("\n".join(lines))
    json.dump({"status": "finished", "case": case}, open(os.path.join(out, "run.json"), "w"), indent=2)
# sliding: a 10 x 6 x 8 block moving along +x at 0.02 m/s (or accelerating), on a horizontal floor
block = [(i * 1e-4, j * 1e-4 + 5e-5, k * 1e-4) for i in range(10) for j in range(6) for k in range(8)]
def slide(t, v=0.02, a=0.0):
    x, u = v * t + 0.5 * a * t * t, v + a * t
    pos = [(p[0] + x, p[1], p[2]) for p in block]
    return (t, pos, [0] * len(pos), [(u, 0.0, 0.0)] * len(pos))
def scase(g):
    return {"particles": {"dx": 1e-4, "h": 3.4e-4, "rho0": 1000.0}, "fluid": {"mu": 1.0e-3}, "gravity": {"g": g},
            "body": [{"name": "floor", "kind": "solid", "shape": "surface",
                      "surface": {"type": "flat", "inclination_deg": 0.0}}]}
a = math.radians(30)
tilted = [9.81 * math.sin(a), -9.81 * math.cos(a), 0.0]
times = [1e-3 * k for k in range(6)]
write_run("g0", [slide(t) for t in times], scase([0.0, 0.0, 0.0]))
write_run("flat", [slide(t) for t in times], scase([0.0, -9.81, 0.0]))
write_run("tilted", [slide(t) for t in times], scase(tilted))
write_run("accel", [slide(t, v=0.0, a=20.0) for t in times], scase(tilted))
write_run("pinned", [slide(t, v=1e-3) for t in times], scase(tilted))  # 5e-6 m in 5 ms: a twentieth of dx
write_run("nofluid", [(t, [(0.0, -5e-5, 0.0)], [1], [(0.0, 0.0, 0.0)]) for t in times], scase(tilted))
# with the floor's solid particles (one layer at y = -dx/2 under the block's path: the block's
# lowest layer 1 dx above them, within h = 3.4 dx)
floor = [((i + 0.5) * 1e-4 - 1e-3, -5e-5, (k + 0.5) * 1e-4 - 2e-4) for i in range(60) for k in range(12)]
def on_floor(frame, lift=0.0):
    t, pos, typ, vel = frame
    return (t, [(p[0], p[1] + lift, p[2]) for p in pos] + floor, typ + [1] * len(floor),
            vel + [(0.0, 0.0, 0.0)] * len(floor))
def moving(v, t_end, every):
    """The block moving along +x at v(t) (x its integral), snapshots every `every` s."""
    frames, x, k = [], 0.0, 0
    while every * k <= t_end + 1e-12:
        t = every * k
        if k:
            for i in range(200):
                a = t - every + i * every / 200
                x += 0.5 * every / 200 * (v(a) + v(a + every / 200))
        frames.append((t, [(p[0] + x, p[1], p[2]) for p in block], [0] * len(block), [(v(t), 0.0, 0.0)] * len(block)))
        k += 1
    return frames
# the walkthrough's droplet-sliding run at 30 deg: v = g sin(a) tau (1 - exp(-t/tau)), tau = 45 ms
relax = lambda t: 4.905 * 45e-3 * (1 - math.exp(-t / 45e-3))
write_run("relax", [on_floor(f) for f in moving(relax, 10e-3, 0.5e-3)], scase(tilted))
# speeds up to 13 ms, then stops by 16 ms (a droplet that fell onto the incline, landed and
# pinned): over 0-20 ms drift_rel is -0.18, which the old test (|drift_rel| > 0.3) called steady
stop = lambda t: 0.03 * t / 13e-3 if t < 13e-3 else max(0.0, 0.03 - 0.03 * (t - 13e-3) / 3e-3)
write_run("stop", [on_floor(f) for f in moving(stop, 20e-3, 1e-3)], scase(tilted))
# falls (1 mm above the floor at 0-2 ms, beyond h), then slides at 0.02 m/s from 3 ms on
fall = [on_floor(f, lift=1e-3 if f[0] < 2.5e-3 else 0.0)
        for f in moving(lambda t: 4.905 * t if t < 2.5e-3 else 0.02, 9e-3, 1e-3)]
write_run("fall", fall, scase(tilted))
PY
$PY make.py

step "(1) sliding without gravity, with gravity normal to the surface, without fluid"
expect_error g0 "pfsph: error: g0: cannot infer the downhill direction: gravity is zero in g0/run.json; pass --direction" -- A sliding g0
expect_error normal "pfsph: error: flat: cannot infer the downhill direction: gravity (0, -9.81, 0) m/s^2 in flat/run.json is normal to the surface of body 'floor'" -- \
  A sliding flat
expect_error nofluid "pfsph: error: nofluid: no fluid particles in any snapshot (the run's 6 snapshots span t = 0 .. 0.005 s): no droplet to follow" -- \
  A sliding nofluid
err_lacks g0 "zero or normal"
err_lacks nofluid "downhill"
expect_rc 0 g0dir A sliding g0 --direction x --json g0dir.json
err_has g0dir "pfsph: warning: g = 0 (gravity is zero in g0/run.json): Bo = rho g V^(2/3)/sigma and Bo sin(alpha) are 0"
json_warning g0dir.json "g = 0 (gravity is zero in g0/run.json)"
expect_rc 0 g0g A sliding g0 --direction x --g 9.81
err_has g0g "alpha = 0: gravity is zero in g0/run.json"

step "(2) sliding --direction uphill or off the surface"
expect_error uphill "pfsph: error: --direction -x: the direction (-1, 0, 0) points uphill under gravity (4.905, -8.49571, 0) m/s^2 in tilted/run.json" \
  "alpha would be -30 deg, and --alpha takes 0 to 90" "downhill along body 'floor' is (1, 0, 0)" -- A sliding tilted --direction -x
expect_error up "points uphill" -- A sliding tilted --direction y
expect_rc 0 into A sliding tilted --direction -y
err_has into "--direction -y: the direction (0, -1, 0) leaves the surface of body 'floor' (inclination_deg = 0, normal (0, 1, 0)) at 90 deg"
expect_rc 0 down A sliding tilted --direction x --json down.json
no_warning down
expect_rc 0 inferred A sliding tilted --json inferred.json
no_warning inferred
grep -q "alpha = 30 deg" inferred.out || fail "(5) inferred alpha: $(cat inferred.out)"
expect_rc 0 across A sliding flat --direction x
err_has across "--direction x: the direction (1, 0, 0) lies across gravity (0, -9.81, 0) m/s^2 in flat/run.json (e . g = 0): alpha = 0"

step "(3) an unsteady slide"
expect_rc 0 accel A sliding accel --json accel.json
err_has accel "pfsph: warning: the slide is not steady over the window t = 0 .. 0.005 s: the droplet is still accelerating" \
  "dv/dt = 20 m/s^2 = 4.08 g sin(alpha)" "drift_rel = " "A later --from does not help; run longer" "no drag shows yet"
err_lacks accel "--from 0.0025"
json_warning accel.json "the slide is not steady"
grep -q "^mean velocity over the window (not steady) v: " accel.out || fail "(3) accel: $(cat accel.out)"
# dv/dt = 0.85 g sin(alpha) at 7-10 ms: not steady over the last 3 ms, nor over the later 1.5 ms that
# the old test (drift_rel 0.15 there) called steady when it advised --from 0.0085
for from in 7e-3 8.5e-3; do
  expect_rc 0 relax$from A sliding relax --from $from --json relax$from.json
  err_has relax$from "the droplet is still accelerating" "A later --from does not help; run longer" "tau ~ 45"
  err_lacks relax$from "start the window later"
  grep -q "^mean velocity over the window (not steady) v: " relax$from.out && ! grep -q "steady velocity" relax$from.out ||
    fail "(3) relax --from $from: $(cat relax$from.out)"
  $PY -c "import json, sys; j = json.load(open(sys.argv[1])); sys.exit(0 if j['state'] == 'accelerating' and not j['steady'] and 0.8 < j['accel_rel'] < 0.9 else 1)" relax$from.json ||
    fail "(3) relax --from $from: state $(num relax$from.json state), accel_rel $(num relax$from.json accel_rel)"
done
# slides, then stops: pinned (its velocity at the window's end 0), not sliding at the mean
expect_rc 0 stop A sliding stop --json stop.json
err_has stop "pfsph: warning: the droplet has come to rest by the end of the window t = 0 .. 0.02 s" "reported as pinned"
grep -q "^state: pinned" stop.out && ! grep -q "steady velocity" stop.out || fail "(3) stop: $(cat stop.out)"
$PY -c "import json, sys; j = json.load(open('stop.json')); sys.exit(0 if j['state'] == 'pinned' and abs(j['drift_rel']) < 0.3 and abs(j['v_end']) < 0.2 * j['v'] else 1)" ||
  fail "(3) stop: $(cat stop.json)"
# (a droplet that barely moves is pinned: "start later" would not help, and drift_rel is noise)
expect_rc 0 pinned A sliding pinned --json pinned.json
err_has pinned "pfsph: warning: the droplet moves 5e-06 m over the window t = 0 .. 0.005 s, less than half a particle spacing"
json_warning pinned.json "it does not slide"

step "(4) too few snapshots in the window"
expect_error window "pfsph: error: tilted: sliding droplet: 0 snapshots with fluid in the time window from t = 1 s on; need at least two (the run's 6 snapshots span t = 0 .. 0.005 s)" -- \
  A sliding tilted --from 1
err_lacks window inf

step "(5) a falling droplet: its snapshots in the air are left out of the window"
expect_rc 0 fall A sliding fall --json fall.json --csv fall.csv
err_has fall "pfsph: warning: 3 snapshots in the window show the droplet in the air (no fluid particle within h = 0.00034 m of a solid" \
  "at t = 0, 0.001, 0.002 s: left out of the window, which spans t = 0.003 .. 0.009 s"
$PY -c "
import csv, json, sys
j = json.load(open('fall.json'))
rows = list(csv.DictReader(open('fall.csv')))
ok = abs(j['v'] - 0.02) < 1e-6 and j['n_window'] == 7 and j['n_airborne'] == 3 and j['state'] == 'steady'
ok = ok and [r['airborne'] for r in rows] == ['1'] * 3 + ['0'] * 7 and 1e-4 - 1e-9 < float(rows[3]['gap']) < 1.5e-4 and rows[0]['gap'] == ''
sys.exit(0 if ok else 1)" || fail "(5) fall: $(cat fall.out)"
grep -q "^surface contact (a fluid particle within h = 0.00034 m of one of 720 solid particles): 7 of 10 snapshots, 3 in the air" fall.out ||
  fail "(5) fall: $(cat fall.out)"
# in the air but for one snapshot: refused
expect_error air "sliding droplet: 1 of the 4 snapshots with fluid in the time window up to t = 0.003 s shows the droplet on the surface" \
  "at t = 0 .. 0.002 s it is in the air" -- A sliding fall --to 3e-3
# no solids in the snapshots: not checked, said on stdout
grep -q "^surface contact: not checked (no solid particles in the snapshots)" down.out || fail "(5) down: $(cat down.out)"

step "(6) unit slips: --sigma, --mu, --alpha"
expect_rc 0 sigma A sliding tilted --sigma 73.14 --json sigma.json
err_has sigma "pfsph: warning: --sigma 73.14 N/m lies outside 0.001 .. 1 N/m" "(73.14 mN/m would be 0.07314 N/m)"
json_warning sigma.json "--sigma 73.14 N/m lies outside"
expect_rc 0 mu A sliding tilted --mu 1.296
err_has mu "pfsph: warning: --mu 1.296 Pa s is 1296 times the run's fluid.mu = 0.001 Pa s (tilted/run.json) (--mu is in Pa s: a value in mPa s?)"
expect_rc 0 mu20 A sliding tilted --mu 20
err_has mu20 "mu = 20 Pa s (--mu) lies outside 1e-5 .. 10 Pa s" "(20 mPa s would be 0.02 Pa s)"
expect_rc 0 mu-run A sliding tilted --mu 1e-3
no_warning mu-run
expect_rc 0 alpha A sliding tilted --alpha 0.5 --json alpha.json
err_has alpha "pfsph: warning: --alpha 0.5 deg disagrees with the run's gravity: gravity (4.905, -8.49571, 0) m/s^2 in tilted/run.json gives alpha = 30 deg" \
  "(--alpha is in degrees: 0.5 rad would be 28.65 deg)" "use --alpha's 0.5 deg"
expect_rc 0 alpha30 A sliding tilted --alpha 30.5
no_warning alpha30

step "(7) the Example of docs/case-format.md starts with the droplet on its incline"
# (it was 0.56 mm above it and spent 11 of its 20 ms in the air: analyze sliding averaged the fall)
awk '/^## Example/{f=1} f&&/^```toml/{g=1;next} g&&/^```/{exit} g' "$SRC/docs/case-format.md" > example.toml
grep -q 'name = "incline-sine"' example.toml || fail "(7) no Example in docs/case-format.md: $(head -3 example.toml)"
expect_rc 0 example-check "$PFSPH" check example.toml
expect_rc 0 example-run "$PFSPH" run example.toml --out example --threads 1 --quiet --set time.max_steps=2 --set time.end=0 \
  --set output.snapshot_every=1e-9
expect_rc 0 example A sliding example
grep -q "^surface contact (a fluid particle within h = 0.000171 m of one of [0-9]* solid particles): 3 of 3 snapshots, 0 in the air" example.out ||
  fail "(7) the Example's droplet: $(cat example.out)"

echo "PASS: cli_analyze_sliding_messages"
