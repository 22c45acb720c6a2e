#!/usr/bin/env bash
# End to end: run.json as a batch script reads it.
#  (a) a finished run: exit_code 0, pid, host, started_at <= updated_at (UTC ISO 8601),
#      wall_seconds_total = wall_seconds, legs 1, counts as JSON integers (they were floats:
#      peak_rss_bytes 12738560.0);
#  (b) a run killed by SIGKILL after its first checkpoints: run.json says "running" at a
#      checkpoint's step with its pid and an updated_at after started_at (it said step 0,
#      written only at the start);
#  (c) its restart, with a damaged line appended to series.csv: the warning printed is in
#      run.json's warnings (it was missing), legs 2, wall_seconds_total over both legs;
#  (d) exit codes 2, 4 and 5 are told apart by exit_code (status "failed" is both 2 and 5),
#      and the wall-time stop's "X s had passed since the start" is on run.json's
#      wall_seconds clock (X <= wall_seconds: they were two clocks, X the larger).
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup run-json "$@"
COMMON=(--threads 1 --quiet --set output.snapshot_every=0)

echo "(a) a finished run's record"
expect_rc 0 a "$PFSPH" run "$CASE" --out a "${COMMON[@]}" --set time.max_steps=20
python3 - "$(hostname)" <<'PY' || fail "(a) run.json"
import json, re, sys
j = json.load(open("a/run.json"))
iso = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z$")
assert j["status"] == "finished" and j["exit_code"] == 0, (j["status"], j["exit_code"])
assert isinstance(j["pid"], int) and j["pid"] > 0, j["pid"]
assert j["host"] == sys.argv[1], (j["host"], sys.argv[1])
assert iso.match(j["started_at"]) and iso.match(j["updated_at"]), (j["started_at"], j["updated_at"])
assert j["started_at"] <= j["updated_at"], (j["started_at"], j["updated_at"])
assert j["legs"] == 1 and j["wall_seconds_total"] == j["wall_seconds"], (j["legs"], j["wall_seconds_total"])
for v in (j["memory"]["peak_rss_bytes"], j["performance"]["particle_steps"], j["performance"]["steps"], j["step"]):
    assert isinstance(v, int), v
PY

echo "(b) a run killed with SIGKILL after its first checkpoints"
"$PFSPH" run "$CASE" --out b "${COMMON[@]}" --set time.max_steps=1000000 --set output.checkpoint_every=20 \
  > b.out 2> b.err &
PID=$!
checkpoint_step() { python3 -c "import json; print(json.load(open('b/run.json'))['step'])" 2>/dev/null || echo 0; }
for _ in $(seq 1 600); do
  [[ -f b/run.json && $(checkpoint_step) -ge 40 ]] && break
  sleep 0.1
done
kill -KILL $PID
wait $PID 2>/dev/null || true
python3 - "$PID" <<'PY' || fail "(b) run.json of the killed run"
import json, sys
j = json.load(open("b/run.json"))
assert j["status"] == "running" and j["exit_code"] is None, (j["status"], j["exit_code"])
assert j["step"] >= 40 and j["step"] % 20 == 0, j["step"]  # (a checkpoint's step)
assert j["time"] > 0 and j["wall_seconds"] > 0, (j["time"], j["wall_seconds"])
assert j["pid"] == int(sys.argv[1]), (j["pid"], sys.argv[1])
assert j["updated_at"] > j["started_at"], (j["started_at"], j["updated_at"])
PY

echo "(c) its restart, series.csv damaged: the warning is in run.json"
echo garbage,line >> b/series.csv
K=$(python3 -c "import json; print(json.load(open('b/run.json'))['step'])")
W1=$(python3 -c "import json; print(json.load(open('b/run.json'))['wall_seconds'])")
expect_rc 0 c "$PFSPH" run --restart b --threads 1 --quiet --set time.max_steps=$((K + 10))
err_has c "series.csv had 1 damaged line"
python3 - "$W1" <<'PY' || fail "(c) run.json of the restart"
import json, sys
j = json.load(open("b/run.json"))
assert any("series.csv had 1 damaged line" in w and "series.csv.damaged" in w for w in j["warnings"]), j["warnings"]
assert j["legs"] == 2, j["legs"]
assert abs(j["wall_seconds_total"] - (float(sys.argv[1]) + j["wall_seconds"])) < 1e-6, (j["wall_seconds_total"], sys.argv[1], j["wall_seconds"])
assert j["status"] == "finished" and j["exit_code"] == 0
PY

echo "(d) exit codes 2, 4 and 5 in run.json; the wall-time stop's seconds"
exit_code() { python3 -c "import json; j = json.load(open('$1/run.json')); print(j['status'], j['exit_code'])"; }
expect_rc 2 d2 "$PFSPH" run "$CASE" --out d2 "${COMMON[@]}" --max-wall-time 0.001
[[ $(exit_code d2) == "failed 2" ]] || fail "(d) exit 2: run.json says $(exit_code d2)"
mkdir -p d5/snapshots/snap_000000.vtu
expect_rc 5 d5 "$PFSPH" run "$CASE" --out d5 --threads 1 --quiet --set time.max_steps=20
[[ $(exit_code d5) == "failed 5" ]] || fail "(d) exit 5: run.json says $(exit_code d5)"
expect_rc 4 d4 "$PFSPH" run "$CASE" --out d4 "${COMMON[@]}" --set time.max_steps=1000000 --max-wall-time 3s
[[ $(exit_code d4) == "interrupted 4" ]] || fail "(d) exit 4: run.json says $(exit_code d4)"
SAID=$(sed -n 's/.*: \([0-9.e+-]*\) s had passed since the start.*/\1/p' d4.err)
[[ -n $SAID ]] || fail "(d) no 'had passed since the start' in: $(cat d4.err)"
python3 - "$SAID" <<'PY' || fail "(d) the stop's seconds and run.json's wall_seconds"
import json, sys
j = json.load(open("d4/run.json"))
said = float(sys.argv[1])
# (the message at the stop; run.json after the checkpoint and the last outputs, on the same clock)
assert said <= j["wall_seconds"] <= said + 5, (said, j["wall_seconds"])
PY
echo "PASS"
