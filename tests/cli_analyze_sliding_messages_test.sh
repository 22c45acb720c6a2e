#!/usr/bin/env bash
# End to end: the messages of `pfsph analyze sliding` found in a user walkthrough, on small
# generated run directories (a rigid block sliding along +x on a horizontal floor; no simulation):
#  (1) no gravity / gravity normal to the surface: the error says which, naming run.json (not
#      "gravity is zero or normal to the surface"); a run without fluid: says so; --direction on
#      g = 0: a warning that Bo = 0 (and alpha = 0 with --g but no gravity);
#  (2) an uphill --direction (e . g < 0) is refused, naming --direction, gravity and the downhill
#      direction; one off the surface (along its normal) or across gravity is warned about;
#  (3) an accelerating slide (|drift_rel| > 0.3): a warning suggesting a later --from;
#  (4) too few snapshots in the window: no "[-inf, inf]", the run's time range.
#
# Usage (ctest does this): bash tests/cli_analyze_sliding_messages_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-sliding-messages "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
PY=/usr/bin/python3
A() { "$PFSPH" analyze "$@"; }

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
err_has accel "pfsph: warning: the slide is not steady over the window t = 0 .. 0.005 s" "drift_rel = " "--from 0.0025"
json_warning accel.json "the slide is not steady"
# (a droplet that barely moves is pinned: "start later" would not help, and drift_rel is noise)
expect_rc 0 pinned A sliding pinned --json pinned.json
err_has pinned "pfsph: warning: the droplet moves 5e-06 m over the window t = 0 .. 0.005 s, less than half a particle spacing"
json_warning pinned.json "it does not slide"

step "(4) too few snapshots in the window"
expect_error window "pfsph: error: tilted: sliding droplet: 0 snapshots with fluid in the time window from t = 1 s on; need at least two (the run's 6 snapshots span t = 0 .. 0.005 s)" -- \
  A sliding tilted --from 1
err_lacks window inf

echo "PASS: cli_analyze_sliding_messages"
