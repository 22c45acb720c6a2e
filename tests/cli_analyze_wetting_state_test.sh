#!/usr/bin/env bash
# End to end: `pfsph analyze wetting-state` on hand-written snapshots of a droplet on square
# blocks (dx = 0.1 mm, blocks 0.2 mm, gaps 0.2 mm, H = 0.4 mm, tops at y = 0, periodic x and
# z): gaps empty (Cassie, fill 0), filled (Wenzel, fill 1), upper half full and a quarter of
# the lower half (Cassie-Wenzel); the roughness from the case's surface body; the same numbers
# for the droplet wrapped across the periodic faces; the CSV's columns; a run directory's
# series (not landed, Cassie, Wenzel) and its state changes; the refusals (a flat surface, no
# surface body, no fluid, --from on a snapshot).
#
# Usage (ctest does this): bash tests/cli_analyze_wetting_state_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-wetting-state "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
PY=/usr/bin/python3
A() { "$PFSPH" analyze "$@"; }

write_case() {  # write_case FILE SURFACE_TOML
  cat > "$1" <<EOF
[case]
name = "wetting"
[domain]
lo = [0.0, -8.0e-4, 0.0]
hi = [4.0e-3, 1.2e-3, 4.0e-3]
periodic = [true, false, true]
[particles]
dx = 1.0e-4
h = 3.42e-4
rho0 = 1000.0
[fluid]
c = 2.5
gamma = 7.0
mu = 1.296e-3
s_ff = 1.0e-5
[[material]]
name = "blocks"
s_sf = 0.0
[gravity]
g = [0.0, -9.81, 0.0]
[time]
end = 1.0e-3
[[body]]
name = "droplet"
kind = "fluid"
shape = "sphere"
center = [2.0e-3, 6.0e-4, 2.0e-3]
radius = 5.0e-4
$2
EOF
}
write_case case.toml '[[body]]
name = "surface"
kind = "solid"
shape = "surface"
material = "blocks"
lo = [0.0, 0.0, 0.0]
hi = [4.0e-3, 0.0, 4.0e-3]
surface = { type = "blocks", base = 0.0, H = 4.0e-4, l = 2.0e-4, d = 2.0e-4, thickness = 3.0e-4 }'
write_case flat.toml '[[body]]
name = "plate"
kind = "solid"
shape = "surface"
material = "blocks"
lo = [0.0, 0.0, 0.0]
hi = [4.0e-3, 0.0, 4.0e-3]
surface = { type = "flat", base = 0.0, thickness = 3.0e-4 }'
write_case nobody.toml ''

cat > make.py <<'PY'
import os, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu
dx, n, L = 1e-4, 40, 4e-3
site = lambda i: (i + 0.5) * dx
on_block = lambda i, k: i % 4 < 2 and k % 4 < 2
blocks = [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for k in range(n) for j in range(-7, 0)
          if j < -4 or on_block(i, k)]
flat = [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for k in range(n) for j in range(-3, 0)]
def droplet(fill, ci=20, ck=20, lift=0):  # a cylinder of radius 8.5 dx, 6 layers, and the gap sites under it where fill
    f = []
    for i in range(ci - 10, ci + 10):
        for k in range(ck - 10, ck + 10):
            if (i + 0.5 - ci) ** 2 + (k + 0.5 - ck) ** 2 >= 8.5 ** 2: continue
            f += [(site(i), (j + 0.5 + lift) * dx, site(k)) for j in range(6)]
            if not on_block(i % n, k % n):
                f += [(site(i), (j + 0.5) * dx, site(k)) for j in range(-4, 0) if fill(i, j, k)]
    return f
wrap = lambda p: (p[0] % L, p[1], p[2] % L)
def snap(path, fluid, solid=blocks, t=0.0):
    vtu(path, t, solid + fluid, [1] * len(solid) + [0] * len(fluid), mat=[0] * (len(solid) + len(fluid)))
cassie, wenzel = droplet(lambda i, j, k: False), droplet(lambda i, j, k: True)
between = droplet(lambda i, j, k: j >= -2 or (j == -3 and i % 2 == 0))
snap("cassie.vtu", cassie)
snap("wenzel.vtu", wenzel)
snap("between.vtu", between)
snap("wrapped.vtu", [wrap(p) for p in droplet(lambda i, j, k: j >= -2, 0, 0)])
snap("upper.vtu", droplet(lambda i, j, k: j >= -2))
snap("flat.vtu", droplet(lambda i, j, k: False), flat)
snap("dry.vtu", [])
# A run: the droplet above the tops (not landed), then Cassie, then Wenzel.
os.makedirs("run/snapshots")
lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
for k, (t, f) in enumerate([(0.0, droplet(lambda i, j, k: False, lift=3)), (1e-3, cassie), (2e-3, wenzel)]):
    name = f"snapshots/snap_{k:06d}.vtu"
    snap(os.path.join("run", name), f, t=t)
    lines.append(f'<DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
open("run/snapshots.pvd", "w").write("\n".join(lines + ["</Collection>", "</VTKFile>", ""]))
open("run/case.toml", "w").write(open("case.toml").read())
PY
$PY make.py

get() { $PY -c "import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
want() {  # want LABEL FILE KEY VALUE
  [[ $(get "$2" "$3") == "$4" ]] || fail "$1: $3 = $(get "$2" "$3"), expected $4"
}

# 1. The three states, the roughness from the case's surface body.
expect_rc 0 cassie A wetting-state cassie.vtu --case case.toml --json cassie.json
grep -qF "roughness: tops at y = 0 m, gaps 0.0004 m deep (floors at y = -0.0004 m; body 'surface', blocks)" cassie.out ||
  fail "roughness line: $(cat cassie.out)"
grep -qF "state: Cassie (fill_lower 0 < 0.1: the liquid rests on the tops)" cassie.out || fail "cassie: $(cat cassie.out)"
want cassie cassie.json state Cassie
want cassie cassie.json fill_lower 0.0
want cassie cassie.json fill_upper 0.0
want cassie cassie.json n_below_top 0
no_warning cassie
expect_rc 0 wenzel A wetting-state wenzel.vtu --case case.toml --json wenzel.json
want wenzel wenzel.json state Wenzel
want wenzel wenzel.json fill_lower 1.0
want wenzel wenzel.json fill_upper 1.0
[[ $(get wenzel.json n_sites_lower) == $(get cassie.json n_sites_lower) ]] || fail "the gap sites differ with the fill"
[[ $(get wenzel.json n_below_top) == $(( $(get wenzel.json n_fluid_lower) + $(get wenzel.json n_fluid_upper) )) ]] ||
  fail "n_below_top is not the gaps' fluid"
expect_rc 0 between A wetting-state between.vtu --case case.toml --json between.json
want between between.json state Cassie-Wenzel
$PY -c "import json; f = json.load(open('between.json'))['fill_lower']; assert 0.2 < f < 0.3, f" ||
  fail "between: fill_lower $(get between.json fill_lower)"
grep -qF "state: Cassie-Wenzel (0.1 <= fill_lower" between.out || fail "between: $(cat between.out)"

# 2. Across the periodic faces (the droplet centred on the corner x = z = 0): the same numbers.
expect_rc 0 upper A wetting-state upper.vtu --case case.toml --json upper.json
expect_rc 0 wrapped A wetting-state wrapped.vtu --case case.toml --json wrapped.json
for k in n_droplet n_footprint_columns n_sites_upper n_sites_lower n_fluid_upper n_fluid_lower state; do
  [[ $(get upper.json $k) == $(get wrapped.json $k) ]] || fail "periodic: $k $(get upper.json $k) vs $(get wrapped.json $k)"
done
want wrapped wrapped.json n_left_out 0

# 3. The CSV: one row, the documented columns in order.
expect_rc 0 csv A wetting-state wenzel.vtu --case case.toml --csv w.csv
[[ $(head -1 w.csv) == "snapshot,time,surface_y,depth,n_droplet,n_left_out,n_contact,n_footprint_columns,n_gap_columns,footprint_x_lo,footprint_x_hi,footprint_z_lo,footprint_z_hi,n_fluid_upper,n_sites_upper,fill_upper,n_fluid_lower,n_sites_lower,fill_lower,n_below_top,state" ]] ||
  fail "CSV header: $(head -1 w.csv)"
[[ $(tail -1 w.csv) == *",1,"*",Wenzel" ]] || fail "CSV row: $(tail -1 w.csv)"

# 4. Options: --depth and --surface-y replace the body's; both need no body.
expect_rc 0 opts A wetting-state wenzel.vtu --case nobody.toml --surface-y 0 --depth 4e-4 --json opts.json
for k in n_sites_lower n_fluid_lower fill_lower state; do
  [[ $(get opts.json $k) == $(get wenzel.json $k) ]] || fail "options: $k"
done
grep -qF "(floors at y = -0.0004 m; --surface-y and --depth)" opts.out || fail "options' source: $(cat opts.out)"
expect_rc 0 deep A wetting-state cassie.vtu --case case.toml --depth 6e-4 --json deep.json
grep -qF "body 'surface', blocks; depth from --depth" deep.out || fail "--depth's source: $(cat deep.out)"

# 5. A run directory: one row per snapshot (one without a state too: empty, with the reason); the changes.
expect_rc 0 series A wetting-state run --csv s.csv --json s.json
grep -q "^run: run (3 snapshots)" series.out || fail "series header: $(cat series.out)"
grep -qF "(no state: the droplet (" series.out || fail "not landed: $(cat series.out)"
grep -qF "states: Cassie from t = 0.001 s, Wenzel from t = 0.002 s" series.out || fail "changes: $(cat series.out)"
$PY - <<'PY' || fail "series outputs"
import csv, json
rows = list(csv.DictReader(open("s.csv")))
assert [r["state"] for r in rows] == ["", "Cassie", "Wenzel"], rows
assert [float(r["time"]) for r in rows] == [0, 1e-3, 2e-3]
assert rows[0]["reason"].startswith("the droplet (") and rows[0]["fill_lower"] == "" and rows[1]["reason"] == "", rows
one = json.load(open("wenzel.json"))
assert float(rows[2]["fill_lower"]) == one["fill_lower"] and int(rows[2]["n_sites_lower"]) == one["n_sites_lower"]
j = json.load(open("s.json"))
assert j["state"] == "Wenzel" and j["n_measured"] == 2 and j["n_without_state"] == 1, j
assert [r["state"] for r in j["series"]] == [None, "Cassie", "Wenzel"], j["series"]
assert j["series"][0]["reason"].startswith("the droplet (") and j["series"][0]["fill_lower"] is None, j["series"][0]
assert j["series"][1]["reason"] is None and j["t_from"] == 1e-3 and j["fill_lower"] == one["fill_lower"], j
assert [c["state"] for c in j["changes"]] == ["Cassie", "Wenzel"], j["changes"]
PY
expect_rc 0 window A wetting-state run --to 1e-3 --json win.json
want window win.json state Cassie

# 6. Refusals.
expect_error flat "body 'plate' is a flat surface: no gaps under a droplet to fill" -- \
  A wetting-state flat.vtu --case flat.toml
expect_error flat-given "no gap site in the droplet's footprint" "a flat surface has no gaps to fill" -- \
  A wetting-state flat.vtu --case flat.toml --surface-y 0 --depth 4e-4
expect_error nobody "the case has no surface body to take the roughness from; pass --surface-y Y" -- \
  A wetting-state cassie.vtu --case nobody.toml
expect_error dry "dry.vtu: no fluid particles" "no droplet to measure" -- A wetting-state dry.vtu --case case.toml
expect_error shallow "leaves no lattice layer in the lower half of the gaps" -- \
  A wetting-state cassie.vtu --case case.toml --depth 1e-4
expect_error snap-from "--from and --to need a run directory, not a snapshot" -- \
  A wetting-state cassie.vtu --case case.toml --from 0
expect_error run-early "no snapshot in the window's 1 snapshot gave a wetting state" "does not reach the roughness tops" -- \
  A wetting-state run --to 0
expect_error same-out "--json" -- A wetting-state run --json run/case.toml

echo "cli-analyze-wetting-state: ok"
