#!/usr/bin/env bash
# End to end: `pfsph analyze droplet-pressure RUN_DIR` over a free droplet's snapshots (a
# coarse young-laplace case, 500 particles, 7 snapshots): one row per snapshot in the window,
# each the single-snapshot command's numbers; the window's mean P_virial, its scatter and
# sigma = R_eq P/2 from the means; standard errors from the effective sample size; a snapshot
# without a droplet of 10 particles left out and counted; a window without snapshots, and --from
# on a snapshot, refused (exit 2).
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
grep -q "^P_virial: mean .* Pa, standard deviation .* Pa, standard error .* Pa (over .* effective samples of 4, from the lag-1 autocorrelation), drift .* Pa over the window" series.out ||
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
# A synthetic run: a lattice ball (R = 5 dx) whose spacing grows snapshot by snapshot (0.98 .. 1.005
# dx: P_virial trends, so neighbouring snapshots are correlated), and at t = 3e-4 s 12 scattered
# fluid particles, 3 dx apart: no droplet of 10 particles (spray). That snapshot is left out and
# counted (it aborted the series before); the standard errors are sd / sqrt(n_eff), n_eff from the
# lag-1 autocorrelation (they were sd / sqrt(n)).
mkdir -p syn/snapshots
sed -e 's/^dx = .*/dx = 1.0e-4/' -e 's/^h = .*/h = 3.42e-4/' "$SRC/cases/young-laplace.toml" > syn/case.toml
$PY - <<'PY'
import os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu
dx = 1e-4
ball = [((i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx) for i in range(-6, 6) for j in range(-6, 6) for k in range(-6, 6)
        if ((i + 0.5) ** 2 + (j + 0.5) ** 2 + (k + 0.5) ** 2) < 25]
frames = []
for k, f in enumerate([0.98, 0.985, 0.99, None, 0.995, 1.0, 1.005]):
    pos = [(x * f, y * f, z * f) for x, y, z in ball] if f else [((a % 4) * 3 * dx, (a // 4) * 3 * dx, 0.0) for a in range(12)]
    name = f"snapshots/snap_{k:06d}.vtu"
    vtu(os.path.join("syn", name), k * 1e-4, pos, [0] * len(pos))
    frames.append(f'<DataSet timestep="{k * 1e-4!r}" group="" part="0" file="{name}"/>')
open("syn/snapshots.pvd", "w").write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
                                     'byte_order="LittleEndian">\n<Collection>\n' + "\n".join(frames) +
                                     "\n</Collection>\n</VTKFile>\n")
PY
expect_rc 0 syn "$PFSPH" analyze droplet-pressure syn --json syn.json
grep -q "left out: 1 snapshot without a droplet of at least 10 fluid particles" syn.out || fail "spray snapshot: $(cat syn.out)"
grep -q "standard error .* Pa (over .* effective samples of 6, from the lag-1 autocorrelation)" syn.out || fail "n_eff: $(cat syn.out)"
$PY - <<'PY' || fail "the standard errors are not sd / sqrt(n_eff): $(cat syn.json)"
import json, math
j = json.load(open("syn.json"))
assert j["n_snapshots"] == 6 and j["n_without_droplet"] == 1, j
p = [r["P_virial"] for r in j["series"]]
n, m = len(p), sum(p) / len(p)
c0 = sum((x - m) ** 2 for x in p)
r1 = sum((p[k] - m) * (p[k + 1] - m) for k in range(n - 1)) / c0
n_eff = min(n, max(1.0, n * (1 - r1) / (1 + r1)))
assert n_eff < n - 1, (r1, n_eff)  # (correlated: sd / sqrt(n) would be too small)
se = math.sqrt(c0 / (n - 1)) / math.sqrt(n_eff)
assert abs(j["P_virial_n_eff"] - n_eff) <= 1e-9 * n_eff, (j["P_virial_n_eff"], n_eff)
assert abs(j["P_virial_se"] - se) <= 1e-9 * se, (j["P_virial_se"], se)
assert abs(j["sigma_se"] - 0.5 * j["R_eq_mean"] * se) <= 1e-9 * j["sigma_se"], j["sigma_se"]
PY
expect_rc 2 late "$PFSPH" analyze droplet-pressure yl --from 1
grep -q "yl: the window (--from 1 s) holds no snapshot: the run's 7 snapshots span t = 0 .. 0.0006" late.err ||
  fail "a late window: $(cat late.err)"
expect_rc 2 snap-from "$PFSPH" analyze droplet-pressure yl/snapshots/snap_000003.vtu --from 1e-4
grep -q "\-\-from and --to need a run directory, not a snapshot" snap-from.err || fail "--from on a snapshot: $(cat snap-from.err)"
echo "cli-droplet-pressure-series: ok"
