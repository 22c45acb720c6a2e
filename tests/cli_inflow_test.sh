#!/usr/bin/env bash
# End to end: a run with an [[inflow]] and an [[outflow]] (tests/data/e2e-inflow.toml);
# (e) a pour box inside a wall is an error of check and run, naming the inflow, at the start
#     (also when its Q starts at 0), before a run directory is made.
#  (a) series.csv: the inflow/outflow columns add up (n_fluid = n0 + n_injected - n_removed -
#      escaped; injected volume = n_injected V0 and within one particle below the requested
#      volume; removed volume grows), run.json reports each source and sink;
#  (b) a run to M steps continued with --restart to N matches the uninterrupted run to N byte
#      for byte (checkpoint.bin, series.csv rows);
#  (c) pfsph check counts the water the inflow adds;
#  (d) pfsph analyze velocity-bands below the source: the stream leaves it downwards at about
#      the inserted 1 m/s; bad edges are an error;
#  (f) a source with too few free sites: its end warning says how short it is, or that it
#      caught up (a burst of 400 particles into a box of 192 sites, then no more water).
#
# Usage (ctest does this): bash tests/cli_inflow_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-inflow "$@"
CASE="$SRC/tests/data/e2e-inflow.toml"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
N=120
M=73       # between checkpoints (checkpoint_every = 50) and series rows (10)
COMMON=(--threads 2 --quiet)

step "uninterrupted run to step $N"
"$PFSPH" run "$CASE" --out ref "${COMMON[@]}" 2> ref.err || { cat ref.err >&2; fail "the run failed"; }

step "(a) series.csv and run.json"
python3 - ref <<'PY' || fail "(a) the inflow/outflow output is wrong (above)"
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/series.csv")))
V0 = 5e-5 ** 3
n0 = float(rows[0]["n_fluid"])
assert n0 == 12 * 8 * 8, n0
prev_removed = 0.0
for r in rows:
    v = {k: float(x) for k, x in r.items()}
    assert v["n_fluid"] == n0 + v["n_injected"] - v["n_removed"] - v["escaped"], r
    assert abs(v["injected_volume"] - v["n_injected"] * V0) <= 1e-9 * V0 + 1e-12 * v["injected_volume"], r
    assert v["removed_volume"] == v["n_removed"] * V0 or abs(v["removed_volume"] - v["n_removed"] * V0) < 1e-6 * V0, r
    deficit = v["requested_volume"] - v["injected_volume"]
    assert -1e-9 * V0 <= deficit < V0 * (1 + 1e-9), f"deficit {deficit / V0} particles at step {v['step']}"
    assert v["removed_volume"] >= prev_removed, r
    prev_removed = v["removed_volume"]
last = {k: float(x) for k, x in rows[-1].items()}
assert last["n_injected"] > 100 and last["n_removed"] > 100, last
j = json.load(open(f"{d}/run.json"))
src, = j["inflow"]
snk, = j["outflow"]
assert src["name"] == "top" and snk["name"] == "bottom", (src, snk)
assert src["n_injected"] == last["n_injected"] and snk["n_removed"] == last["n_removed"], (src, snk, last)
assert abs(src["requested_volume"] - last["requested_volume"]) < 1e-12 * src["requested_volume"], src
assert src["shortfall_steps"] == 0, src
assert j["escaped"] == last["escaped"], j["escaped"]
assert j["case"]["inflow"][0]["schedule"] == [[0.0, 0.0], [1e-4, 2.4e-7]], j["case"]["inflow"]
print(f"  injected {int(last['n_injected'])}, removed {int(last['n_removed'])}, escaped {int(last['escaped'])}")
PY

step "(b) run to step $M, --restart to $N"
"$PFSPH" run "$CASE" --out part "${COMMON[@]}" --set time.max_steps=$M 2> part.err || { cat part.err >&2; fail "the first leg failed"; }
"$PFSPH" run --restart part "${COMMON[@]}" --set time.max_steps=$N 2> part2.err || { cat part2.err >&2; fail "the restart failed"; }
cmp ref/checkpoint.bin part/checkpoint.bin ||
  fail "(b) checkpoint.bin at step $N differs between the uninterrupted and the restarted run"
python3 - ref part $M <<'PY' || fail "(b) series.csv of the restarted run differs (above)"
import sys
a = open(f"{sys.argv[1]}/series.csv").read().splitlines()
b = open(f"{sys.argv[2]}/series.csv").read().splitlines()
m = sys.argv[3]
extra = [l for l in b if l.split(",")[1] == m]
b = [l for l in b if l.split(",")[1] != m]
assert a == b, "rows differ:\n" + "\n".join(x + "\n  " + y for x, y in zip(a, b) if x != y)
PY
step "(c) pfsph check counts the water the inflow adds"
"$PFSPH" check "$CASE" --threads 2 > check.out 2> check.err || { cat check.err >&2; fail "check failed"; }
python3 - check.out <<'PY' || fail "(c) pfsph check's inflow estimate is missing or wrong (above)"
import re, sys
text = open(sys.argv[1]).read()
print(text, end="")
m = re.search(r"inflow: adds up to ([0-9.e+]+) fluid particles by the end", text)
assert m, "no inflow line"
steps = float(re.search(r"steps to the end: ([0-9.e+]+)", text).group(1))
dt = float(re.search(r"time step: ([0-9.e+-]+) s", text).group(1))
# Q ramps from 0 to 2.4e-7 m^3/s over 0.1 ms, then stays: the volume up to T = steps dt
T = steps * dt
vol = 0.5 * 2.4e-7 * min(T, 1e-4) ** 2 / 1e-4 + 2.4e-7 * max(0.0, T - 1e-4)
expected = vol / 5e-5 ** 3
assert abs(float(m.group(1)) - expected) <= 0.01 * expected + 2, (m.group(1), expected)
assert re.search(r"fluid cost: [0-9.e+-]+ s per fluid particle-step", text), "no fluid-cost line"
assert re.search(r"estimated run time: .* added on average\)", text), "the estimate ignores the inflow"
PY
# A case fed only by its source: check's counts are the case as built (run starts with 0
# fluid), not the state after its timing steps inserted some.
"$PFSPH" check "$SRC/cases/inflow-channel.toml" --threads 1 > check-empty.out 2> check-empty.err ||
  { cat check-empty.err >&2; fail "check of inflow-channel failed"; }
grep -Eq "^particles: 0 fluid, [0-9]+ solid" check-empty.out ||
  { cat check-empty.out >&2; fail "(c) check counts particles its timing steps inserted"; }

# A generous time.max_steps beside time.end: the run ends at time.end, and so does the estimate
# of what the inflow adds (it had been sized by the step limit: 4e9 particles here).
"$PFSPH" check "$SRC/cases/inflow-channel.toml" --threads 1 > cap-none.out 2>&1 || fail "check of inflow-channel failed"
"$PFSPH" check "$SRC/cases/inflow-channel.toml" --threads 1 --set time.max_steps=1000000000 > cap-big.out 2>&1 ||
  fail "check of inflow-channel with a large time.max_steps failed"
[[ "$(grep '^inflow: adds up to' cap-none.out)" == "$(grep '^inflow: adds up to' cap-big.out)" ]] ||
  { grep '^inflow:' cap-none.out cap-big.out >&2; fail "(c) a large time.max_steps changed the inflow estimate"; }

step "(d) pfsph analyze velocity-bands below the source"
LAST=$(ls ref/snapshots/*.vtu | tail -1)
"$PFSPH" analyze velocity-bands "$LAST" --plane 9.0e-4 --edges 0,2e-4,4e-4 --json bands.json --csv bands.csv \
  > bands.out 2> bands.err || { cat bands.err >&2; fail "velocity-bands failed"; }
python3 - bands.json bands.csv <<'PY' || fail "(d) the velocity bands are wrong (above)"
import csv, json, sys
j = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
print("  bands:", [(b["n"], round(b["v_away"], 3), round(b["v_across"], 3)) for b in j["bands"]])
assert j["side"] == "below" and j["axis"] == "y" and len(j["bands"]) == 2 == len(rows), j
for b, r in zip(j["bands"], rows):
    assert b["n"] == int(r["n"]) and b["n"] > 10, (b, r)
    assert 0.3 < b["v_away"] < 3.0, b                 # inserted at 1 m/s downwards
    assert 0.0 <= b["v_across"] < b["speed_max"] <= j["speed_max"], b
PY
if "$PFSPH" analyze velocity-bands "$LAST" --plane 9.0e-4 --edges 0,4e-4,2e-4 > bad.out 2> bad.err; then
  fail "decreasing --edges were accepted"
fi
grep -q "increasing" bad.err || { cat bad.err >&2; fail "the error does not say what --edges needs"; }

step "(e) a pour box inside a wall: check and run stop with the inflow named"
cat > in-wall.toml <<'EOF2'
[domain]
lo = [0.0, 0.0, 0.0]
hi = [6.0e-4, 1.2e-3, 4.0e-4]
periodic = [true, false, true]

[particles]
dx = 5.0e-5
h = 1.71e-4

[fluid]
c = 4.5
s_ff = 3.5e-6

[[material]]
name = "rock"

[time]
max_steps = 20

[[body]]
name = "wall"
kind = "solid"
material = "rock"
lo = [0.0, 0.0, 0.0]
hi = [6.0e-4, 4.0e-4, 4.0e-4]

[[inflow]]
name = "top"
lo = [0.0, 1.0e-4, 0.0]
hi = [6.0e-4, 2.0e-4, 4.0e-4]
Q = 2.4e-7
EOF2
WANT="in-wall.toml:27: \[\[inflow\]\] 'top': no site of its box (lo, hi) lies farther than min_distance = 4.5e-05 m from every solid particle, so it can insert nothing"
expect_rc 2 in-wall-check "$PFSPH" check in-wall.toml --threads 1
grep -q "$WANT" in-wall-check.err || { cat in-wall-check.err >&2; fail "(e) check does not name the walled-in inflow"; }
expect_rc 2 in-wall-run "$PFSPH" run in-wall.toml --out in-wall --threads 1 --quiet
grep -q "$WANT" in-wall-run.err || { cat in-wall-run.err >&2; fail "(e) run does not name the walled-in inflow"; }
# (refused at the start, as bad input is: the solids never move, so it could never insert)
[[ ! -e in-wall ]] || fail "(e) the refused run left a directory: $(ls in-wall)"
# (a source whose Q starts at 0: check's timed steps insert nothing, and it is refused all the same)
expect_rc 2 in-wall-late "$PFSPH" check in-wall.toml --threads 1 --set 'inflow.top.Q={schedule=[[0.0, 0.0], [1.0, 2.4e-7]]}'
grep -q "$WANT" in-wall-late.err || { cat in-wall-late.err >&2; fail "(e) check passes a walled-in inflow whose Q starts at 0"; }
# (the same box above the wall pours)
expect_rc 0 above-wall "$PFSPH" run in-wall.toml --out above-wall --threads 1 --quiet \
  --set 'inflow.top.lo=[0.0, 9.0e-4, 0.0]' --set 'inflow.top.hi=[6.0e-4, 1.0e-3, 4.0e-4]'

step "(f) the shortfall warning: short, or caught up"
expect_rc 0 short "$PFSPH" run "$CASE" --out short "${COMMON[@]}" --set 'inflow.top.schedule=[[0.0, 1.0e-5]]'
err_has short "inflow 'top' found too few free sites on 120 steps: injected" "m^3 requested, 96.5 % short (see run.json)"
# (400 V0 = 5e-11 m^3 between 2e-5 and 3e-5 s, more than the box holds at once)
expect_rc 0 caught-up "$PFSPH" run "$CASE" --out caught-up "${COMMON[@]}" \
  --set 'inflow.top.schedule=[[0.0, 0.0], [2.0e-5, 0.0], [2.5e-5, 1.0e-5], [3.0e-5, 0.0]]'
err_has caught-up "inflow 'top' found too few free sites on" \
  "steps: it caught up later: injected 5e-11 of 5e-11 m^3 requested by the end (see run.json)"
err_lacks caught-up "% short"
# (in batches of 64: the 36 particles' water left over is less than a batch, not yet due)
expect_rc 0 caught-up-batch "$PFSPH" run "$CASE" --out caught-up-batch "${COMMON[@]}" --set inflow.top.batch=64 \
  --set 'inflow.top.schedule=[[0.0, 0.0], [2.0e-5, 0.0], [2.5e-5, 1.0e-5], [3.0e-5, 0.0]]'
err_has caught-up-batch "it caught up later: injected 4.55e-11 of 5e-11 m^3 requested by the end (the 4.5e-12 m^3 left is" \
  "less than one batch of 8e-12 m^3, not yet due: a source places whole batches)"

echo "PASS: cli_inflow"
