#!/usr/bin/env bash
# End to end: `pfsph analyze droplet-pressure RUN_DIR` over a free droplet's snapshots (a
# coarse young-laplace case, 500 particles, 7 snapshots): one row per snapshot in the window,
# each the single-snapshot command's numbers; the window's mean P_virial, its scatter and
# sigma = R_eq P/2 from the means; a window without snapshots, and --from on a snapshot,
# refused (exit 2).
#
# Usage (ctest does this): bash tests/cli_droplet_pressure_series_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-droplet-pressure-series "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PY=/usr/bin/python3

expect_rc 0 run "$PFSPH" run "$SRC/cases/young-laplace.toml" --out yl --threads 1 --quiet \
  --set particles.dx=1e-4 --set particles.h=3.42e-4 --set body.droplet.radius=5e-4 --set time.end=6e-4 \
  --set output.snapshot_every=1e-4 --set 'run.damping={until=3e-4, rate=1e4}'
expect_rc 0 series "$PFSPH" analyze droplet-pressure yl --from 2.5e-4 --csv s.csv --json s.json
grep -q "^run: yl (7 snapshots, 4 in the window)" series.out || fail "header: $(cat series.out)"
grep -q "^P_virial: mean .* Pa, standard deviation .* Pa, standard error .* Pa, drift .* Pa over the window" series.out ||
  fail "no window line: $(cat series.out)"
# Each row is the single-snapshot command's numbers; the means are the rows'.
for k in 3 4 5 6; do
  expect_rc 0 one$k "$PFSPH" analyze droplet-pressure yl/snapshots/snap_00000$k.vtu --json one$k.json
done
$PY - <<'PY' || fail "the series does not match the single snapshots"
import csv, json, math
rows = list(csv.DictReader(open("s.csv")))
assert len(rows) == 4, len(rows)
j = json.load(open("s.json"))
for k, r in zip(range(3, 7), rows):
    one = json.load(open(f"one{k}.json"))
    for key in ("P_virial", "R_eq", "n_core", "sigma_estimate"):
        assert float(r[key]) == float(one[key]), (k, key, r[key], one[key])
    assert float(r["time"]) == one["time"]
p = [float(r["P_virial"]) for r in rows]
mean = sum(p) / len(p)
sd = math.sqrt(sum((x - mean) ** 2 for x in p) / (len(p) - 1))
assert abs(j["P_virial_mean"] - mean) <= 1e-9 * abs(mean), (j["P_virial_mean"], mean)
assert abs(j["P_virial_sd"] - sd) <= 1e-9 * sd, (j["P_virial_sd"], sd)
r_mean = sum(float(r["R_eq"]) for r in rows) / len(rows)
assert abs(j["sigma"] - 0.5 * r_mean * mean) <= 1e-9 * abs(j["sigma"]), j["sigma"]
assert j["n_snapshots"] == 4 and len(j["series"]) == 4
PY
# (each kind of warning once, with how many snapshots gave it: the 56-particle virial sphere)
[[ $(grep -c "warning: the virial sphere" series.err) == 1 ]] || fail "the small-sphere warning not once: $(cat series.err)"
grep -q "(at the first of 4 snapshots that gave it)" series.err || fail "no count: $(cat series.err)"
expect_rc 2 late "$PFSPH" analyze droplet-pressure yl --from 1
grep -q "yl: the window (--from 1 s) holds no snapshot: the run's 7 snapshots span t = 0 .. 0.0006" late.err ||
  fail "a late window: $(cat late.err)"
expect_rc 2 snap-from "$PFSPH" analyze droplet-pressure yl/snapshots/snap_000003.vtu --from 1e-4
grep -q "\-\-from and --to need a run directory, not a snapshot" snap-from.err || fail "--from on a snapshot: $(cat snap-from.err)"
echo "cli-droplet-pressure-series: ok"
