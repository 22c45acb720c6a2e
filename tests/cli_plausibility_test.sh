#!/usr/bin/env bash
# End to end: finite but implausible values that used to pass quietly (the plausibility
# report). A run takes at least one step, however large the step against time.end; check
# warns about a fixed time.dt above the stable step, a snapshot interval that writes one
# every step, an inflow rate its box cannot place, and a small h (not as an empty domain).
#
# Usage (ctest does this): bash tests/cli_plausibility_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-plausibility "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
has() {  # has FILE REGEX
  grep -Eq -- "$2" "$1" || { cat "$1" >&2; fail "$1 does not match /$2/"; }
}

step "(1) time.end below a thousandth of the step: the run takes one step, not 0"
expect_rc 0 short-end "$PFSPH" run "$CASE" --out short-end --threads 1 --set time.max_steps=0 --set time.end=1e-9
has short-end.err "finished: 1 steps"
python3 -c "import json,sys; j=json.load(open('short-end/run.json')); sys.exit(0 if j['step'] == 1 and j['status'] == 'finished' else 1)" ||
  fail "(1) run.json does not say finished after 1 step"
expect_rc 0 short-end-check "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=0 --set time.end=1e-9
has short-end-check.out "^steps to the end: 1$"

step "(2) time.dt = 10 s (10^4 time.end): one step, which goes unstable; the loader warns"
expect_rc 3 huge-dt timeout 120 "$PFSPH" run "$CASE" --out huge-dt --threads 1 --set time.max_steps=0 \
  --set time.end=1e-3 --set time.dt=10
has huge-dt.err "run stopped at t = 10 s, step 1"
has huge-dt.err "warning: .*time.dt = 10 s is .* times the acoustic limit of the Navier-Stokes step, 2.28e-05 s"

step "(3) a fixed time.dt 8.8 times the acoustic limit: check warns, naming time.dt and the limit"
expect_rc 0 big-dt "$PFSPH" check "$CASE" --threads 1 --set time.dt=2e-4 --set time.max_steps=3
has big-dt.err "warning: .*time.dt = 0.0002 s is 8.77 times the acoustic limit"
expect_rc 0 ok-dt "$PFSPH" check "$CASE" --threads 1 --set time.dt=2e-5 --set time.max_steps=3
if grep -q "acoustic limit" ok-dt.err; then cat ok-dt.err >&2; fail "(3) a step below the limit was warned about"; fi

step "(4) output.snapshot_every below the step: check says how many snapshots and how big"
expect_rc 0 snaps "$PFSPH" check "$CASE" --threads 1 --set output.snapshot_every=1e-9
has snaps.err "warning: .*output.snapshot_every = 1e-09 s is below the time step .* every step writes one: about 202 snapshots of 0.537 MB, 0.108 GB in all"
expect_rc 0 snaps-many "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=1000000
has snaps-many.err "warning: .*writes more than 10000 snapshots"
expect_rc 0 snaps-ok "$PFSPH" check "$CASE" --threads 1
if grep -q "snapshot_every" snaps-ok.err; then cat snaps-ok.err >&2; fail "(4) the shipped interval was warned about"; fi

step "(5) an inflow Q its box cannot place: check warns and caps the estimate at the box's sites"
expect_rc 0 big-q "$PFSPH" check "$SRC/tests/data/e2e-inflow.toml" --threads 1 --set inflow.top.Q=1e-4
has big-q.err "warning: .*inflow 'top' requests up to [0-9.e+]+ particles a step \(inflow.top.Q up to 0.0001 m\^3/s .*more than the 192 sites of its box"
has big-q.out "at most the box's sites every step: less than requested"
expect_rc 0 ok-q "$PFSPH" check "$SRC/tests/data/e2e-inflow.toml" --threads 1
if grep -q "sites of its box" ok-q.err; then cat ok-q.err >&2; fail "(5) the shipped rate was warned about"; fi
expect_rc 2 inf-q "$PFSPH" check "$SRC/tests/data/e2e-inflow.toml" --threads 1 --set inflow.top.Q=1e300 --set time.end=1e-3
has inf-q.err "key 'inflow.top.Q': requests .* more than the 2\^40"

step "(6) h = 1.2 dx: warned as too few neighbours; h = dx refused"
expect_rc 0 small-h "$PFSPH" check "$CASE" --threads 1 --set particles.h=2.4e-4 --set time.max_steps=3
has small-h.err "warning: .*particles.h gives h = 1.2 dx: a particle of the lattice has only 6 neighbours"
expect_rc 2 h-dx "$PFSPH" check "$CASE" --threads 1 --set particles.h=2e-4
has h-dx.err "key 'particles.h': expected h > dx"

step "(7) a step that no run could take to the end names the limit that gives it, and its keys"
expect_rc 2 big-g "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=0 --set time.end=1 --set "gravity.g=[0,-1e30,0]"
has big-g.err "it comes from the force limit 0.25 sqrt\(\(h/3\)/\|a\|\) of the Navier-Stokes step, at an acceleration of 1e\+30 m/s\^2 .*gravity.g, the pressures of fluid.c, gamma, pressure_floor"
expect_rc 2 big-c "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=0 --set time.end=1 --set fluid.c=1e200
has big-c.err "it comes from the acoustic limit 0.25 \(h/3\)/c of the Navier-Stokes step \(particles.h or h_factor, fluid.c; time.dt_safety\)"

step "(8) schedules: the dt warning takes c and mu at their worst time; check counts a dt schedule's steps, and an auto step's under a c schedule"
expect_rc 0 dt-c-sched "$PFSPH" check "$CASE" --threads 1 --set time.dt=2e-5 --set time.max_steps=3 \
  --set "fluid.c={ schedule = [[0, 2.5], [1e-3, 10]] }"
has dt-c-sched.err "warning: .*time.dt = 2e-05 s is 3.51 times the acoustic limit .*at t = 0.001 s of the schedules"
# steps_agree LABEL --set ...: check's "steps to the end" is the step count the run then takes.
steps_agree() {
  local label=$1
  shift
  expect_rc 0 "$label" "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=0 "$@"
  expect_rc 0 "$label-run" "$PFSPH" run "$CASE" --out "$label" --threads 1 --quiet --set time.max_steps=0 "$@"
  local steps
  steps=$(python3 -c "import json; print(json.load(open('$label/run.json'))['step'])")
  has "$label.out" "^steps to the end: $steps$"
}
steps_agree dt-sched --set time.end=1e-3 --set "time.dt={ schedule = [[0, 1e-7], [1e-4, 2e-5]] }"
# "auto" with a c schedule: the acoustic limit follows it (the count had taken t = 0's step)
steps_agree c-sched --set time.end=4e-3 --set "fluid.c={ schedule = [[0, 2.5], [2e-3, 10.0]] }"

step "(8b) an auto step the viscous limit sets warns at time.dt_safety above 0.25"
expect_rc 0 visc "$PFSPH" check "$CASE" --threads 1 --set fluid.mu=10
has visc.err "warning: .*the viscous limit rho0 h\^2/\(9 mu\) = 5.198e-06 s is below the acoustic one \(2.28e-05 s\) at fluid.mu = 10 Pa s: .*time.dt_safety = 0.25 or less"
expect_rc 0 visc-safe "$PFSPH" check "$CASE" --threads 1 --set fluid.mu=10 --set time.dt_safety=0.25
! grep -q "viscous limit rho0" visc-safe.err || fail "(8b) warned at dt_safety 0.25: $(cat visc-safe.err)"

step "(8c) a Richards-only column wetted from a held head: check's two step counts bracket the run's"
# (the step fell from 0.32 s to 0.024 s as the matrix above the held bottom saturated: 10 times
# the initial state's steps; check printed only those)
# (the shared column, run 300 s without snapshots)
sed -e 's/^end = 20.0$/end = 300.0/' -e 's/^snapshot_every = 5.0$/snapshot_every = 0/' "$SRC/tests/data/e2e-column.toml" > column.toml
grep -q "^end = 300.0$" column.toml || fail "(8c) e2e-column.toml's end is no longer 20.0"
expect_rc 0 col-check "$PFSPH" check column.toml --threads 1
expect_rc 0 col-run "$PFSPH" run column.toml --out col --threads 1 --quiet
first=$(sed -n 's/^steps to the end: \([0-9]*\)$/\1/p' col-check.out)
wet=$(sed -n 's/^time step of the matrix saturated throughout: .* (\([0-9]*\) steps to the end)$/\1/p' col-check.out)
ran=$(python3 -c "import json; print(json.load(open('col/run.json'))['step'])")
[[ -n "$first" && -n "$wet" ]] || { cat col-check.out >&2; fail "(8c) check printed no saturated step count"; }
(( first < ran && ran <= wet )) || fail "(8c) the run took $ran steps, outside check's $first to $wet"
has col-check.out "^estimated run time: .* at the initial state's time step to .* saturated throughout \(the Richards-only step follows the matrix's state: .* grows where it dries"
! grep -q "held-head" col-check.err || fail "(8c) warned of the held bottom that touches the column: $(cat col-check.err)"
# A held bottom 5 cm below the column (a gap): it holds its head and feeds nothing; check and
# run say so, and run.json lists it
expect_rc 0 col-gap "$PFSPH" check column.toml --threads 1 --set 'body.column.lo=[0.0,0.0,0.05]'
has col-gap.err "warning: column.toml: no held-head particle \(fixed_head: 'held-bottom' \(line [0-9]+\)\) has a free porous particle within h = 0.0171 m"
expect_rc 0 col-gap-run "$PFSPH" run column.toml --out col-gap --threads 1 --quiet --set 'body.column.lo=[0.0,0.0,0.05]' --set time.max_steps=2
has col-gap-run.err "no held-head particle"
python3 -c "import json,sys; sys.exit(0 if any('no held-head particle' in w for w in json.load(open('col-gap/run.json'))['warnings']) else 1)" ||
  fail "(8c) run.json does not list the held-head warning"
# A fixed step beyond 1000 of the saturated matrix's bounds (the most pieces a step is split into)
expect_rc 0 col-dt "$PFSPH" check column.toml --threads 1 --set time.dt=100
has col-dt.err "warning: .*time.dt = 100 s is 4.11e\+03 times the Richards exchange's step bound of the matrix saturated throughout \(0.02434 s.*at most 1000 pieces.*give time.dt = 24.3 s or less"
expect_rc 0 col-dt-ok "$PFSPH" check column.toml --threads 1 --set time.dt=20
! grep -q "Richards exchange's step bound" col-dt-ok.err || fail "(8c) warned at time.dt = 20 s: $(cat col-dt-ok.err)"

step "(8d) no water: a Navier-Stokes case without a fluid body or a source is warned of by check and run, not export"
cat > dry.toml <<'TOML'
[domain]
lo = [0.0, 0.0, 0.0]
hi = [2.0e-3, 2.0e-3, 2.0e-3]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
s_ff = 1.0e-5
[[material]]
name = "wall"
[time]
max_steps = 1
[[body]]
name = "floor"
kind = "solid"
material = "wall"
lo = [0.0, 0.0, 0.0]
hi = [2.0e-3, 1.0e-3, 2.0e-3]
TOML
expect_rc 0 dry-check "$PFSPH" check dry.toml --threads 1
has dry-check.err "warning: dry.toml: no fluid body and no \[\[inflow\]\]: the run has no water to move"
expect_rc 0 dry-export "$PFSPH" export dry.toml --out dry.csv
! grep -q "no fluid body" dry-export.err || fail "(8d) export warned of no water: $(cat dry-export.err)"
! grep -q "no fluid body" col-check.err || fail "(8d) a Richards-only case warned of no water"

step "(9) --quiet drops the progress, not the warnings; run.json lists them"
expect_rc 0 quiet-warn "$PFSPH" run "$CASE" --out quiet-warn --threads 1 --quiet --set time.dt=2.3e-5 --set time.max_steps=2
has quiet-warn.err "warning: .*time.dt = 2.3e-05 s is 1.01 times the acoustic limit"
python3 -c "import json,sys; w=json.load(open('quiet-warn/run.json'))['warnings']; sys.exit(0 if any('acoustic limit' in x for x in w) else 1)" ||
  fail "(9) run.json does not list the warning"

step "(10) a --set of a whole table: the keys it leaves out are named"
expect_rc 0 table-set "$PFSPH" check "$CASE" --threads 1 --set 'output={snapshot_every=1e-3}'
has table-set.err "warning: .*--set output=\{snapshot_every=1e-3\}: replaces the table 'output' whole, so its 'checkpoint_every', 'series_every' no longer hold the values they had"
has table-set.err "to change single keys: --set output.<key>=value"
expect_rc 0 table-set-all "$PFSPH" check "$CASE" --threads 1 \
  --set 'output={snapshot_every=1e-3, series_every=10, checkpoint_every=50}'
! grep -q "replaces the table" table-set-all.err || fail "(10) a table --set that keeps every key was warned of"
# (an error a dropped key causes names the --set beside the file's line)
expect_rc 2 table-error "$PFSPH" check "$CASE" --threads 1 --set 'particles={dx=2e-4}'
has table-error.err "key 'particles.h': required, .*\(note: .*--set particles=\{dx=2e-4\}: replaces the table 'particles' whole, so its 'h', 'rho0'"
# (on a restart: what the restart's own table --set drops, an earlier --set's value too, is
# said once, and the earlier value is not listed as in force; the next restart says nothing)
expect_rc 0 table-leg1 "$PFSPH" run "$CASE" --out table-run --threads 1 --quiet --set time.max_steps=4 --set output.checkpoint_every=2
expect_rc 0 table-leg2 "$PFSPH" run --restart table-run --threads 1 --set time.max_steps=6 --set 'output={snapshot_every=1e-3, series_every=10}'
has table-leg2.err "replaces the table 'output' whole, so its 'checkpoint_every' no longer holds the value it had"
! grep -q "in force from earlier --set values" table-leg2.err || fail "(10) the replaced output.checkpoint_every was listed in force: $(cat table-leg2.err)"
expect_rc 0 table-leg3 "$PFSPH" run --restart table-run --threads 1 --set time.max_steps=8
! grep -q "replaces the table" table-leg3.err || fail "(10) the earlier leg's table --set was warned of again: $(cat table-leg3.err)"
has table-leg3.err "in force from earlier --set values \(table-run/overrides.txt\): output=\{snapshot_every=1e-3, series_every=10\}$"

step "(11) a porous material no body uses: no remark that the Richards stage runs more often"
{ cat "$CASE"; printf '\n[[material]]\nname = "unused-sandstone"\nporous = true\ntheta_s = 0.186\ntheta_r = 0.01\nK_s = 6.39e-6\nS_s = 3.09e-6\nvg_alpha = 1.0\nvg_n = 2.0\n'; } > unused-porous.toml
expect_rc 0 unused-porous "$PFSPH" check unused-porous.toml --threads 1
has unused-porous.out "^estimated run time: "
! grep -q "Richards stage" unused-porous.out || fail "(11) the Richards remark for a matrix no body has: $(cat unused-porous.out)"

step "(12) a start speed far from incompressible (an inflow's velocity, a fluid body's): check warns with the Mach number"
INFLOW="$SRC/tests/data/e2e-inflow.toml"
expect_rc 0 fast-inflow "$PFSPH" check "$INFLOW" --threads 1 --set 'inflow.top.velocity=[0.0, -5.0, 0.0]'
has fast-inflow.err "warning: .*key 'inflow.top.velocity': a speed of 5 m/s is 1.11 times the sound speed fluid.c = 4.5 m/s \(supersonic\).*Ma\^2 = 1.2 of rho0"
expect_rc 0 slow-inflow "$PFSPH" check "$INFLOW" --threads 1
! grep -q "times the sound speed" slow-inflow.err || fail "(12) the shipped inflow (0.22 c) was warned of: $(cat slow-inflow.err)"
expect_rc 0 fast-body "$PFSPH" check "$CASE" --threads 1 --set 'body.water.velocity=[1.0, 0.0, 0.0]'
has fast-body.err "warning: .*velocity': a speed of 1 m/s is 0.4 times the sound speed fluid.c = 2.5 m/s: "

step "(13) check's disk line: the snapshot and checkpoint sizes a run then writes"
expect_rc 0 disk-check "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=4 --set output.checkpoint_every=2
has disk-check.out "^disk: about 2 snapshots, .* MB for the first, .* MB each after it; checkpoints of about .* MB \(the last two kept\), about .* MB in all$"
expect_rc 0 disk-run "$PFSPH" run "$CASE" --out disk-run --threads 1 --quiet --set time.max_steps=4 --set output.checkpoint_every=2
python3 - disk-check.out disk-run <<'PY' || fail "(13) check's disk figures differ from the run's files"
import os, re, sys
line = next(l for l in open(sys.argv[1]) if l.startswith("disk:"))
first, ckpt = (float(x) * 1e6 for x in re.search(r"([0-9.e+]+) MB for the first.*checkpoints of about ([0-9.e+]+) MB", line).groups())
snap = os.path.getsize(os.path.join(sys.argv[2], "snapshots", "snap_000000.vtu"))
cp = os.path.getsize(os.path.join(sys.argv[2], "checkpoint.bin"))
print(f"check: first snapshot {first:.4g} B, checkpoint {ckpt:.4g} B; run: {snap} B, {cp} B")
# (the snapshot's arrays exactly, its XML header as 4 KB; the checkpoint's metadata as 64 KB)
sys.exit(0 if abs(first - snap) <= 0.005 * snap + 4096 and abs(ckpt - cp) <= 0.1 * cp + 65536 else 1)
PY

step "(14) a rough fracture: mated walls keep b everywhere; independent ones that cross are warned of, with the local aperture"
ROUGH="$SRC/cases/fracture-rough-small.toml"
expect_rc 0 mated "$PFSPH" check "$ROUGH" --threads 1 --set time.max_steps=2
has mated.out "^fracture 'fracture': aperture 0.002 m = 10 dx everywhere \(mated rough walls\); .*measured for flat walls only\)$"
expect_rc 0 crossing "$PFSPH" check "$ROUGH" --threads 1 --set time.max_steps=2 --set 'body.fracture.fracture.walls="independent"' \
  --set body.fracture.fracture.aperture=6e-4
has crossing.out "^fracture 'fracture': nominal aperture 0.0006 m = 3 dx between independent rough walls; the local aperture .* closed \(the walls touch or cross\) on [0-9.]+ %$"
has crossing.err "warning: .*fracture 'fracture': the independent walls touch or cross on [0-9.]+ % of the fracture"
! grep -q "touch or cross on" mated.err || fail "(14) mated walls warned of crossing: $(cat mated.err)"

step "(15) an inlet buffer's layer speed, u = Q spacing/(n_site V0), far from incompressible is warned of"
INFLOW="$SRC/tests/data/e2e-inflow.toml"
expect_rc 0 buffer-fast "$PFSPH" check "$INFLOW" --threads 1 --set time.max_steps=2 --set inflow.top.mode=buffer \
  --set 'inflow.top.schedule=[[0,0],[1e-5,1e-5]]'
has buffer-fast.err "warning: .*key 'inflow.top.schedule': a speed of 41.6667 m/s is 9.26 times the sound speed .*the buffer's layers move at u = Q spacing/\(n_site V0\): 41.6667 m/s at its largest Q, 1e-05 m\^3/s, with all 96 sites across the box free"
expect_rc 0 buffer-slow "$PFSPH" check "$INFLOW" --threads 1 --set time.max_steps=2 --set inflow.top.mode=buffer
! grep -q "buffer's layers move" buffer-slow.err || fail "(15) a slow buffer warned of: $(cat buffer-slow.err)"

step "(16) check --ranks N: slabs that share the work unevenly are warned of"
expect_rc 0 ranks-uneven "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=2 --ranks 5
has ranks-uneven.err "warning: .*on 5 ranks the slabs along x share the work unevenly as built \(.* of the whole; 2 of the ranks get no fluid\): the busiest rank has [0-9.]+ times the mean"
expect_rc 0 ranks-even "$PFSPH" check "$CASE" --threads 1 --set time.max_steps=2 --ranks 2
! grep -q "unevenly" ranks-even.err || fail "(16) 2 even slabs warned of: $(cat ranks-even.err)"

echo "PASS: cli_plausibility"
