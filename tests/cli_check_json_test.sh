#!/usr/bin/env bash
# End to end: `pfsph check CASE --json FILE` (and `--json -`: the JSON alone on stdout, the
# text on stderr) holds the figures the text prints: particles by kind, memory, the time step
# and its limits, steps to the end, the run-time range, the disk estimate, the warnings as a
# list, and with --ranks the slabs; it parses as JSON and agrees with the text (a water
# block on 2 ranks, a Richards-only column). The case file itself is refused as --json.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup check-json "$@"

echo "(a) --json - --ranks 2: JSON on stdout, the text on stderr, the same figures"
expect_rc 0 a "$PFSPH" check "$CASE" --threads 1 --ranks 2 --json -
python3 - <<'PY' || fail "(a) the JSON and the text differ"
import json, re
j = json.load(open("a.out"))
text = open("a.err").read()
def line(pattern):
    m = re.search(pattern, text, re.M)
    assert m, f"no /{pattern}/ in the text: {text}"
    return m.groups()
fluid, solid, total = map(int, line(r"^particles: (\d+) fluid, (\d+) solid, (\d+) total$"))
assert j["particles"] == {"fluid": fluid, "solid": solid, "total": total}, j["particles"]
per_particle, = line(r"^memory: (\d+) bytes/particle")
assert round(j["memory"]["bytes_per_particle"]) == int(per_particle), j["memory"]
assert isinstance(j["memory"]["bytes"], int) and isinstance(j["memory"]["peak_rss_bytes"], int), j["memory"]
dt, = line(r"^time step: (\S+) s \(from the constraints: ")
assert f"{j['time_step']['dt']:.4e}" == dt and j["time_step"]["fixed"] is False, (j["time_step"], dt)
assert j["time_step"]["origin"].startswith("the acoustic limit"), j["time_step"]["origin"]
assert j["time_step"]["limits"]["acoustic"] == j["time_step"]["dt"], j["time_step"]
assert j["time_step"]["limits"]["viscous"] > j["time_step"]["dt"] and j["time_step"]["limits"]["richards"] is None
steps, = line(r"^steps to the end: (\d+)$")
assert j["steps_to_end"] == int(steps) == 200, j["steps_to_end"]
snaps, = line(r"^disk: about (\d+) snapshots")
assert j["disk"]["snapshots"] == int(snaps), j["disk"]
assert j["disk"]["checkpoints_kept"] == 2 and j["disk"]["total_bytes"] > j["disk"]["checkpoint_bytes"] > 0, j["disk"]
per_step, threads = line(r"^measured: (\S+) s per step on (\d+) thread")
assert f"{j['measured']['seconds_per_step']:.3g}" == per_step and j["measured"]["threads"] == int(threads) == 1
rt = j["run_time"]
assert 0 < rt["low_seconds"] <= rt["high_seconds"], rt
assert abs(rt["low_seconds"] - j["steps_to_end"] * j["measured"]["seconds_per_step"]) <= 1e-9 * rt["low_seconds"], rt
axis, cut = line(r"^ranks: 2 slabs along (\w), cut at (\S+) m$")
r = j["ranks"]
assert r["count"] == 2 and r["axis"] == axis and f"{r['cuts'][0]:.6g}" == cut, r
shares = re.findall(r"(\d+) \+ (\d+) \((\d+) ghosts\)", line(r"^per rank \(fluid \+ solid, and the ghosts from its neighbours\): (.*)$")[0])
assert [(p["fluid"], p["solid"], p["ghosts"]) for p in r["per_rank"]] == [tuple(map(int, s)) for s in shares], (r, shares)
assert sum(p["fluid"] for p in r["per_rank"]) == fluid
assert j["warnings"] == [], j["warnings"]
PY

echo "(b) --json FILE: the text stays on stdout; a warning is in the list as printed"
expect_rc 0 b "$PFSPH" check "$CASE" --threads 1 --set output.snapshot_every=1e-6 --json b.json
grep -q "^particles: " b.out || fail "(b) the text is not on stdout: $(cat b.out)"
err_has b "pfsph: warning: " "output.snapshot_every = 1e-06 s is below the time step"
python3 - <<'PY' || fail "(b) the warning is not in the JSON's list"
import json
j = json.load(open("b.json"))
said = [l[len("pfsph: warning: "):].rstrip("\n") for l in open("b.err") if l.startswith("pfsph: warning: ")]
assert said and j["warnings"] == said, (j["warnings"], said)
assert "ranks" not in j
PY

echo "(c) a Richards-only column: the Richards bound and the range to the matrix saturated throughout"
expect_rc 0 c "$PFSPH" check "$SRC/tests/data/e2e-column.toml" --threads 1 --json c.json
python3 - <<'PY' || fail "(c) the JSON and the text differ"
import json, re
j = json.load(open("c.json"))
text = open("c.out").read()
dt = re.search(r"^time step: (\S+) s \(from the constraints: the Richards bound", text, re.M).group(1)
ts = j["time_step"]
assert f"{ts['dt']:.4e}" == dt and ts["limits"]["richards"] == ts["dt"], ts
assert ts["limits"]["acoustic"] is None and ts["limits"]["viscous"] is None, ts
wet_dt, wet_steps = re.search(r"^time step of the matrix saturated throughout: (\S+) s \((\d+) steps to the end\)$", text, re.M).groups()
assert f"{ts['saturated_matrix_dt']:.4e}" == wet_dt and j["saturated_matrix_steps_to_end"] == int(wet_steps), j
rt = j["run_time"]
assert rt["low_seconds"] < rt["high_seconds"] and "saturated" in rt["note"], rt
PY

echo "(d) the case file as --json is refused, and left as it was"
cp "$CASE" d.toml
expect_error d "--json d.toml: the same file as the case file" -- "$PFSPH" check d.toml --threads 1 --json d.toml
cmp -s "$CASE" d.toml || fail "(d) the case file was changed"
echo "PASS"
