#!/usr/bin/env bash
# End to end on several processes (`mpirun -np N pfsph run`, slabs along x):
#  (a) a periodic water layer flowing across the slab boundaries and the periodic face, on
#      1, 2 and 3 ranks: the same particles, positions within 1e-12 m and velocities within
#      1e-9 m/s of the one-process run after 200 steps, the same series (counts exactly,
#      the sums to a relative 1e-9); run.json names the ranks, the slabs and each rank's
#      peak memory, step-loop and stage seconds and particles (every rank builds only its
#      slab's particles);
#  (a2) the same on 2 ranks with the slabs cut along y (run.decomposition_axis);
#  (b) a closed box with walls on every side (the tiny case) on 2 ranks against 1 likewise;
#  (b2) a source and a sink on 1, 2 and 3 ranks (slabs along the flow; on 3 the slabs are
#      cut again as the water moves): the same particles, counts and balance; restarts on 2
#      and 3 ranks are bit-identical; a one-process checkpoint goes on on 2 ranks with the
#      same counts;
#  (c) two runs on 2 ranks are byte-identical (determinism);
#  (c2) and with every message cut into pieces of 1000 bytes (the way above 2 GiB), the
#      periodic flow on 2 ranks and the source and sink on 3;
#  (d) a 2-rank run stopped at step 150 and restarted on 2 ranks to 200 is byte-identical
#      to the uninterrupted one (checkpoints every 50 steps in both; one without any is
#      the same run too: tests/cli_mpi_checkpoint_test.sh); a 2-rank restart
#      of the finished run at its end runs nothing and keeps its run.json;
#  (d2) a damaged checkpoint restarted on 2 ranks: the root falls back to the previous one
#      (one warning) and the run finishes; with both damaged every rank stops with exit 2;
#  (e) SIGTERM under mpirun: every rank stops at the same step, a checkpoint is written,
#      run.json says "interrupted"; a restart on 3 ranks, and one of a one-process
#      checkpoint on 2 ranks, run on and agree with the uninterrupted run within round-off;
#  (f) the Richards stage: the tiny box with porous walls (water imbibing, desaturated
#      particles refilled or removed) and section 4's Richards-only column on 2 ranks agree
#      with one (psi and storage per particle, balance drift below 1e-11); a 2-rank restart
#      of the column is bit-identical (its whole series with the held head on rank 1), one
#      on 3 ranks has a 3-rank run's slabs;
#  (g) the commands other than `run` are refused on several ranks with exit code 2; an --out
#      that cannot be made, a CLI error and the start's wall-time stop are said once.
#
# Usage (ctest does this): bash tests/cli_mpi_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-mpi "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
# Root may run mpirun here (a CI container); oversubscribing 2 cores with 3 ranks is fine
# for a small case, and idle ranks yield so that the other tests keep their cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1)
PERIODIC="$SRC/tests/data/e2e-periodic.toml"
COMMON=(--threads 1 --quiet --set output.snapshot_every=5e-4)

# agree REF OTHER [DR DV REL]: the last snapshots hold the same particles, positions within
# DR (1e-12 m) and velocities within DV (1e-9 m/s); the series rows have equal counts and
# sums within a relative REL (1e-9).
agree() {
  python3 - "$1" "$2" "${3:-1e-12}" "${4:-1e-9}" "${5:-1e-9}" <<'PY'
import csv, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu
def fail(m): sys.exit(f"{sys.argv[1]} vs {sys.argv[2]}: {m}")
def last(d):
    snaps = sorted(os.listdir(d + "/snapshots"))
    n, t, s, a = read_vtu(f"{d}/snapshots/{snaps[-1]}", fail)
    by_id = {}
    for k, i in enumerate(a["id"]):
        by_id[i] = (a["Points"][3 * k:3 * k + 3], a["velocity"][3 * k:3 * k + 3], a["type"][k])
    return t, s, by_id
DR, DV, REL = map(float, sys.argv[3:6])
ta, sa, A = last(sys.argv[1])
tb, sb, B = last(sys.argv[2])
if sa != sb or abs(ta - tb) > REL * ta: fail(f"last snapshots at t {ta} / {tb}, step {sa} / {sb}")
if A.keys() != B.keys(): fail(f"particle ids differ ({len(A)} / {len(B)})")
dr = max(abs(x - y) for i in A for x, y in zip(A[i][0], B[i][0]))
dv = max(abs(x - y) for i in A for x, y in zip(A[i][1], B[i][1]))
if any(A[i][2] != B[i][2] for i in A): fail("particle types differ")
if dr > DR or dv > DV: fail(f"max |dr| = {dr:.3g} m, max |dv| = {dv:.3g} m/s")
ra = list(csv.DictReader(open(sys.argv[1] + "/series.csv")))
rb = list(csv.DictReader(open(sys.argv[2] + "/series.csv")))
if len(ra) != len(rb): fail(f"{len(ra)} / {len(rb)} series rows")
for x, y in zip(ra, rb):
    exact = REL <= 1e-9  # (looser: the time steps may differ in the last digits too)
    for k in ("step", "n_fluid", "n_solid") + (("time", "dt", "wall_corrections") if exact else ()):
        if x[k] != y[k]: fail(f"series {k} at step {x['step']}: {x[k]} / {y[k]}")
    for k in ("time", "dt", "kinetic_energy", "total_mass", "max_speed", "water_fluid", "n_injected",
              "injected_volume", "n_removed", "removed_volume", "escaped", "water_removed"):
        a, b = float(x[k]), float(y[k])
        if abs(a - b) > REL * max(abs(a), abs(b), 1e-300): fail(f"series {k} at step {x['step']}: {a} / {b}")
    scale = float(x["total_mass"]) * float(x["max_speed"])  # (sums near zero: against |p|'s scale)
    for k in ("momentum_x", "momentum_y", "momentum_z", "water_drift"):
        if abs(float(x[k]) - float(y[k])) > REL * (scale if k != "water_drift" else 1.0):
            fail(f"series {k} at step {x['step']}: {x[k]} / {y[k]}")
print(f"agree: max |dr| = {dr:.3g} m, max |dv| = {dv:.3g} m/s over {len(A)} particles, {len(ra)} series rows")
PY
}

step "(a) periodic flow on 1, 2 and 3 ranks"
expect_rc 0 p1 "$PFSPH" run "$PERIODIC" --out p1 "${COMMON[@]}"
for n in 2 3; do
  expect_rc 0 p$n "${MPIRUN[@]}" -np $n "$PFSPH" run "$PERIODIC" --out p$n "${COMMON[@]}"
  agree p1 p$n || fail "(a) $n ranks do not agree with one"
done
python3 - <<'PY' || fail "(a) run.json"
import json
j = json.load(open("p3/run.json"))
assert j["ranks"] == 3 and j["status"] == "finished", j.get("ranks")
d = j["decomposition"]
assert d["axis"] == "x" and len(d["bounds"]) == 4, d
b = d["bounds"]
assert b[0] == 0.0 and abs(b[3] - 6e-3) < 1e-15 and all(b[k + 1] - b[k] > 7.5e-4 for k in range(3)), b
assert j["particles"]["fluid"] == 1440 and j["particles"]["solid"] == 960, j["particles"]
m = j["memory"]  # (each rank's peak resident memory, and their sum)
assert len(m["peak_rss_bytes_per_rank"]) == 3 and all(v > 1e6 for v in m["peak_rss_bytes_per_rank"]), m
assert abs(sum(m["peak_rss_bytes_per_rank"]) - m["peak_rss_bytes"]) < 1, m
pr = j["performance"]["per_rank"]  # (each rank's step loop, stages and particles)
assert [r["rank"] for r in pr] == [0, 1, 2], pr
assert sum(r["fluid"] for r in pr) == 1440 and sum(r["solid"] for r in pr) == 960, pr
assert all(r["fluid"] > 0 for r in pr), pr  # (the water layer spans the slabs)
assert max(r["step_seconds"] for r in pr) == j["performance"]["step_seconds"], pr
assert all(0 < sum(r["stage_seconds"].values()) <= r["step_seconds"] * 1.001 for r in pr), pr
assert json.load(open("p1/run.json"))["ranks"] == 1
PY

step "(a2) the same flow on 2 ranks cut along y (run.decomposition_axis, a closed axis)"
expect_rc 0 py2 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$PERIODIC" --out py2 "${COMMON[@]}" --set run.decomposition_axis=y
agree p1 py2 || fail "(a2) 2 ranks cut along y do not agree with one"
python3 - <<'PY' || fail "(a2) run.json"
import json
j = json.load(open("py2/run.json"))
d = j["decomposition"]
assert d["axis"] == "y" and len(d["bounds"]) == 3 and -8e-4 < d["bounds"][1] < 1.6e-3, d
assert j["case"]["run"]["decomposition_axis"] == "y", j["case"]["run"]
PY

step "(b) a closed box on 2 ranks"
expect_rc 0 c1 "$PFSPH" run "$CASE" --out c1 "${COMMON[@]}"
expect_rc 0 c2 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out c2 "${COMMON[@]}"
agree c1 c2 || fail "(b) 2 ranks do not agree with one in the closed box"

step "(b2) a source and a sink (the inflow test case, slabs along the flow) on 1, 2 and 3 ranks"
INFLOW="$SRC/tests/data/e2e-inflow.toml"
expect_rc 0 f1 "$PFSPH" run "$INFLOW" --out f1 --threads 1 --quiet
for n in 2 3; do
  expect_rc 0 f$n "${MPIRUN[@]}" -np $n "$PFSPH" run "$INFLOW" --out f$n --threads 1 --quiet
  agree f1 f$n || fail "(b2) the source and sink on $n ranks do not agree with one"
done
python3 - <<'PY' || fail "(b2) run.json's inflow and outflow reports"
import json
a, b = json.load(open("f1/run.json")), json.load(open("f3/run.json"))
assert b["decomposition"]["axis"] == "y", b["decomposition"]
assert a["inflow"] == b["inflow"] and a["outflow"] == b["outflow"] and a["escaped"] == b["escaped"], (a["outflow"], b["outflow"])
assert a["inflow"][0]["n_injected"] > 400 and a["outflow"][0]["n_removed"] > 300, (a["inflow"], a["outflow"])
# On 3 ranks the water moves down out of the upper slabs: the slabs are cut again (and the
# result stays that of one process, checked above).
assert b["decomposition"]["rebalances"] >= 1, b["decomposition"]
PY
# A 2-rank restart of it at a checkpoint step is bit-identical too.
expect_rc 0 fpart "${MPIRUN[@]}" -np 2 "$PFSPH" run "$INFLOW" --out fpart --threads 1 --quiet --set time.max_steps=100
expect_rc 0 fpart-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart fpart --threads 1 --quiet --set time.max_steps=120
cmp f2/checkpoint.bin fpart/checkpoint.bin || fail "(b2) the restarted 2-rank inflow run's checkpoint differs"
tail -n 1 f2/series.csv | cmp - <(tail -n 1 fpart/series.csv) || fail "(b2) the restarted 2-rank inflow run's last series row differs"
# And on 3 ranks, with the slabs cut again: the restart goes on with the cuts and counters
# of its checkpoint.
expect_rc 0 fpart3 "${MPIRUN[@]}" -np 3 "$PFSPH" run "$INFLOW" --out fpart3 --threads 1 --quiet --set time.max_steps=50
expect_rc 0 fpart3-restart "${MPIRUN[@]}" -np 3 "$PFSPH" run --restart fpart3 --threads 1 --quiet --set time.max_steps=120
cmp f3/checkpoint.bin fpart3/checkpoint.bin || fail "(b2) the restarted 3-rank inflow run's checkpoint differs"
tail -n 1 f3/series.csv | cmp - <(tail -n 1 fpart3/series.csv) || fail "(b2) the restarted 3-rank inflow run's last series row differs"
# A one-process checkpoint restarted on 2 ranks: the source's and sink's state and the
# counters carry on (they were dropped, and the source re-inserted what it had delivered):
# the same counts as the one-process run to the end.
expect_rc 0 fone "$PFSPH" run "$INFLOW" --out fone --threads 1 --quiet --set time.max_steps=50
expect_rc 0 fone-on-2 "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart fone --threads 1 --quiet --set time.max_steps=120
python3 - <<'PY' || fail "(b2) a one-process inflow checkpoint restarted on 2 ranks lost its state"
import csv
a, b = list(csv.DictReader(open("f1/series.csv"))), list(csv.DictReader(open("fone/series.csv")))
ra, rb = a[-1], b[-1]
assert ra["step"] == rb["step"], (ra["step"], rb["step"])
for k in ("n_fluid", "n_injected", "n_removed", "wall_corrections", "escaped"):
    assert ra[k] == rb[k], (k, ra[k], rb[k])
assert abs(float(rb["water_drift"])) < 1e-12, rb["water_drift"]
PY
# With run.skin = "auto" (the skin grows with the inflow's speed) the 2-rank restart is
# bit-identical as well: the skin and the cells of its cut come from the checkpoint.
AUTO=(--set 'run.skin="auto"')
expect_rc 0 fauto "${MPIRUN[@]}" -np 2 "$PFSPH" run "$INFLOW" --out fauto --threads 1 --quiet --set time.max_steps=120 "${AUTO[@]}"
expect_rc 0 fauto-part "${MPIRUN[@]}" -np 2 "$PFSPH" run "$INFLOW" --out fautop --threads 1 --quiet --set time.max_steps=60 "${AUTO[@]}"
expect_rc 0 fauto-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart fautop --threads 1 --quiet --set time.max_steps=120
cmp fauto/checkpoint.bin fautop/checkpoint.bin || fail "(b2) the restarted 2-rank inflow run with the auto skin differs"
python3 - <<'PY' || fail "(b2) the auto skin did not grow"
import json
p = json.load(open("fauto/run.json"))["performance"]
assert p["largest_skin"] > 0.05, p
PY

step "(c) two runs on 2 ranks are byte-identical"
expect_rc 0 p2b "${MPIRUN[@]}" -np 2 "$PFSPH" run "$PERIODIC" --out p2b "${COMMON[@]}"
cmp p2/series.csv p2b/series.csv || fail "(c) series.csv differs between two 2-rank runs"
for f in p2/snapshots/*.vtu; do
  cmp "$f" "p2b/snapshots/$(basename "$f")" || fail "(c) $f differs between two 2-rank runs"
done

step "(c2) messages cut into pieces (as above 2 GiB) change nothing"
# PFSPH_MPI_MESSAGE_BYTES=1000: every halo message, rebalance and broadcast larger than
# 1000 bytes goes in pieces (core/communicator.cpp), the way one above 2^31 - 1 bytes must.
expect_rc 0 p2c env PFSPH_MPI_MESSAGE_BYTES=1000 "${MPIRUN[@]}" -x PFSPH_MPI_MESSAGE_BYTES -np 2 "$PFSPH" run "$PERIODIC" --out p2c "${COMMON[@]}"
cmp p2/series.csv p2c/series.csv || fail "(c2) series.csv differs with messages in pieces"
for f in p2/snapshots/*.vtu; do
  cmp "$f" "p2c/snapshots/$(basename "$f")" || fail "(c2) $f differs with messages in pieces"
done
# (the source and sink on 3 ranks: the slabs are cut again, its particles sent rank to rank)
expect_rc 0 f3c env PFSPH_MPI_MESSAGE_BYTES=1000 "${MPIRUN[@]}" -x PFSPH_MPI_MESSAGE_BYTES -np 3 "$PFSPH" run "$INFLOW" --out f3c --threads 1 --quiet
cmp f3/series.csv f3c/series.csv || fail "(c2) the 3-rank inflow run's series.csv differs with messages in pieces"
cmp f3/checkpoint.bin f3c/checkpoint.bin || fail "(c2) the 3-rank inflow run's checkpoint differs with messages in pieces"
expect_rc 0 p2w env PFSPH_MPI_MESSAGE_BYTES=0x10 "${MPIRUN[@]}" -x PFSPH_MPI_MESSAGE_BYTES -np 2 "$PFSPH" run "$PERIODIC" --out p2w "${COMMON[@]}" --set time.max_steps=5
grep -q "PFSPH_MPI_MESSAGE_BYTES = '0x10' ignored: expected a whole number of bytes from 1 to 2147483647" p2w.err ||
  fail "(c2) a bad PFSPH_MPI_MESSAGE_BYTES is not warned of"

step "(d) a 2-rank restart is bit-identical"
K=(--set output.checkpoint_every=50)
expect_rc 0 full "${MPIRUN[@]}" -np 2 "$PFSPH" run "$PERIODIC" --out full "${COMMON[@]}" "${K[@]}"
expect_rc 0 part "${MPIRUN[@]}" -np 2 "$PFSPH" run "$PERIODIC" --out part "${COMMON[@]}" "${K[@]}" --set time.max_steps=150
expect_rc 0 part-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart part --threads 1 --quiet --set time.max_steps=200
cmp full/checkpoint.bin part/checkpoint.bin || fail "(d) the last checkpoints differ"
cmp full/series.csv part/series.csv || fail "(d) series.csv differs"
python3 - <<'PY' || fail "(d) snapshots differ"
import filecmp, xml.etree.ElementTree as ET
def pvd(d): return {float(e.get("timestep")): e.get("file") for e in ET.parse(d + "/snapshots.pvd").getroot().iter("DataSet")}
a, b = pvd("full"), pvd("part")
assert set(a) <= set(b), (sorted(a), sorted(b))
for t, f in a.items():
    assert filecmp.cmp("full/" + f, "part/" + b[t], shallow=False), (t, f)
PY
# (the restart above took series.csv's row at step 150 from the root, an integer on every rank)
# A restart of the finished run at its end on 2 ranks runs nothing and keeps run.json: every
# rank takes run.json's status from the root.
cp full/run.json full.run.json
expect_rc 0 full-again timeout 120 "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart full --threads 1 --quiet
cmp -s full.run.json full/run.json || fail "(d) a 2-rank restart at a finished run's end rewrote run.json"

step "(d2) a damaged checkpoint on 2 ranks: the root falls back to the previous one, or all stop"
# The root verifies the checkpoint and names the file every rank then reads its share of.
cp -r full dmg
printf '\xff\xff\xff\xff' | dd of=dmg/checkpoint.bin bs=1 seek=4000 conv=notrunc status=none
expect_rc 0 dmg-restart timeout 120 "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart dmg --threads 1 --set time.max_steps=250
[[ $(grep -c "falling back to" dmg-restart.err) -eq 1 ]] || fail "(d2) the fallback warning is not printed once: $(cat dmg-restart.err)"
python3 -c "import json; j = json.load(open('dmg/run.json')); assert j['status'] == 'finished' and j['step'] == 250, (j['status'], j['step'])" ||
  fail "(d2) the restart from the previous checkpoint did not finish"
cp -r full dmg2
printf '\xff\xff\xff\xff' | dd of=dmg2/checkpoint.bin bs=1 seek=4000 conv=notrunc status=none
printf '\xff\xff\xff\xff' | dd of=dmg2/checkpoint.prev.bin bs=1 seek=4000 conv=notrunc status=none
expect_rc 2 dmg2-restart timeout 120 "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart dmg2 --threads 1
[[ $(grep -c "cannot load checkpoint" dmg2-restart.err) -eq 1 ]] || fail "(d2) not one error naming both files: $(cat dmg2-restart.err)"

step "(e) SIGTERM on 2 ranks, restarts on other rank counts"
"${MPIRUN[@]}" -np 2 "$PFSPH" run "$PERIODIC" --out intr --threads 1 --set time.max_steps=1000000 > intr.out 2> intr.err &
pid=$!
for _ in $(seq 1 300); do  # wait for the first checkpoint-free steps to be running
  [[ -f intr/series.csv ]] && (( $(wc -l < intr/series.csv) > 6 )) && break
  sleep 0.1
done
kill -TERM $pid
wait $pid || true
python3 - <<'PY' || { cat intr.err >&2; fail "(e) the interrupted run"; }
import json
j = json.load(open("intr/run.json"))
assert j["status"] == "interrupted", j["status"]
assert j["step"] >= 50, j["step"]
PY
grep -qF "continue with: mpirun -np 2 pfsph run --restart intr --threads 1 (or on another number of ranks)" intr.err ||
  { cat intr.err >&2; fail "(e) no restart hint with mpirun"; }
expect_rc 0 intr-restart "${MPIRUN[@]}" -np 3 "$PFSPH" run --restart intr --threads 1 --quiet --set time.max_steps=1200
python3 -c "import json; j = json.load(open('intr/run.json')); assert j['status'] == 'finished' and j['step'] == 1200 and j['ranks'] == 3, j['status']" ||
  fail "(e) the 3-rank restart did not finish"
# One-process checkpoint (step 100) restarted on 2 ranks, against the one-process run to
# 200. The restart rebuilds at once, and wraps the particles that crossed the periodic face
# sooner than the uninterrupted run: their float pair positions round differently (about
# 1e-7 of the domain, docs/architecture.md), so the runs agree to that level, not bitwise.
expect_rc 0 one "$PFSPH" run "$PERIODIC" --out one "${COMMON[@]}" --set time.max_steps=100
expect_rc 0 one-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart one --threads 1 --quiet --set time.max_steps=200
agree p1 one 2e-7 1e-3 1e-5 || fail "(e) a one-process checkpoint continued on 2 ranks"

step "(f) the Richards stage: a coupled case and a Richards-only column on 1 and 2 ranks"
# agree_water REF OTHER DPSI DW: the last snapshots' psi and storage per particle within
# DPSI (m) and DW, the water balance's drift below 1e-11 in both.
agree_water() {
  python3 - "$1" "$2" "$3" "$4" <<'PY'
import csv, os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu
def fail(m): sys.exit(f"{sys.argv[1]} vs {sys.argv[2]}: {m}")
tol, tol_w = float(sys.argv[3]), float(sys.argv[4])
def last(d):
    snaps = sorted(os.listdir(d + "/snapshots"))
    n, t, s, a = read_vtu(f"{d}/snapshots/{snaps[-1]}", fail)
    return t, {i: (a["psi"][k], a["storage"][k]) for k, i in enumerate(a["id"])}
ta, A = last(sys.argv[1])
tb, B = last(sys.argv[2])
if abs(ta - tb) > 1e-6 * ta or A.keys() != B.keys(): fail(f"different snapshots (t {ta} / {tb}, {len(A)} / {len(B)} particles)")
dpsi = max(abs(A[i][0] - B[i][0]) for i in A)
dw = max(abs(A[i][1] - B[i][1]) for i in A)
if dpsi > tol or dw > tol_w: fail(f"max |dpsi| = {dpsi:.3g} m, max |dW| = {dw:.3g}")
for d in sys.argv[1:3]:
    rows = list(csv.DictReader(open(d + "/series.csv")))
    worst = max(abs(float(r["water_drift"])) for r in rows)
    if worst > 1e-11: fail(f"{d}: water balance drift {worst:.3g}")
    if float(rows[-1]["water_matrix"]) == float(rows[0]["water_matrix"]): fail(f"{d}: no water moved")
print(f"agree: max |dpsi| = {dpsi:.3g} m, max |dW| = {dw:.3g} over {len(A)} particles")
PY
}
# (the tiny case with its walls made porous, water imbibing into them)
sed '/^name = "wall"/a porous = true\ntheta_s = 0.3\ntheta_r = 0.05\nK_s = 1.0e-4\nS_s = 1.0e-6\nvg_alpha = 3.0\nvg_n = 2.0' "$CASE" | sed '/^material = "wall"/a psi = -0.5' > porous.toml
expect_rc 0 w1 "$PFSPH" run porous.toml --out w1 "${COMMON[@]}"
expect_rc 0 w2 "${MPIRUN[@]}" -np 2 "$PFSPH" run porous.toml --out w2 "${COMMON[@]}"
# (on 2 ranks the Richards pair distances come from double positions, as on one process
# with periodic images, instead of the float pair positions: the two agree to float
# rounding, which the flow carries on as in (e))
agree w1 w2 2e-7 1e-3 1e-4 || fail "(f) the coupled case on 2 ranks does not agree with one"
# (a fluid particle's Theta_f may cross the refill threshold 0.99 a step sooner on one: its
# refill then comes a step sooner, and its Theta_f differs by a step's uptake, 1e-3 here)
agree_water w1 w2 1e-4 5e-3 || fail "(f) the coupled case's water on 2 ranks"
COLUMN="$SRC/validation/cases/richards-column.toml"
CW=(--threads 1 --quiet --set output.snapshot_every=0 --set output.checkpoint_every=100)
expect_rc 0 col1 "$PFSPH" run "$COLUMN" --out col1 "${CW[@]}" --set time.max_steps=400
expect_rc 0 col2 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$COLUMN" --out col2 "${CW[@]}" --set time.max_steps=400
agree_water col1 col2 1e-6 1e-6 || fail "(f) the Richards-only column on 2 ranks does not agree with one"
python3 -c "import json; d = json.load(open('col2/run.json'))['decomposition']; assert d['axis'] == 'z', d" ||
  fail "(f) the column is not cut along its length"
# A 2-rank restart of the column at a checkpoint step is bit-identical.
expect_rc 0 colp "${MPIRUN[@]}" -np 2 "$PFSPH" run "$COLUMN" --out colp "${CW[@]}" --set time.max_steps=300
expect_rc 0 colp-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart colp --threads 1 --quiet --set time.max_steps=400
cmp col2/checkpoint.bin colp/checkpoint.bin || fail "(f) the restarted 2-rank column's checkpoint differs"
tail -n 1 col2/series.csv | cmp - <(tail -n 1 colp/series.csv) || fail "(f) the restarted 2-rank column's last series row differs"
# The held head at the top, on rank 1: its boundary inflow accumulates there, and the
# restart gives each rank its own accumulators back (before, rank 1 restarted at 0 and the
# root held the total: water_boundary_in differed in its last digits), so the whole series
# is byte-identical.
TOP=(--set output.series_every=20 --set 'domain.lo=[0,0,0]' --set 'domain.hi=[0.5,0.5,2.1]'
  --set 'body.held-bottom.lo=[0,0,2.0]' --set 'body.held-bottom.hi=[0.5,0.5,2.1]')
expect_rc 0 top2 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$COLUMN" --out top2 "${CW[@]}" "${TOP[@]}" --set time.max_steps=400
expect_rc 0 topp "${MPIRUN[@]}" -np 2 "$PFSPH" run "$COLUMN" --out topp "${CW[@]}" "${TOP[@]}" --set time.max_steps=300
expect_rc 0 topp-restart "${MPIRUN[@]}" -np 2 "$PFSPH" run --restart topp --threads 1 --quiet --set time.max_steps=400
cmp top2/series.csv topp/series.csv || fail "(f) the restarted 2-rank column held at the top: series.csv differs"
# The column with an impermeable block beside its upper half, its 2-rank checkpoint (step
# 300) restarted on 3 ranks: the slabs come from the file's coordinates and each particle's
# work (kind and material: a porous solid weighs the Richards stage, the block 0.02), the
# same cuts as a fresh 3-rank run (nothing moves); weighed alike, the cuts would rise.
sed '0,/^hi = \[0.5, 0.5, 2.0\]/s//hi = [1.0, 0.5, 2.0]/' "$COLUMN" > glass.toml
printf '\n[[material]]\nname = "glass"\n\n[[body]]\nname = "glass"\nkind = "solid"\nmaterial = "glass"\nlo = [0.5, 0.0, 1.0]\nhi = [1.0, 0.5, 2.0]\n' >> glass.toml
expect_rc 0 g3r-start "${MPIRUN[@]}" -np 2 "$PFSPH" run glass.toml --out g3r "${CW[@]}" --set time.max_steps=300
expect_rc 0 g3r "${MPIRUN[@]}" -np 3 "$PFSPH" run --restart g3r --threads 1 --quiet --set time.max_steps=400
expect_rc 0 g3 "${MPIRUN[@]}" -np 3 "$PFSPH" run glass.toml --out g3 "${CW[@]}" --set time.max_steps=400
python3 -c "
import json
a, b = (json.load(open(d + '/run.json'))['decomposition'] for d in ('g3', 'g3r'))
assert a['axis'] == 'z' and a['bounds'] == b['bounds'] and len(a['bounds']) == 4, (a, b)
assert a['bounds'][1] < 0.8 and a['bounds'][2] < 1.4, a  # (weighed alike: 0.94 and 1.49)" ||
  fail "(f) the 3-rank restart's slabs differ from a 3-rank run's"

step "(g) refused on several ranks"
expect_rc 2 check-mpi "${MPIRUN[@]}" -np 2 "$PFSPH" check "$CASE"
grep -q "only \`pfsph run\` runs on several processes" check-mpi.err || fail "(g) check: no message"
# An --out the root cannot create (a path under a file): every rank stops, none waits for
# the root (rank 1 spun for ever), and the message comes once; so does a CLI error's.
: > not-a-dir
expect_rc 2 out-under-file timeout 60 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out not-a-dir/sub --threads 1 --quiet
[[ $(grep -c "pfsph: error: --out not-a-dir/sub" out-under-file.err) -eq 1 ]] || { cat out-under-file.err >&2; fail "(g) --out under a file: not one message"; }
expect_rc 2 cli-once timeout 60 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --bogus --threads 1 --quiet
[[ $(grep -c "bogus" cli-once.err) -eq 1 ]] || { cat cli-once.err >&2; fail "(g) a CLI error printed more than once"; }
# (a wall-time limit the start uses up: every rank stops, the message comes once)
expect_rc 2 wall-once timeout 60 "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out wall-once --threads 1 --max-wall-time 0.001
[[ $(grep -c "run stopped in step 1" wall-once.err) -eq 1 && $(grep -c "last good output kept" wall-once.err) -eq 1 ]] ||
  { cat wall-once.err >&2; fail "(g) the start's wall-time stop is not said once"; }
echo "PASS"
