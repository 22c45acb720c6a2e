#!/usr/bin/env bash
# End to end: `pfsph run` of a short case and everything it leaves in the output directory
# (case.toml, overrides.txt, series.csv, run.json, snapshots.pvd + VTU files, checkpoint),
# refusal to overwrite an earlier run, --force, the default output directory,
# output.solids_every_snapshot, `pfsph check` and `pfsph --version`.
#
# Usage (ctest does this): bash tests/cli_run_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-run "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }

# e2e-tiny.toml: a 10^3 water block (lattice dx = 2e-4) in an 18^3-site closed box.
N_FLUID=1000
N_SOLID=4832
N_TOTAL=$((N_FLUID + N_SOLID))
STEPS=60
THREADS=2

# Checks of an output directory shared by the runs below (python: json, csv, xml, VTU bytes).
cat > check_out.py <<'PY'
import csv, json, math, os, re, struct, sys
import xml.etree.ElementTree as ET

def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)

sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
import vtu_reader
def read_vtu(path):
    return vtu_reader.read_vtu(path, fail)

def check_vtu(path, n_expect=None, finite=True):
    n, t, s, a = read_vtu(path)
    if n_expect is not None and n != n_expect:
        fail(f"{path}: {n} points, expected {n_expect}")
    if finite:
        for name in ("Points", "velocity", "density"):
            if not all(math.isfinite(v) for v in a[name]): fail(f"{path}: non-finite values in '{name}'")
    if any(v not in (0, 1) for v in a["type"]): fail(f"{path}: 'type' values other than 0/1")
    return n, t, s, a

def pvd_entries(out):
    path = os.path.join(out, "snapshots.pvd")
    if not os.path.isfile(path): fail(f"{path} is missing")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        fail(f"{path}: not valid XML: {e}")
    if root.get("type") != "Collection": fail(f"{path}: VTKFile type is not Collection")
    ents = [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]
    if not ents: fail(f"{path}: lists no DataSet")
    return ents

def read_series(out):
    path = os.path.join(out, "series.csv")
    if not os.path.isfile(path): fail(f"{path} is missing")
    text = open(path).read()
    if not text.endswith("\n"): fail(f"{path}: last line is not terminated")
    rows = list(csv.reader(text.splitlines()))
    return path, rows[0], rows[1:]

def main():
    out, mode = sys.argv[1], sys.argv[2]
    args = dict(a.split("=", 1) for a in sys.argv[3:])
    n_fluid, n_solid = int(args["n_fluid"]), int(args["n_solid"])
    n_total = n_fluid + n_solid
    steps = int(args["steps"])

    # series.csv
    path, header, rows = read_series(out)
    lead = ["time", "step", "dt", "n_fluid", "n_solid", "kinetic_energy", "max_density_deviation",
            "total_mass", "momentum_x", "momentum_y", "momentum_z"]
    if header[:len(lead)] != lead:
        fail(f"{path}: header {header} does not start with {lead}")
    if len(rows) < 2: fail(f"{path}: {len(rows)} data rows, expected several")
    col = {c: i for i, c in enumerate(header)}
    prev_step, prev_time = -1, -1.0
    for k, r in enumerate(rows, start=2):
        if len(r) != len(header): fail(f"{path}:{k}: {len(r)} fields, header has {len(header)}")
        try:
            v = [float(x) for x in r]
        except ValueError:
            fail(f"{path}:{k}: non-numeric field in {r}")
        if not all(math.isfinite(x) for x in v): fail(f"{path}:{k}: non-finite value in {r}")
        st, t = v[col["step"]], v[col["time"]]
        if st != int(st) or st <= prev_step: fail(f"{path}:{k}: step {r[col['step']]} not after {prev_step}")
        if t <= prev_time and st > 0: fail(f"{path}:{k}: time {t} not after {prev_time}")
        if v[col["n_fluid"]] != n_fluid or v[col["n_solid"]] != n_solid:
            fail(f"{path}:{k}: particle counts {r[col['n_fluid']]}/{r[col['n_solid']]}, expected {n_fluid}/{n_solid}")
        if v[col["dt"]] <= 0: fail(f"{path}:{k}: dt {v[col['dt']]} <= 0")
        prev_step, prev_time = int(st), t
    if int(float(rows[0][col["step"]])) != 0: fail(f"{path}: first row is not step 0")
    if prev_step != steps: fail(f"{path}: last row is step {prev_step}, expected {steps}")
    masses = {r[col["total_mass"]] for r in rows}
    if len(masses) != 1: fail(f"{path}: total_mass changes during the run: {sorted(masses)}")
    final_time = prev_time
    if mode == "force": return   # the rest was checked on the first run

    # run.json
    rj = json.load(open(os.path.join(out, "run.json")))
    if rj.get("status") != "finished": fail(f"run.json: status {rj.get('status')!r}, expected 'finished'")
    if "reason" in rj: fail(f"run.json: a finished run has a reason: {rj['reason']!r}")
    if rj.get("step") != steps: fail(f"run.json: step {rj.get('step')}, expected {steps}")
    if not math.isclose(rj.get("time", -1), final_time, rel_tol=1e-12):
        fail(f"run.json: time {rj.get('time')} differs from the last series row {final_time}")
    if rj.get("pfsph_version") != args["version"]:
        fail(f"run.json: pfsph_version {rj.get('pfsph_version')!r}, --version says {args['version']!r}")
    if rj.get("threads") != int(args["threads"]): fail(f"run.json: threads {rj.get('threads')}, ran with {args['threads']}")
    perf, mem, parts = rj.get("performance", {}), rj.get("memory", {}), rj.get("particles", {})
    if not perf.get("particle_steps_per_s", 0) > 0: fail(f"run.json: performance.particle_steps_per_s = {perf.get('particle_steps_per_s')}")
    if perf.get("steps") != steps: fail(f"run.json: performance.steps = {perf.get('steps')}, expected {steps}")
    stages = perf.get("stage_seconds", {})
    if set(stages) != {"neighbours", "density", "forces", "richards", "flows", "other"}:
        fail(f"run.json: performance.stage_seconds has {sorted(stages)}")
    # The stages cover the step loop: their sum is the step time, less the clock calls.
    if not 0.5 * perf["step_seconds"] <= sum(stages.values()) <= perf["step_seconds"] * 1.0001:
        fail(f"run.json: stage seconds sum {sum(stages.values())}, step_seconds {perf['step_seconds']}")
    if not mem.get("bytes_per_particle", 0) > 0: fail(f"run.json: memory.bytes_per_particle = {mem.get('bytes_per_particle')}")
    if not mem.get("peak_rss_bytes", 0) > 0: fail(f"run.json: memory.peak_rss_bytes = {mem.get('peak_rss_bytes')}")
    if parts != {"fluid": n_fluid, "solid": n_solid, "total": n_total}:
        fail(f"run.json: particles {parts}, expected {n_fluid} fluid / {n_solid} solid")
    c = rj.get("case")
    if not isinstance(c, dict): fail("run.json: no 'case' echo")
    try:
        ok = (c["case"]["name"] == "e2e-tiny" and c["particles"]["dx"] == 2e-4 and
              c["particles"]["h"] == 6.84e-4 and c["fluid"]["c"] == 2.5 and
              c["time"]["max_steps"] == steps and                  # from --set
              c["output"]["snapshot_every"] == float(args["snapshot_every"]) and   # from --set
              c["output"]["checkpoint_every"] == 50 and
              [b["name"] for b in c["body"]] == ["water", "walls"] and
              [m["name"] for m in c["material"]] == ["wall"])
    except (KeyError, TypeError) as e:
        fail(f"run.json: case echo lacks {e}")
    if not ok: fail(f"run.json: case echo does not match the case and its overrides: {json.dumps(c)[:600]}")

    # snapshots.pvd and the VTU files it lists
    ents = pvd_entries(out)
    if len(ents) < 3: fail(f"snapshots.pvd lists {len(ents)} snapshots, expected the first, >= 1 periodic and the last")
    if ents[0][0] != 0: fail(f"snapshots.pvd: first timestep {ents[0][0]}, expected 0")
    prev_t, prev_s = -1.0, -1
    for t, f in ents:
        if t <= prev_t: fail(f"snapshots.pvd: timesteps not increasing: {[e[0] for e in ents]}")
        p = os.path.join(out, f)
        if not os.path.isfile(p): fail(f"snapshots.pvd lists {f}, which does not exist")
        n, vt, vs, a = check_vtu(p, n_total)
        if vt != t: fail(f"{f}: TIME {vt} differs from its .pvd timestep {t}")
        if vs <= prev_s: fail(f"{f}: STEP {vs} not after the previous snapshot's {prev_s}")
        nf = sum(1 for x in a["type"] if x == 0)
        if nf != n_fluid: fail(f"{f}: {nf} fluid particles, expected {n_fluid}")
        prev_t, prev_s = t, vs
    if prev_s != steps: fail(f"the last snapshot is at step {prev_s}, expected the final step {steps}")
    if not math.isclose(prev_t, final_time, rel_tol=1e-12): fail(f"the last snapshot is at t = {prev_t}, the run ended at {final_time}")
    every = float(args["snapshot_every"])
    for k, (t, _) in enumerate(ents[1:-1], start=1):
        if t < k * every * (1 - 1e-9): fail(f"snapshot {k} at t = {t}, before {k} x snapshot_every = {k * every}")

    # checkpoint.bin: header and the step it holds
    b = open(os.path.join(out, "checkpoint.bin"), "rb").read()
    if b[:8] != b"PFSPHCKP": fail("checkpoint.bin: bad magic")
    n = struct.unpack_from("<Q", b, 32)[0]
    v = struct.unpack_from("<I", b, 8)[0]; per = {2: 91, 3: 108}.get(v, 112)  # 3: + theta, psi, head_fixed; 4: + proximity_ratio
    t, dt, st = struct.unpack_from("<ddQ", b, 40 + per * n)
    if n != n_total or st != steps: fail(f"checkpoint.bin: {n} particles at step {st}, expected {n_total} at {steps}")

if __name__ == "__main__":
    if sys.argv[1] == "--vtu-points":   # print the point count of each VTU given
        for p in sys.argv[2:]:
            print(read_vtu(p)[0])
    else:
        main()
PY

# ---------------------------------------------------------------- pfsph --version
step "pfsph --version"
version_out=$("$PFSPH" --version) || fail "pfsph --version exited with $?"
want_version=$(sed -n 's/^project(pfsph VERSION \([0-9.]*\).*/\1/p' "$SRC/CMakeLists.txt")
[[ "$version_out" == "pfsph $want_version (with MPI)" || "$version_out" == "pfsph $want_version (without MPI)" ]] ||
  fail "pfsph --version printed '$version_out', expected 'pfsph $want_version (with|without MPI)' (CMakeLists.txt)"

# ---------------------------------------------------------------- pfsph check
step "pfsph check"
set +e
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=$STEPS > check.out 2> check.err
rc=$?
set -e
[[ $rc -eq 0 ]] || { cat check.out check.err >&2; fail "pfsph check exited with $rc"; }
grep -Eq "^particles: $N_FLUID fluid, $N_SOLID solid, $N_TOTAL total\$" check.out ||
  { cat check.out >&2; fail "pfsph check: no line 'particles: $N_FLUID fluid, $N_SOLID solid, $N_TOTAL total'"; }
grep -Eq '^memory: [0-9.]+ bytes/particle, [0-9.e+-]+ GiB in all, and [0-9]+ MB for the program itself \(peak RSS so far' check.out ||
  { cat check.out >&2; fail "pfsph check: no memory line (the particles', the program's and the peak)"; }
grep -Eq '^time step: [0-9.]+e[-+][0-9]+ s \(from the constraints: the acoustic limit 0.25 \(h/3\)/c of the Navier-Stokes step' check.out ||
  { cat check.out >&2; fail "pfsph check: no 'time step: ... s (from the constraints: the acoustic limit ...)' line"; }
grep -Fxq "gravity: g = [0, -9.81, 0] m/s^2" check.out || { cat check.out >&2; fail "pfsph check: no gravity line"; }
sed -e '/^\[gravity\]/,/^g = /d' "$CASE" > no-gravity.toml
"$PFSPH" check no-gravity.toml --threads 1 --set time.max_steps=2 > check-nog.out 2>&1 || true
grep -Fxq "gravity: g = [0, -9.81, 0] m/s^2 (the default: the case gives no gravity.g)" check-nog.out ||
  { cat check-nog.out >&2; fail "pfsph check: the default gravity is not said"; }
# (a Richards-only step: its bound, or what cuts it shorter)
"$PFSPH" check "$SRC/tests/data/e2e-column.toml" --threads 1 > check-col.out 2>&1 || true
grep -q "^time step: .* s (from the constraints: the Richards bound (" check-col.out ||
  { cat check-col.out >&2; fail "pfsph check: the column's step is not the Richards bound's"; }
"$PFSPH" check "$SRC/tests/data/e2e-column.toml" --threads 1 --set output.snapshot_every=0.01 > check-col2.out 2>&1 || true
grep -q "^time step: 1.0000e-02 s (from the constraints: the next snapshot time (output.snapshot_every))" check-col2.out ||
  { cat check-col2.out >&2; fail "pfsph check: a step cut at the next snapshot is not said so"; }
grep -Eq "^steps to the end: $STEPS\$" check.out || { cat check.out >&2; fail "pfsph check: no 'steps to the end: $STEPS' (the --set was not applied?)"; }
T='([0-9]\.[0-9]s|[0-9]+(s|m[0-9]{2}s|h[0-9]{2}m))'
grep -Eq "^estimated run time: $T( to $T \(no step to every step rebuilding the neighbour structure\))?\$" check.out ||
  { cat check.out >&2; fail "pfsph check: no 'estimated run time: ...' line"; }
# A step far too small for the end time (5e12 steps): the estimate says so, not "?"; one that
# needs more than 1e13 steps (1e16 here) no run takes: refused.
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=0 --set time.end=1.0 --set time.dt=2e-13 |
  grep -Eq '^estimated run time: [0-9.e+]+ s \(more than 30 years\)$' ||
  fail "pfsph check with time.dt=2e-13 and time.end=1: no 'estimated run time: ... s (more than 30 years)'"
rc=0
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=0 --set time.end=1.0 --set time.dt=1e-16 > /dev/null 2> endless.err || rc=$?
[[ $rc -eq 2 ]] && grep -q "more than any run can take; it comes from time.dt" endless.err ||
  fail "pfsph check with time.dt=1e-16 and time.end=1: exit $rc, expected 2 with the reason: $(cat endless.err)"
[[ ! -e out ]] || fail "pfsph check created an output directory"
"$PFSPH" check "$CASE" --threads $THREADS --set time.dt=1e-5 | grep -Eq '^time step: 1\.0000e-05 s \(fixed\)' ||
  fail "pfsph check with --set time.dt=1e-5 does not report the fixed time step"
grep -q "^time-dependent:" check.out && fail "pfsph check lists time-dependent values of a case without any"
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=2 --set 'fluid.mu={ schedule = [[0, 1e-3], [1, 2e-3]] }' |
  grep -Eq '^time-dependent: fluid\.mu \(2 points\)$' ||
  fail "pfsph check with a mu schedule does not list it as 'time-dependent: fluid.mu (2 points)'"
# --ranks N: the slabs of a run on N MPI ranks, each rank's particles (summing to the case's),
# its share of the work and its memory; more ranks than the domain has room for is an error that says how many.
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=2 --ranks 3 > check-ranks.out ||
  fail "pfsph check --ranks 3 exited with $?"
python3 - "$N_FLUID" "$N_SOLID" <<'PY' || { cat check-ranks.out >&2; fail "pfsph check --ranks 3: the slabs (above)"; }
import re, sys
t = open("check-ranks.out").read()
m = re.search(r"^ranks: 3 slabs along x, cut at ([-0-9.e]+), ([-0-9.e]+) m$", t, re.M)
assert m and float(m.group(1)) < float(m.group(2)), "no 'ranks: 3 slabs along x, cut at a, b m' line"
shares = re.search(r"^per rank \(fluid \+ solid, and the ghosts from its neighbours\): (.*)$", t, re.M).group(1)
parts = [re.fullmatch(r"(\d+) \+ (\d+) \((\d+) ghosts\)", x.strip()) for x in shares.split(";")]
assert len(parts) == 3 and all(parts), shares
assert sum(int(p.group(1)) for p in parts) == int(sys.argv[1]), shares
assert sum(int(p.group(2)) for p in parts) == int(sys.argv[2]), shares
assert all(int(p.group(3)) > 0 for p in parts), shares
assert re.search(r"^memory per rank: [0-9.e+-]+ GiB for the largest share.*the program itself \(the memory line's MB\) and the 20-23 MB an MPI process costs", t, re.M), "no memory per rank"
assert re.search(r"^run time on 3 ranks: the estimate below is one process's on [0-9]+ threads?", t, re.M), "no note that the estimate is one process's"
w = re.search(r"^work per rank \(fluid 1, inert solid 0.02 per particle\): (.*) of the whole$", t, re.M)
assert w, "no 'work per rank' line"
shares = [float(x) for x in w.group(1).split(" / ")]
assert len(shares) == 3 and abs(sum(shares) - 1) < 2e-3 and min(shares) > 0.2, shares  # (balanced)
PY
set +e
"$PFSPH" check "$CASE" --threads $THREADS --set time.max_steps=2 --ranks 100 > /dev/null 2> check-ranks.err
rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "run on at most [0-9]* ranks" check-ranks.err ||
  { cat check-ranks.err >&2; fail "pfsph check --ranks 100: exit $rc, expected 2 with 'run on at most N ranks'"; }
# One rank is "1 rank", and the axis that would take more is named (the column: 0.02 m
# across x and y, 0.27 m along z).
set +e
"$PFSPH" check "$SRC/tests/data/e2e-column.toml" --ranks 2 --set 'run.decomposition_axis="x"' > /dev/null 2> check-axis.err
rc=$?
set -e
[[ $rc -eq 2 ]] && grep -qF "run on at most 1 rank along x; another axis allows more (run.decomposition_axis: z allows 15 ranks)" check-axis.err ||
  { cat check-axis.err >&2; fail "pfsph check --ranks 2 along x of the column: exit $rc, expected 2 naming z"; }

# ---------------------------------------------------------------- pfsph run
step "pfsph run ($STEPS steps)"
SNAP_EVERY=4e-4
RUN_ARGS=(--threads "$THREADS" --set "time.max_steps=$STEPS" --set "output.snapshot_every=$SNAP_EVERY")
set +e
"$PFSPH" run "$CASE" --out run1 "${RUN_ARGS[@]}" > run1.out 2> run1.err
rc=$?
set -e
[[ $rc -eq 0 ]] || { cat run1.err >&2; fail "pfsph run exited with $rc, expected 0"; }
grep -q "finished: $STEPS steps" run1.err || { cat run1.err >&2; fail "pfsph run: no 'finished: $STEPS steps' summary on stderr"; }
for f in case.toml overrides.txt series.csv run.json snapshots.pvd checkpoint.bin snapshots; do
  [[ -e "run1/$f" ]] || fail "run1/$f is missing after the run"
done
cmp -s "$CASE" run1/case.toml || fail "run1/case.toml differs from the case file"
printf '%s\n' time.max_steps=$STEPS output.snapshot_every=$SNAP_EVERY | cmp -s - run1/overrides.txt ||
  fail "run1/overrides.txt is '$(cat run1/overrides.txt)', expected the two --set values, one a line"
[[ ! -e run1/unstable_state.vtu ]] || fail "a finished run wrote unstable_state.vtu"
python3 check_out.py run1 full n_fluid=$N_FLUID n_solid=$N_SOLID steps=$STEPS threads=$THREADS \
  snapshot_every=$SNAP_EVERY "version=$want_version"

# ---------------------------------------------------------------- no overwrite without --force
step "second run into the same directory"
cp run1/run.json run1.json.bak
cp run1/series.csv series.csv.bak
set +e
"$PFSPH" run "$CASE" --out run1 "${RUN_ARGS[@]}" > run2.out 2> run2.err
rc=$?
set -e
[[ $rc -eq 2 ]] || { cat run2.err >&2; fail "a second run into run1 without --force exited with $rc, expected 2"; }
grep -q -- "--restart" run2.err || { cat run2.err >&2; fail "the refusal does not suggest --restart"; }
grep -q -- "--force" run2.err || { cat run2.err >&2; fail "the refusal does not mention --force"; }
grep -q "run1" run2.err || { cat run2.err >&2; fail "the refusal does not name the directory"; }
cmp -s run1/run.json run1.json.bak || fail "the refused run changed run1/run.json"
cmp -s run1/series.csv series.csv.bak || fail "the refused run changed run1/series.csv"

step "--force overwrites"
# Leftovers of an earlier run that the new one would not overwrite, and a file of the user's.
touch run1/unstable_state.vtu run1/checkpoint.prev.bin run1/snapshots/snap_999999.vtu
echo "mine" > run1/notes.txt
"$PFSPH" run "$CASE" --out run1 --force --quiet --threads $THREADS --set time.max_steps=5 2> force.err ||
  { cat force.err >&2; fail "pfsph run --force exited with $?"; }
python3 - run1 <<'PY' || fail "run1 after --force does not describe the new 5-step run"
import json, os, sys, xml.etree.ElementTree as ET
out = sys.argv[1]
rj = json.load(open(os.path.join(out, "run.json")))
assert rj["status"] == "finished" and rj["step"] == 5 and rj["case"]["time"]["max_steps"] == 5, rj["step"]
ov = open(os.path.join(out, "overrides.txt")).read()
assert ov == "time.max_steps=5\n", ov
ents = [(float(d.get("timestep")), d.get("file")) for d in ET.parse(os.path.join(out, "snapshots.pvd")).getroot().iter("DataSet")]
assert ents[-1][0] == rj["time"] and all(t <= rj["time"] for t, _ in ents), ents
PY
python3 check_out.py run1 force n_fluid=$N_FLUID n_solid=$N_SOLID steps=5
for f in unstable_state.vtu checkpoint.prev.bin snapshots/snap_999999.vtu; do
  [[ ! -e run1/$f ]] || fail "--force left the earlier run's $f in run1"
done
listed=$(sed -n 's/.*file="\([^"]*\)".*/\1/p' run1/snapshots.pvd | sort | tr '\n' ' ')
found=$(cd run1 && ls snapshots/*.vtu | sort | tr '\n' ' ')
[[ "$listed" == "$found" ]] || fail "after --force run1/snapshots holds '$found', the .pvd lists '$listed'"
[[ "$(cat run1/notes.txt)" == "mine" ]] || fail "--force removed or changed a file pfsph did not write"

# ---------------------------------------------------------------- default output directory
step "default output directory out/<case name>"
mkdir cwd
(cd cwd && "$PFSPH" run "$CASE" --quiet --threads $THREADS --set time.max_steps=2) ||
  fail "pfsph run without --out exited with $?"
[[ -f cwd/out/e2e-tiny/run.json && -f cwd/out/e2e-tiny/series.csv ]] ||
  fail "pfsph run without --out did not write to out/e2e-tiny (found: $(cd cwd && find . -maxdepth 3 | tr '\n' ' '))"

# ---------------------------------------------------------------- output.solids_every_snapshot = false
step "output.solids_every_snapshot = false"
"$PFSPH" run "$CASE" --out nosolids --quiet --threads $THREADS --set time.max_steps=30 \
  --set output.snapshot_every=2e-4 --set output.solids_every_snapshot=false 2> nosolids.err ||
  { cat nosolids.err >&2; fail "run with output.solids_every_snapshot=false exited with $?"; }
mapfile -t snaps < <(sed -n 's/.*file="\([^"]*\)".*/\1/p' nosolids/snapshots.pvd)
[[ ${#snaps[@]} -ge 3 ]] || fail "nosolids: expected >= 3 snapshots, .pvd lists ${#snaps[@]}"
mapfile -t npts < <(cd nosolids && python3 ../check_out.py --vtu-points "${snaps[@]}")
[[ ${npts[0]} -eq $N_TOTAL ]] || fail "nosolids: the first snapshot has ${npts[0]} points, expected all $N_TOTAL"
for k in $(seq 1 $((${#snaps[@]} - 1))); do
  [[ ${npts[$k]} -eq $N_FLUID ]] ||
    fail "output.solids_every_snapshot = false: ${snaps[$k]} has ${npts[$k]} points, expected only the $N_FLUID fluid particles (docs/case-format.md: solids only in the first snapshot)"
done

# ---------------------------------------------------------------- time.end and snapshot times
# The simulated time is a running sum of the steps; a target a hair past a multiple of dt
# (1e-7 of the run here; rounding gives 2e-11 after 1e6 steps) is reached by that step and
# does not cost one more (src/sim/runner.cpp, time_slack), while 1 % of a step past it does.
step "time.end and output.snapshot_every just past a multiple of a fixed step"
for want in 7:7.0000007e-5 8:7.07e-5; do
  n=${want%%:*} end=${want#*:}
  "$PFSPH" run "$CASE" --out "end$n" --quiet --threads $THREADS --set time.max_steps=0 --set time.dt=1e-5 \
    --set time.end=$end --set output.snapshot_every=3.0000003e-5 2> "end$n.err" ||
    { cat "end$n.err" >&2; fail "run with time.end=$end exited with $?"; }
  python3 - "end$n" "$n" <<'PY' || fail "time.end=$end: not $n steps, or snapshots not at steps 0, 3, 6 (and the last)"
import json, os, sys, xml.etree.ElementTree as ET
out, n = sys.argv[1], int(sys.argv[2])
rj = json.load(open(os.path.join(out, "run.json")))
assert rj["step"] == n, (rj["step"], n)
times = [float(d.get("timestep")) for d in ET.parse(os.path.join(out, "snapshots.pvd")).getroot().iter("DataSet")]
steps = [round(t / 1e-5, 6) for t in times]
assert steps == [0, 3, 6, n], (steps, n)
PY
done

echo "PASS: cli_run"
