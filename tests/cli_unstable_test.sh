#!/usr/bin/env bash
# End to end: a run that goes unstable stops with exit code 3 and a diagnosis on stderr,
# run.json says status "unstable" with the reason, the broken state goes to
# unstable_state.vtu, and the output written before the failure (snapshots, .pvd, series.csv,
# checkpoints) stays intact and valid, with nothing of the broken state in it.
#  (1) a fixed time step 10x too large (time.dt = 2e-4 s): the state blows up within a few
#      steps (density blow-up, non-finite state or a particle thrown out of the domain);
#  (2) stop.max_compression = 0.03 on the stable case: a density blow-up by definition.
#
# Usage (ctest does this): bash tests/cli_unstable_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-unstable "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }

N_TOTAL=5832   # e2e-tiny.toml: 1000 fluid + 4832 solid

# check_unstable.py OUT REASON_REGEX: run.json, unstable_state.vtu and the earlier output.
cat > check_unstable.py <<'PY'
import csv, json, math, os, re, struct, sys
import xml.etree.ElementTree as ET

out, reason_re, n_total = sys.argv[1], sys.argv[2], int(sys.argv[3])
def fail(msg):
    print(f"FAIL: {out}: {msg}", file=sys.stderr)
    sys.exit(1)

sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
import vtu_reader
def read_vtu(path):
    return vtu_reader.read_vtu(path, fail)

# run.json
rj = json.load(open(os.path.join(out, "run.json")))
if rj.get("status") != "unstable": fail(f"run.json: status {rj.get('status')!r}, expected 'unstable'")
reason = rj.get("reason", "")
if not re.search(reason_re, reason): fail(f"run.json: reason {reason!r} does not match /{reason_re}/")
fail_step, fail_time = rj["step"], rj["time"]
if not fail_step > 0: fail(f"run.json: step {fail_step}: the failure should come after some good steps")
if not isinstance(rj.get("case"), dict): fail("run.json: no case echo")

# unstable_state.vtu: a readable file with the state at the failure (values may be non-finite)
n, t, s, _ = read_vtu(os.path.join(out, "unstable_state.vtu"))
if s != fail_step or t != fail_time:
    fail(f"unstable_state.vtu is at step {s}, t = {t}; run.json says step {fail_step}, t = {fail_time}")
if n != n_total: fail(f"unstable_state.vtu has {n} points, expected {n_total}")

# series.csv: complete lines only, finite, steps 0 .. fail_step - 1 (series_every = 1), none
# of the broken state
text = open(os.path.join(out, "series.csv")).read()
if not text.endswith("\n"): fail("series.csv: last line not terminated")
rows = list(csv.reader(text.splitlines()))
header, rows = rows[0], rows[1:]
si = header.index("step")
steps = []
for k, r in enumerate(rows, start=2):
    if len(r) != len(header): fail(f"series.csv:{k}: {len(r)} fields, header has {len(header)}")
    v = [float(x) for x in r]
    if not all(math.isfinite(x) for x in v): fail(f"series.csv:{k}: non-finite value: {r}")
    steps.append(int(v[si]))
if steps != list(range(fail_step)):
    fail(f"series.csv: steps {steps}, expected 0 .. {fail_step - 1} (every good step, not the failed one)")

# snapshots.pvd: every listed file exists, is valid and finite, before the failure
root = ET.parse(os.path.join(out, "snapshots.pvd")).getroot()
ents = [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]
if len(ents) < 2: fail(f"snapshots.pvd lists {len(ents)} snapshots, expected the first and some periodic ones")
prev_t, prev_s = -1.0, -1
for te, f in ents:
    p = os.path.join(out, f)
    if not os.path.isfile(p): fail(f"snapshots.pvd lists {f}, which does not exist")
    n, vt, vs, a = read_vtu(p)
    if n != n_total: fail(f"{f}: {n} points, expected {n_total}")
    if vt != te or vt <= prev_t or vs <= prev_s: fail(f"{f}: TIME {vt} / STEP {vs} out of order or unlike the .pvd's {te}")
    for name in ("Points", "velocity", "density"):
        if not all(math.isfinite(x) for x in a[name]): fail(f"{f}: non-finite '{name}' in a snapshot of the good run")
    prev_t, prev_s = vt, vs
if prev_s >= fail_step: fail(f"the last listed snapshot is at step {prev_s}, not before the failure at {fail_step}")
for f in os.listdir(os.path.join(out, "snapshots")):
    if f.endswith(".vtu") and not any(os.path.basename(e[1]) == f for e in ents):
        fail(f"snapshots/{f} is not listed in snapshots.pvd")

# checkpoint.bin (if any): a good state from before the failure
ck = os.path.join(out, "checkpoint.bin")
if os.path.exists(ck):
    b = open(ck, "rb").read()
    if b[:8] != b"PFSPHCKP": fail("checkpoint.bin: bad magic")
    nn = struct.unpack_from("<Q", b, 32)[0]
    v = struct.unpack_from("<I", b, 8)[0]; per = {2: 91, 3: 108}.get(v, 112)  # 3: + theta, psi, head_fixed; 4: + proximity_ratio
    cs = struct.unpack_from("<ddQ", b, 40 + per * nn)[2]
    if cs >= fail_step: fail(f"checkpoint.bin is at step {cs}, not before the failure at step {fail_step}")
    print(f"checkpoint at step {cs}")
print(f"unstable at step {fail_step}: {reason}")
PY

# run_unstable LABEL REASON_REGEX ARGS...: the run must exit 3 with the reason on stderr.
# (LAUNCH: a launcher for the run, e.g. mpirun; THREADS: its threads, default 2)
LAUNCH=()
run_unstable() {
  local label=$1 reason_re=$2
  shift 2
  local rc=0
  "${LAUNCH[@]}" "$PFSPH" run "$CASE" --out "$label" --threads "${THREADS:-2}" "$@" > "$label.out" 2> "$label.err" || rc=$?
  # (mpirun's own note that a rank exited non-zero, "the job has been aborted", is no crash)
  if grep -v "job has been aborted" "$label.err" | grep -Eqi 'segmentation|terminate called|core dumped|aborted'; then
    cat "$label.err" >&2
    fail "$label: the run crashed"
  fi
  [[ $rc -eq 3 ]] || { cat "$label.err" >&2; fail "$label: the run exited with $rc, expected 3 (unstable)"; }
  grep -Eq "run stopped at t = .*, step [0-9]+: ($reason_re)" "$label.err" ||
    { cat "$label.err" >&2; fail "$label: stderr does not say where and why the run stopped (/$reason_re/)"; }
  grep -q "unstable_state.vtu" "$label.err" ||
    { cat "$label.err" >&2; fail "$label: stderr does not point at unstable_state.vtu"; }
  [[ -f "$label/unstable_state.vtu" ]] || fail "$label: no unstable_state.vtu"
  python3 check_unstable.py "$label" "^($reason_re)" $N_TOTAL
}

step "(1) time.dt = 2e-4 s (10x the stable step)"
run_unstable big-dt "density blow-up|non-finite state|lost particle" \
  --set time.dt=2e-4 --set output.series_every=1 --set output.snapshot_every=2e-4 \
  --set output.checkpoint_every=4

grep -q "reduce the time step (time.dt = 0.0002 s is fixed)" big-dt.err ||
  { cat big-dt.err >&2; fail "(1): the advice does not name the fixed time.dt"; }

step "(2) stop.max_compression = 0.03"
run_unstable density-limit "density blow-up" \
  --set stop.max_compression=0.03 --set output.series_every=1 --set output.snapshot_every=1e-4 \
  --set output.checkpoint_every=5
grep -Eq 'density blow-up: particle id [0-9]+ has rho = [0-9.]+ kg/m\^3, \(rho-rho0\)/rho0 = 0\.0[0-9]+ > stop.max_compression = 0\.03' density-limit.err ||
  { cat density-limit.err >&2; fail "(2): the message does not give the particle, its density and the limit"; }

step "(2b) a time step too small for the time to advance (time.dt = 1e-320 s, a denormal)"
rc=0
timeout 60 "$PFSPH" run "$CASE" --out tiny-dt --threads 1 --quiet --set time.dt=1e-320 > tiny-dt.out 2> tiny-dt.err || rc=$?
[[ $rc -eq 3 ]] || { cat tiny-dt.err >&2; fail "tiny-dt: the run exited with $rc, expected 3 (124: it hung)"; }
grep -q "too small for the time to advance; it comes from time.dt" tiny-dt.err ||
  { cat tiny-dt.err >&2; fail "tiny-dt: stderr does not say that the step is too small and where it comes from"; }
rc=0
timeout 60 "$PFSPH" check "$CASE" --set time.dt=1e-320 > tiny-dt-check.out 2> tiny-dt-check.err || rc=$?
[[ $rc -eq 2 ]] || { cat tiny-dt-check.err >&2; fail "tiny-dt: check exited with $rc, expected 2"; }
echo "ok: $(head -c 200 tiny-dt.err | tail -n 1)"

if command -v mpirun > /dev/null && "$PFSPH" --version | grep -q "with MPI"; then
  step "(3) as (2), on 2 MPI ranks: every rank stops at the same step, the root reports"
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  LAUNCH=(mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2)
  THREADS=1
  run_unstable density-limit-mpi "density blow-up" \
    --set stop.max_compression=0.03 --set output.series_every=1 --set output.snapshot_every=1e-4 \
    --set output.checkpoint_every=5
  grep -Eq 'density blow-up: particle id [0-9]+ .*\(rank [01]\)' density-limit-mpi.err ||
    { cat density-limit-mpi.err >&2; fail "(3): the message does not name the rank"; }
fi

step "(4) domain.escape = \"remove\" on a run thrown apart (time.dt 10x too large): it finishes, and says how many particles left"
rc=0
# (stop.max_mach raised: the speed test would stop it first, as it should a real run)
"$PFSPH" run "$SRC/tests/data/e2e-inflow.toml" --out escaped --threads 2 --set time.dt=1e-3 --set time.max_steps=100 \
  --set time.end=0 --set stop.max_mach=1e9 > escaped.out 2> escaped.err || rc=$?
[[ $rc -eq 0 ]] || { cat escaped.err >&2; fail "(4) exit $rc, expected 0 (the particles are removed)"; }
grep -Eq 'warning: [0-9]+ fluid particles left the domain through a closed side and were removed' escaped.err ||
  { cat escaped.err >&2; fail "(4) no warning of the particles removed"; }

step "(5) a viscous instability (mu = 1e10 Pa s): the speeds grow while the step they set shrinks, so no density or position test fires; the speed test stops it"
unset LAUNCH THREADS
LAUNCH=()
run_unstable viscous "speed blow-up" --set fluid.mu=1e10 --set output.series_every=1 \
  --set output.snapshot_every=1e-14 --set output.checkpoint_every=2
grep -Eq 'speed blow-up: particle id [0-9]+ moves at [0-9.e+]+ m/s, more than stop.max_mach = 10 times the sound speed c = 2.5 m/s' viscous.err ||
  { cat viscous.err >&2; fail "(5): the message does not give the particle, its speed and the limit"; }

step "(5b) an initial speed beyond stop.max_mach c is refused before the run (exit 2, naming the key)"
rc=0
"$PFSPH" check "$CASE" --set 'body.water.velocity=[30,0,0]' > fast.out 2> fast.err || rc=$?
[[ $rc -eq 2 ]] || { cat fast.err >&2; fail "(5b) check exited $rc, expected 2"; }
grep -q "key 'body.water.velocity': a speed of 30 m/s is more than stop.max_mach = 10 times" fast.err ||
  { cat fast.err >&2; fail "(5b) the message does not name the key and the limit"; }
expect_rc 2 fast-run "$PFSPH" run "$CASE" --out fast-run --quiet --set 'body.water.velocity=[30,0,0]'
grep -q "key 'body.water.velocity': a speed of 30 m/s is more than stop.max_mach" fast-run.err ||
  { cat fast-run.err >&2; fail "(5b) run does not refuse the initial speed"; }
expect_rc 2 fast-export "$PFSPH" export "$CASE" --out fast.csv --set 'body.water.velocity=[30,0,0]'
grep -q "key 'body.water.velocity': a speed of 30 m/s is more than stop.max_mach" fast-export.err ||
  { cat fast-export.err >&2; fail "(5b) export does not refuse the initial speed"; }
# (a restart's particles come from its checkpoint: a lower c there is not checked against the
# bodies' initial velocity, which no longer exists: the body starts at 1 m/s, is damped to
# below 0.005 m/s by step 60, and goes on with c = 0.05 m/s, 10 c = 0.5 m/s)
expect_rc 0 slow-c "$PFSPH" run "$CASE" --out slow-c --quiet --threads 1 --set time.max_steps=60 \
  --set 'body.water.velocity=[1,0,0]' --set 'run.damping={until=1.0, rate=1e5}'
expect_rc 0 slow-c-restart "$PFSPH" run --restart slow-c --quiet --threads 1 --set time.max_steps=61 --set fluid.c=0.05
# (what earlier legs set stays in force, and a restart says so: each key's last value, less
# the keys its own --set gives)
expect_rc 0 slow-c-again "$PFSPH" run --restart slow-c --threads 1 --set time.max_steps=62
grep -qF "in force from earlier --set values (slow-c/overrides.txt): body.water.velocity=[1,0,0], run.damping={until=1.0, rate=1e5}, fluid.c=0.05" slow-c-again.err ||
  { cat slow-c-again.err >&2; fail "(5b) the restart does not list the --set values in force"; }

step "(5c) a retry from the same checkpoint adds its --set values below the failed leg's marker, not a second marker"
expect_rc 0 retry-base "$PFSPH" run "$CASE" --out retry --quiet --threads 1 --set time.max_steps=10 --set time.end=0
expect_rc 3 retry-1 "$PFSPH" run --restart retry --quiet --threads 1 --set time.max_steps=30 --set fluid.mu=1e10
expect_rc 3 retry-2 "$PFSPH" run --restart retry --quiet --threads 1 --set time.max_steps=30 --set fluid.mu=1e9
[[ $(grep -c '^# restart at t = ' retry/overrides.txt) -eq 1 ]] ||
  { cat retry/overrides.txt >&2; fail "(5c) overrides.txt holds more than one marker at the checkpoint's time"; }
[[ $(tail -n 1 retry/overrides.txt) == "fluid.mu=1e9" ]] ||
  { cat retry/overrides.txt >&2; fail "(5c) the retry's value is not the last line"; }

step "(6) an error inside a step (an inlet buffer fed 1e-2 m^3/s, 4e4 m/s; 1e30 is refused by the case file): exit 2, run.json says failed, in which step and why"
rc=0
"$PFSPH" run "$SRC/tests/data/e2e-inflow.toml" --out step-error --threads 1 --set inflow.top.mode=buffer \
  --set inflow.top.Q=1e-2 > step-error.out 2> step-error.err || rc=$?
[[ $rc -eq 2 ]] || { cat step-error.err >&2; fail "(6) exit $rc, expected 2"; }
grep -q "run stopped in step 1 (from t = 0 s): .*e2e-inflow.toml:[0-9]*: inflow 'top': at t = [0-9.e+-]* s its inlet buffer would move" step-error.err ||
  { cat step-error.err >&2; fail "(6) stderr does not say in which step and why"; }
python3 - <<'PY' || fail "(6) run.json"
import json
j = json.load(open("step-error/run.json"))
assert j["status"] == "failed", j["status"]
assert j["reason"].startswith("step 1 (from t = 0 s): ") and "e2e-inflow.toml:" in j["reason"] and "inflow 'top'" in j["reason"], j["reason"]
PY
rc=0
"$PFSPH" run --restart step-error > step-restart.out 2> step-restart.err || rc=$?
[[ $rc -eq 2 ]] || { cat step-restart.err >&2; fail "(6) restart exit $rc, expected 2"; }
grep -q "no checkpoint to continue from: the run (failed) ended before its first one" step-restart.err ||
  { cat step-restart.err >&2; fail "(6) the restart does not say that no checkpoint was written"; }

if command -v mpirun > /dev/null && "$PFSPH" --version | grep -q "with MPI"; then
  step "(6b) as (6), on 2 MPI ranks: exit 2, and run.json says failed, in which step, on which rank and why"
  rc=0
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 \
    mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2 "$PFSPH" run "$SRC/tests/data/e2e-inflow.toml" \
    --out step-error-mpi --threads 1 --quiet --set inflow.top.mode=buffer --set inflow.top.Q=1e-2 \
    > step-error-mpi.out 2> step-error-mpi.err || rc=$?
  [[ $rc -eq 2 ]] || { cat step-error-mpi.err >&2; fail "(6b) exit $rc, expected 2"; }
  python3 - <<'PY' || fail "(6b) run.json"
import json, re
j = json.load(open("step-error-mpi/run.json"))
assert j["status"] == "failed", j["status"]
assert re.match(r"step 1 \(from t = 0 s\) on rank [01]: .*e2e-inflow.toml:[0-9]+: inflow 'top'", j["reason"]), j["reason"]
PY
fi

echo "PASS: cli_unstable"
