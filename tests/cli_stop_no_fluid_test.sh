#!/usr/bin/env bash
# End to end: time.stop_when_no_fluid. A small water block thrown downwards out of an open
# domain (domain.escape = "remove"), so that every fluid particle leaves within about 150 steps:
#  (a) with the key the run ends at the first step without fluid, well before time.max_steps:
#      status "finished" with the reason in run.json, the last series row and snapshot at that
#      step with n_fluid = 0, and every row before it the same as a run without the key;
#      check's run-time estimate says the run may end earlier;
#  (b) a source that still owes water keeps the run going (it injects to the end);
#      one whose schedule has ended does not;
#  (c) a restart of the stopped run does not step ("no fluid left"), unless the key is
#      switched off with --set;
#  (d) the key is refused with physics.navier_stokes = false, naming it.
#
# Usage (ctest does this): bash tests/cli_stop_no_fluid_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-stop-no-fluid "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
COMMON=(--threads 1 --quiet)
MAX=3000

cat > drain.toml <<'EOF'
[case]
name = "drain"
description = "a water block thrown down out of an open domain"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [6.0e-4, 1.0e-3, 6.0e-4]
periodic = [true, false, true]
escape = "remove"
[particles]
dx = 5.0e-5
h = 1.71e-4
[fluid]
c = 4.5
gamma = 3.0
[physics]
pairwise_force = false
[gravity]
g = [0.0, -200.0, 0.0]
[time]
max_steps = 3000
[output]
snapshot_every = 1.0e-4
series_every = 10
checkpoint_every = 0
[[body]]
name = "block"
lo = [1.0e-4, 5.0e-4, 1.0e-4]
hi = [5.0e-4, 9.0e-4, 5.0e-4]
velocity = [0.0, -2.0, 0.0]
EOF
# The same with a source above the block: Q for 1e-4 s only (ended), or without end.
source_block() {
    cat drain.toml
    cat <<EOF
[[inflow]]
name = "top"
lo = [1.0e-4, 9.0e-4, 1.0e-4]
hi = [5.0e-4, 9.5e-4, 5.0e-4]
Q = 1.6e-7
velocity = [0.0, -2.0, 0.0]
$1
EOF
}
source_block "end = 1.0e-4" > drain-ended.toml
# (starts after the block has gone, at 1e-3 s: the run must wait for it with no fluid)
source_block $'start = 1.0e-3\nend = 1.1e-3' > drain-later.toml

step "(a) the run ends at the first step without fluid"
expect_rc 0 stop "$PFSPH" run drain.toml --out stop --set time.stop_when_no_fluid=true --threads 1
expect_rc 0 ref "$PFSPH" run drain.toml --out ref "${COMMON[@]}" --set time.max_steps=400 --set output.series_every=1
python3 - stop ref "$MAX" <<'PY' || fail "(a) the stopped run's output is wrong (above)"
import csv, json, sys
stop, ref, most = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = list(csv.DictReader(open(f"{stop}/series.csv")))
last = rows[-1]
n_end, step_end = int(float(last["n_fluid"])), int(float(last["step"]))
assert n_end == 0, f"last row holds {n_end} fluid particles"
assert 10 < step_end < 400, f"stopped at step {step_end} (the block is gone within about 150 steps)"
# the run stopped at the first empty step: in the run without the key (a row every step)
# the step before it still has fluid
refrows = {int(r["step"]): r for r in csv.DictReader(open(f"{ref}/series.csv"))}
assert int(float(refrows[step_end]["n_fluid"])) == 0, refrows[step_end]
assert int(float(refrows[step_end - 1]["n_fluid"])) > 0, f"step {step_end - 1} had no fluid already"
assert all(int(float(r["n_fluid"])) > 0 for r in rows[:-1]), "a row before the end has no fluid"
j = json.load(open(f"{stop}/run.json"))
assert j["status"] == "finished", j["status"]
assert "no fluid particle left" in j.get("reason", ""), j.get("reason")
assert j["performance"]["steps"] == step_end, (j["performance"]["steps"], step_end)
assert j["case"]["time"]["stop_when_no_fluid"] is True, j["case"]["time"]
# the rows are those of the run without the key
for r in rows:
    assert refrows[int(r["step"])] == r, f"step {r['step']} differs from the run without the key"
# the last snapshot is of the last step
pvd = open(f"{stop}/snapshots.pvd").read()
t_end = float(last["time"])
import re
times = [float(t) for t in re.findall(r'timestep="([^"]+)"', pvd)]
assert abs(times[-1] - t_end) <= 1e-12 * t_end, (times[-1], t_end)
print(f"  stopped at step {step_end}, t = {t_end:.4g} s, {len(times)} snapshots")
PY
grep -q "no fluid particle left" stop.err || { cat stop.err >&2; fail "(a) the run did not say why it ended"; }

expect_rc 0 check "$PFSPH" check drain.toml --set time.stop_when_no_fluid=true
grep -q "estimated run time: .*less if the fluid runs out first" check.out ||
    { cat check.out >&2; fail "(a) check's estimate does not say the run may end earlier"; }

step "(b) a source that still owes water keeps the run going; one that has ended does not"
expect_rc 0 later "$PFSPH" run drain-later.toml --out later --set time.stop_when_no_fluid=true "${COMMON[@]}"
python3 - later stop "$MAX" <<'PY' || fail "(b) the run with a source still to come did not wait for it"
import csv, json, sys
rows = list(csv.DictReader(open(f"{sys.argv[1]}/series.csv")))
first = list(csv.DictReader(open(f"{sys.argv[2]}/series.csv")))[-1]
last = rows[-1]
# the block is gone at the same step as in (a), then the source starts at 1e-3 s and its water
# drains too: the run ends dry after that
assert any(float(r["n_fluid"]) == 0 and float(r["time"]) < 1e-3 for r in rows), "never dry before the source"
assert float(last["time"]) > 1.1e-3 and float(last["n_injected"]) > 0, last
assert float(last["n_fluid"]) == 0 and int(float(last["step"])) < int(sys.argv[3]), last
print(f"  dry at {float(first['time']):.3g} s, waited for the source, stopped at {float(last['time']):.3g} s")
PY
expect_rc 0 ended "$PFSPH" run drain-ended.toml --out ended --set time.stop_when_no_fluid=true "${COMMON[@]}"
python3 - ended "$MAX" <<'PY' || fail "(b) the run whose source ended did not stop when it ran dry"
import csv, json, sys
rows = list(csv.DictReader(open(f"{sys.argv[1]}/series.csv")))
j = json.load(open(f"{sys.argv[1]}/run.json"))
assert float(rows[-1]["n_fluid"]) == 0 and float(rows[-1]["n_injected"]) > 0, rows[-1]
assert j["performance"]["steps"] < int(sys.argv[2]), j["performance"]["steps"]
print(f"  injected {int(float(rows[-1]['n_injected']))}, stopped at step {j['performance']['steps']}")
PY

step "(c) a restart of the stopped run"
before=$(grep -c . stop/series.csv)
expect_rc 0 again "$PFSPH" run --restart stop --set time.max_steps=4000 --threads 1
grep -q "no fluid left" again.err || { cat again.err >&2; fail "(c) the restart did not say there is no fluid left"; }
[[ $(grep -c "no fluid" again.err) -eq 1 ]] || { cat again.err >&2; fail "(c) the restart said it more than once"; }
[[ $(grep -c . stop/series.csv) -eq $before ]] || fail "(c) the restart of a run with no fluid left wrote rows"
expect_rc 0 off "$PFSPH" run --restart stop --set time.stop_when_no_fluid=false --set time.max_steps=3100 "${COMMON[@]}"
grep -q '"step": 3100' stop/run.json || fail "(c) with the key off the restart did not run on to step 3100"

step "(d) refused in Richards-only mode"
expect_rc 2 ronly "$PFSPH" check "$SRC/validation/cases/richards-column.toml" --set time.stop_when_no_fluid=true
grep -q "richards-column.toml.*stop_when_no_fluid.*Richards-only" ronly.err ||
    { cat ronly.err >&2; fail "(d) the error does not name the file and key"; }
echo "PASS"
