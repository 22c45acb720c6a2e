#!/usr/bin/env bash
# Checkpoints on several processes are a pure read of the state (2 ranks, the periodic
# layer, slabs along x, particles crossing the slab boundaries and the periodic face):
#  (a) a run that writes a checkpoint every 25 steps gives the same series.csv and
#      snapshots, byte for byte, as one that writes none (a checkpoint used to make the
#      next step rebuild the neighbour structure: the series differed from step 26 on);
#  (b) a run stopped at step 150 and restarted on 2 ranks to 400 is byte-identical to the
#      uninterrupted run without checkpoints (series.csv, every snapshot by its time);
#  (c) so is one stopped by SIGTERM at whatever step the signal meets (a scheduler's stop);
#  (d) a restart on another number of ranks says that it agrees only to round-off (float
#      precision with the Richards stage), not bit for bit; one on as many says nothing.
#
# Usage (ctest does this): bash tests/cli_mpi_checkpoint_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-mpi-checkpoint "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1 -np 2)
PERIODIC="$SRC/tests/data/e2e-periodic.toml"
COMMON=(--threads 1 --quiet --set output.snapshot_every=2e-3 --set output.series_every=1)

# same_snapshots REF OTHER: every snapshot of REF has a byte-identical one at the same
# time in OTHER (a restart's leg adds the end snapshot of its first part).
same_snapshots() {
  python3 - "$1" "$2" <<'PY'
import filecmp, sys, xml.etree.ElementTree as ET
def pvd(d): return {float(e.get("timestep")): e.get("file") for e in ET.parse(d + "/snapshots.pvd").getroot().iter("DataSet")}
a, b = pvd(sys.argv[1]), pvd(sys.argv[2])
if not set(a) <= set(b): sys.exit(f"snapshot times {sorted(a)} not all in {sorted(b)}")
for t, f in sorted(a.items()):
    if not filecmp.cmp(sys.argv[1] + "/" + f, sys.argv[2] + "/" + b[t], shallow=False):
        sys.exit(f"the snapshot at t = {t} differs ({f})")
PY
}

step "(a) writing checkpoints changes nothing"
expect_rc 0 none "${MPIRUN[@]}" "$PFSPH" run "$PERIODIC" --out none "${COMMON[@]}" \
  --set time.max_steps=400 --set output.checkpoint_every=0
expect_rc 0 every25 "${MPIRUN[@]}" "$PFSPH" run "$PERIODIC" --out every25 "${COMMON[@]}" \
  --set time.max_steps=400 --set output.checkpoint_every=25
cmp none/series.csv every25/series.csv || fail "(a) series.csv differs with a checkpoint every 25 steps"
same_snapshots none every25 || fail "(a) the snapshots differ with a checkpoint every 25 steps"

step "(b) a restart on 2 ranks continues the uninterrupted run bit for bit"
expect_rc 0 part "${MPIRUN[@]}" "$PFSPH" run "$PERIODIC" --out part "${COMMON[@]}" \
  --set time.max_steps=150 --set output.checkpoint_every=0
expect_rc 0 part-restart "${MPIRUN[@]}" "$PFSPH" run --restart part --threads 1 --quiet --set time.max_steps=400
cmp none/series.csv part/series.csv || fail "(b) the restarted run's series.csv differs"
same_snapshots none part || fail "(b) the restarted run's snapshots differ"

step "(c) stopped by SIGTERM and restarted on 2 ranks: the same run"
"${MPIRUN[@]}" "$PFSPH" run "$PERIODIC" --out intr "${COMMON[@]}" --set time.max_steps=400 \
  --set output.checkpoint_every=0 > intr.out 2> intr.err &
pid=$!
for _ in $(seq 1 600); do  # until some steps have run
  [[ -f intr/series.csv ]] && (( $(wc -l < intr/series.csv) > 5 )) && break
  sleep 0.05
done
# (to the ranks themselves, at once: mpirun passes a signal on late, after the 400 steps)
kill -TERM $(pgrep -P $pid) || true
wait $pid || true
python3 -c "import json, sys; j = json.load(open('intr/run.json')); sys.exit(0 if j['status'] == 'interrupted' and j['step'] < 400 else j['status'])" ||
  { cat intr.err >&2; fail "(c) the interrupted run"; }
expect_rc 0 intr-restart "${MPIRUN[@]}" "$PFSPH" run --restart intr --threads 1 --quiet --set time.max_steps=400
cmp none/series.csv intr/series.csv || fail "(c) the run stopped by SIGTERM and restarted differs"

step "(d) a restart on another number of ranks says what holds"
expect_rc 0 on3 "${MPIRUN[@]:0:7}" -np 3 "$PFSPH" run --restart none --threads 1 --set time.max_steps=410
err_has on3 "pfsph: note: the checkpoint was written on 2 ranks and this restart runs on 3 ranks: the run goes on correctly, but agrees with an uninterrupted run to round-off (with the Richards stage to float precision)"
expect_rc 0 on2 "${MPIRUN[@]}" "$PFSPH" run --restart every25 --threads 1 --set time.max_steps=410
err_lacks on2 "note:"
echo "PASS"
