#!/usr/bin/env bash
# End to end: `pfsph analyze roughness` measures the Hurst exponent of a self-affine fracture
# wall exported with `pfsph export` (validation/cases/hurst-surface.toml, 128 x 128 nodes):
# both walls (mated, so the same field, b + dx apart as particle centres) come back within
# 0.05 of zeta = 0.75; the JSON has
# the lattice; the default --normal y on them names --normal z; the same wall at delta = 4 dx
# (heights of rms 1.1 dx) warns of the lattice's bias; bad input exits 2 with a message.
#
# Usage (ctest does this): bash tests/cli_roughness_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-roughness "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
CASE="$SRC/validation/cases/hurst-surface.toml"

"$PFSPH" export "$CASE" --out walls.csv > export.log || fail "export exited $?"
"$PFSPH" analyze roughness walls.csv --normal z --json lower.json > lower.log || fail "roughness exited $?"
"$PFSPH" analyze roughness walls.csv --normal z --face last --type rock --json upper.json > upper.log
grep -q "128 x 128 columns" lower.log || fail "unexpected summary: $(cat lower.log)"
python3 - <<'PY' || fail "measured exponents: $(cat lower.log upper.log)"
import json
lo, up = json.load(open("lower.json")), json.load(open("upper.json"))
assert lo["nx"] == 128 and lo["nz"] == 128, lo
assert abs(lo["dx"] - 2e-4) < 1e-12, lo["dx"]
assert abs(lo["zeta"] - 0.75) <= 0.05, lo["zeta"]
assert abs(up["zeta"] - lo["zeta"]) < 1e-9, (up["zeta"], lo["zeta"])  # mated walls: the same field
# particle centres bounding the aperture: b/dx free sites between them, so b + dx apart
assert abs(up["mean"] - lo["mean"] - 2.2e-3) < 1e-9, (up["mean"], lo["mean"])
PY

# A snapshot's export holds its fluid too (type "fluid", off the lattice): without --type the
# fluid is left out, saying so, and the walls measure as before.
python3 - <<'PY' || fail "walls+fluid.csv not written"
import random
random.seed(3)
lines = open("walls.csv").read().splitlines()
header = next(i for i, l in enumerate(lines) if l.startswith("x,"))
cols = lines[header].split(",")
rows = [l.split(",") for l in lines[header + 1:]]
x0 = min(float(r[0]) for r in rows); x1 = max(float(r[0]) for r in rows)
for k in range(500):
    r = ["0"] * len(cols)
    r[0], r[1], r[2] = (repr(random.uniform(x0, x1)), repr(random.uniform(1e-3, 2e-3)), repr(random.uniform(1e-3, 1.2e-3)))
    r[cols.index("type")] = "fluid"
    lines.append(",".join(r))
open("walls-fluid.csv", "w").write("\n".join(lines) + "\n")
PY
"$PFSPH" analyze roughness walls-fluid.csv --normal z --json mixed.json > mixed.log 2> mixed.err || fail "roughness of walls + fluid exited $?: $(cat mixed.err)"
grep -q "left out its 500 fluid particles (type fluid)" mixed.err || fail "no note of the fluid left out: $(cat mixed.err)"
python3 -c "import json; a, b = json.load(open('mixed.json')), json.load(open('lower.json')); assert a['zeta'] == b['zeta'] and a['dx'] == b['dx'], (a, b)" ||
  fail "walls + fluid measure otherwise than the walls: $(cat mixed.log)"

# A run's snapshot (.vtu): its solids are the surface, measured as the exported walls.
"$PFSPH" run "$CASE" --out hs --threads 1 --quiet --set time.max_steps=1 2> hs.err || fail "run of the walls exited $?: $(cat hs.err)"
"$PFSPH" analyze roughness hs/snapshots/snap_000000.vtu --normal z --json vtu.json > vtu.log 2> vtu.err || fail "roughness of a .vtu exited $?: $(cat vtu.err)"
python3 -c "import json; a, b = json.load(open('vtu.json')), json.load(open('lower.json')); assert a['zeta'] == b['zeta'] and a['nx'] == b['nx'], (a, b)" ||
  fail "the snapshot's walls measure otherwise than the exported ones: $(cat vtu.log)"
set +e
"$PFSPH" analyze roughness hs/snapshots/snap_000000.vtu --normal z --type rock > vtu-type.log 2> vtu-type.err; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "of a snapshot the solid particles are taken" vtu-type.err || fail "--type on a .vtu: exit $rc, $(cat vtu-type.err)"

# The walls' heights lie along z: the default --normal y leaves columns empty, and the message
# names the normal that covers them.
set +e
"$PFSPH" analyze roughness walls.csv > normal.log 2>&1; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "no particle in column .* the heights are taken along y (--normal, y by default), but with --normal z every column holds a particle" normal.log \
  || fail "default --normal y on the walls: rc $rc: $(cat normal.log)"
# A 32 x 32 corner of it: the warning asks for what docs/analysis.md's threshold says (64 x 64).
python3 - <<'PY'
lines = open("walls.csv").read().splitlines()
keep = [l for l in lines[2:] if float(l.split(",")[0]) < 32 * 2e-4 + 1e-9 and float(l.split(",")[1]) < 32 * 2e-4 + 1e-9]
open("corner.csv", "w").write("\n".join(lines[:2] + keep) + "\n")
PY
"$PFSPH" analyze roughness corner.csv --normal z --no-periodic > corner.log 2>&1 || fail "corner: exit $?: $(cat corner.log)"
grep -q "warning: 32 x 32 columns give few scales to fit .*; use 64 x 64 or more" corner.log || fail "corner: $(cat corner.log)"

# The 100 dx wall (rms 27 dx) has no low-amplitude warning; the same wall at delta = 4 dx
# (rms 1.1 dx, measured 0.19) warns, with the rms in dx, on stderr and in the JSON.
python3 -c "import json, sys; w = json.load(open('lower.json'))['warnings']; sys.exit(any('heights of rms' in x for x in w))" ||
  fail "the 100 dx wall warned: $(cat lower.log)"
"$PFSPH" export "$CASE" --out low.csv --set body.fracture.fracture.delta=8e-4 > /dev/null || fail "export low exited $?"
"$PFSPH" analyze roughness low.csv --normal z --json low.json > low.log 2> low.err || fail "low: exit $?: $(cat low.err)"
grep -q "warning: heights of rms 1.14 dx: the rounding to the lattice (rms dx/sqrt(12)) biases zeta low below an rms of 6 dx" low.err ||
  fail "low: no amplitude warning: $(cat low.log low.err)"
python3 -c "import json, sys; sys.exit('heights of rms 1.14 dx' not in json.load(open('low.json'))['warning'])" ||
  fail "low.json: no amplitude warning: $(cat low.json)"

# Bad input: exit 2 with a message.
printf 'x,y,z\n0,0,0\n' > one.csv
set +e
"$PFSPH" analyze roughness one.csv > bad.log 2>&1; rc=$?
set -e
[[ $rc == 2 ]] || fail "a one-particle file: exit $rc, expected 2"
grep -q "cannot infer dx\|at least 16" bad.log || fail "no useful message: $(cat bad.log)"
set +e
"$PFSPH" analyze roughness walls.csv --type water > bad2.log 2>&1; rc=$?
set -e
[[ $rc == 2 ]] && grep -q "no particles of type water" bad2.log || fail "unknown type: rc $rc: $(cat bad2.log)"
# A flat wall (a run's flat plate): a user error naming the file and what it measured, not the
# fit's internal name.
python3 -c "
print('x,y,z')
for i in range(20):
    for k in range(20): print(f'{i * 1e-4:.6g},0.001,{k * 1e-4:.6g}')" > flat.csv
set +e
"$PFSPH" analyze roughness flat.csv > flat.log 2> flat.err; rc=$?
set -e
[[ $rc == 2 ]] && grep -qF "pfsph: error: flat.csv: the surface is flat: its 20 x 20 column heights (face first, along y) are all y = 0.001 m (range 0 m): a flat wall has no roughness to fit a Hurst exponent to" flat.err &&
  ! grep -q "hdc_hurst\|roughness:" flat.err || fail "a flat wall: rc $rc: $(cat flat.err)"
echo "PASS cli_roughness"
