#!/usr/bin/env bash
# End to end: the single-snapshot analyses on droplets where the answer is known, and their
# outputs. contact-angle and droplet-pressure on a droplet straddling a periodic face give what
# they give away from it, and not on a closed domain; a ridge along a periodic axis has no angle
# in the plane along it (null / nan, warned of); droplet-pressure measures the largest droplet and says how many fluid
# particles it left out; the column bins do not depend on the particles' order; outputs that
# are files of the run directory are refused; CSV fields with a comma are quoted; an inclined
# surface is warned about; a failed fit names surface y and --surface-y.
#
# Usage (ctest does this): bash tests/cli_analyze_droplets_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-droplets "$@"

failures=0
bad() { echo "FAIL [$1]: $2" >&2; failures=$((failures + 1)); }
ok() { echo "ok   [$1]"; }
A() { "$PFSPH" analyze "$@"; }

# The case: dx = 0.1 mm, periodic in x and z over 3.2 mm; sites at lo + (i + 1/2) dx, so x = 0
# is a cell face. A slab y in [-0.4, 0) mm (surface y = 0).
write_case() {  # write_case FILE PERIODIC [EXTRA BODY TOML]
  cat > "$1" <<EOF
[case]
name = "droplets"
[domain]
lo = [-1.6e-3, -4.0e-4, -1.6e-3]
hi = [1.6e-3, 1.6e-3, 1.6e-3]
periodic = $2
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
name = "slab"
s_sf = 1.0e-5
[gravity]
g = [0.0, -9.81, 0.0]
[time]
end = 1.0e-3
[[body]]
name = "water"
kind = "fluid"
shape = "sphere"
center = [0.0, 8.0e-4, 0.0]
radius = 5.0e-4
${3:-}
EOF
}
write_case per.toml "[true, false, true]"
write_case closed.toml "[false, false, false]"
write_case inclined.toml "[false, false, false]" '[[body]]
name = "ramp"
kind = "solid"
shape = "surface"
material = "slab"
lo = [-1.0e-3, 0.0, -1.0e-3]
hi = [1.0e-3, 0.0, 1.0e-3]
surface = { type = "flat", base = 2.0e-4, thickness = 1.0e-4, inclination_deg = 10.0 }'

cat > make.py <<'PY'
import os, random, sys
sys.path.insert(0, os.environ["PFSPH_TEST_DATA"])
from vtu_writer import vtu
dx, L, lo = 1e-4, 3.2e-3, -1.6e-3
site = lambda i: lo + (i + 0.5) * dx
n = 32
slab = [(site(i), -4e-4 + (j + 0.5) * dx, site(k)) for i in range(n) for j in range(4) for k in range(n)]
def wrap(x): return x - L * ((x - lo) // L)
def cap(theta_R=8e-4):  # a hemisphere (90 deg) of radius 8 dx centred on the face x = z = 0
    return [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for j in range(10) for k in range(n)
            if site(i) ** 2 + ((j + 0.5) * dx) ** 2 + site(k) ** 2 < theta_R ** 2]
def ball(cx, cy, cz, R):
    return [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for j in range(16) for k in range(n)
            if (site(i) - cx) ** 2 + ((j + 0.5) * dx - cy) ** 2 + (site(k) - cz) ** 2 < R ** 2]
def snap(path, fluid, solid=slab):
    vtu(path, 0.0, solid + fluid, [1] * len(solid) + [0] * len(fluid), mat=[0] * (len(solid) + len(fluid)))
c = cap()
snap("cap.vtu", c)
snap("cap_wrapped.vtu", [(wrap(x + 0.5 * L), y, wrap(z + 0.5 * L)) for x, y, z in c])
random.seed(3)
for s in range(3):
    p = c[:]
    random.shuffle(p)
    snap(f"cap_perm{s}.vtu", p)
b = ball(0.05e-3, 0.8e-3, 0.05e-3, 5e-4)  # centred on a site
snap("ball.vtu", b, [])
snap("ball_wrapped.vtu", [(wrap(x + 0.5 * L), y, z) for x, y, z in b], [])
one = ball(-0.65e-3, 0.8e-3, 0.05e-3, 3e-4)
two = ball(0.75e-3, 0.8e-3, 0.05e-3, 2.5e-4)
snap("one.vtu", one, [])
snap("two.vtu", one + two, [])
# a wall rising to y = 0.95 mm beside the cap: "the top of all solids" is its top
wall = [(site(30), (j + 0.5) * dx, site(k)) for j in range(10) for k in range(n)]
snap("wall.vtu", c, slab + wall)
# a 60 deg ridge along the periodic z (R = 1 mm, its axis 0.5 mm below the surface): it fills the period
ridge = [(site(i), (j + 0.5) * dx, site(k)) for i in range(n) for j in range(10) for k in range(n)
         if site(i) ** 2 + ((j + 0.5) * dx + 0.5e-3) ** 2 < 1e-3 ** 2]
snap("ridge.vtu", ridge)
PY
/usr/bin/python3 make.py

num() { /usr/bin/python3 -c "import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
same() {  # same LABEL A B TOL: |A - B| <= TOL
  /usr/bin/python3 -c "import sys; a, b, t = map(float, sys.argv[1:]); sys.exit(0 if abs(a - b) <= t else 1)" "$2" "$3" "$4" \
    && ok "$1" || bad "$1" "$2 vs $3"
}

# 1. contact-angle across the periodic face: the same angles as away from it
A contact-angle cap.vtu --case per.toml --json cap.json > cap.log
A contact-angle cap_wrapped.vtu --case per.toml --json wrapped.json > wrapped.log
for k in theta_x_deg theta_z_deg base_radius_x; do
  same "ca-periodic-$k" "$(num cap.json $k)" "$(num wrapped.json $k)" 1e-6
done
same ca-90 "$(num cap.json theta_mean_deg)" 90 3
# (a closed domain does not unwrap: the quarters are four droplets, and the one measured, a quarter
# cap, fits another angle, ~161 deg. The command must succeed and write its JSON: a missing file
# passed before.)
rc=0
A contact-angle cap_wrapped.vtu --case closed.toml --json closed.json > closed.log 2>&1 || rc=$?
if [[ $rc -ne 0 || ! -s closed.json ]]; then
  bad ca-closed "exit $rc, closed.json $( [[ -s closed.json ]] && echo written || echo missing): $(cat closed.log)"
elif /usr/bin/python3 -c "import sys; sys.exit(0 if abs(float(sys.argv[1]) - float(sys.argv[2])) >= 1 else 1)" \
    "$(num closed.json theta_x_deg)" "$(num cap.json theta_x_deg)"; then
  ok ca-closed
else
  bad ca-closed "a closed domain gave the periodic answer"
fi
# 1b. a ridge along the periodic z fills the period: no angle in the zy-plane (null / nan, warned of),
# theta_mean the xy-plane's alone
A contact-angle ridge.vtu --case per.toml --json ridge.json --csv ridge.csv > ridge.log 2> ridge.err
/usr/bin/python3 - <<'PY' && ok ca-ridge || bad ca-ridge "$(cat ridge.log ridge.err ridge.csv)"
import csv, json
j = json.load(open("ridge.json"))
assert j["theta_z_deg"] is None and j["epsilon_deg"] is None and j["R_z"] is None, j
assert abs(j["theta_x_deg"] - 60) < 4 and j["theta_mean_deg"] == j["theta_x_deg"], j
assert "fills the periodic domain along z" in j["warning"], j
row = dict(zip(*csv.reader(open("ridge.csv"))))
assert row["theta_z_deg"] == "nan" and row["epsilon_deg"] == "nan" and float(row["theta_x_deg"]) == j["theta_x_deg"], row
PY
grep -q "theta_z: n/a (the droplet fills the periodic z" ridge.log && grep -q "warning: the droplet fills the periodic domain along z" ridge.err \
  && ok ca-ridge-text || bad ca-ridge-text "$(cat ridge.log ridge.err)"
# 2. the run-directory mode too
mkdir -p run/snapshots && cp per.toml run/case.toml && cp cap_wrapped.vtu run/snapshots/snap_000000.vtu
printf '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n<Collection>\n<DataSet timestep="0" group="" part="0" file="snapshots/snap_000000.vtu"/>\n</Collection>\n</VTKFile>\n' > run/snapshots.pvd
A contact-angle run --json series.json > series.log
same ca-series-periodic "$(num series.json theta_mean_deg)" "$(num cap.json theta_mean_deg)" 1e-6
# 3. the particles' order does not change the angle (the cap's centroid lies on a cell face)
for s in 0 1 2; do
  A contact-angle cap_perm$s.vtu --case per.toml --json perm$s.json > /dev/null
  same "ca-order-$s" "$(num perm$s.json theta_x_deg)" "$(num cap.json theta_x_deg)" 1e-6
  same "ca-order-eps-$s" "$(num perm$s.json epsilon_deg)" 0 1e-6
done

# 4. droplet-pressure across the periodic face: the same numbers
A droplet-pressure ball.vtu --case per.toml --json ball.json > ball.log
A droplet-pressure ball_wrapped.vtu --case per.toml --json ballw.json > ballw.log
for k in R_eq P_virial n_core rho_mean_core; do
  same "dp-periodic-$k" "$(num ballw.json $k)" "$(num ball.json $k)" "$(/usr/bin/python3 -c "print(abs($(num ball.json $k)) * 1e-6 + 1e-12)")"
done
same dp-R "$(num ball.json R_eq)" 5e-4 1e-5
# 5. two droplets: the larger one is measured, the other's particles are counted as left out
A droplet-pressure one.vtu --case per.toml --json one.json > one.log
A droplet-pressure two.vtu --case per.toml --json two.json > two.log
same dp-two-R "$(num two.json R_eq)" "$(num one.json R_eq)" 1e-12
same dp-two-n "$(num two.json n_fluid)" "$(num one.json n_fluid)" 0
[[ $(num two.json n_left_out) -gt 0 && $(num one.json n_left_out) -eq 0 ]] && ok dp-left-out \
  || bad dp-left-out "n_left_out $(num two.json n_left_out) / $(num one.json n_left_out)"
grep -q "other fluid particles left out" two.log && ok dp-left-out-text || bad dp-left-out-text "$(cat two.log)"

# 5b. a droplet on a solid is not a free droplet: droplet-pressure warns (stderr and JSON)
A droplet-pressure cap.vtu --case per.toml --json sessile.json > sessile.log 2> sessile.err
grep -q "warning: .* solid particles lie within .* of the droplet's centre" sessile.err && \
  /usr/bin/python3 -c "import json; assert 'free droplet' in json.load(open('sessile.json'))['warning']" \
  && ok dp-sessile-warning || bad dp-sessile-warning "$(cat sessile.err)"
# (the R = 5 dx ball's virial sphere holds 60 particles: warned of as noisy, but not as touching a solid)
A droplet-pressure ball.vtu --case per.toml --json free.json > free.log 2> free.err
! grep -q "solid particles lie within" free.err && grep -q "holds 60 particles, fewer than 100" free.err &&
  /usr/bin/python3 -c "import json; assert 'free droplet' not in json.load(open('free.json')).get('warning', '')" \
  && ok dp-free-no-warning || bad dp-free-no-warning "$(cat free.err)"

# 6. outputs that are files of the run directory are refused, the files stay
printf 'x\n' > run/overrides.txt && printf 'ckpt' > run/checkpoint.bin
cp run/case.toml case.before
for f in case.toml overrides.txt checkpoint.bin; do
  rc=0
  A contact-angle run --csv run/$f > o.log 2> o.err || rc=$?
  [[ $rc -eq 2 ]] && grep -q "run/$f" o.err && ok "out-run-$f" || bad "out-run-$f" "exit $rc: $(cat o.err)"
  rc=0
  A droplet-pressure run/snapshots/snap_000000.vtu --json run/$f > o.log 2> o.err || rc=$?
  [[ $rc -eq 2 ]] && ok "out-snap-$f" || bad "out-snap-$f" "exit $rc: $(cat o.err)"
done
cmp -s case.before run/case.toml && [[ $(cat run/checkpoint.bin) == ckpt ]] && ok out-run-kept || bad out-run-kept "a run file was overwritten"

# 7. a snapshot path with a comma and a quote: the CSV field is quoted (RFC 4180)
mkdir -p 'c,o"mma' && cp cap.vtu 'c,o"mma/s,1.vtu'
A contact-angle 'c,o"mma/s,1.vtu' --case per.toml --csv comma.csv > /dev/null
/usr/bin/python3 - <<'PY' && ok csv-quoted || bad csv-quoted "$(cat comma.csv)"
import csv
head, row = list(csv.reader(open("comma.csv")))
assert len(head) == len(row), (head, row)
assert dict(zip(head, row))["snapshot"] == 'c,o"mma/s,1.vtu', row
PY

# 8. messages: a failed fit names surface y and --surface-y; an inclined surface is warned about
rc=0
A contact-angle wall.vtu --case per.toml > w.log 2> w.err || rc=$?
[[ $rc -eq 2 ]] && grep -q "surface y = 0.001 m" w.err && grep -q -- "--surface-y" w.err && ok fit-message \
  || bad fit-message "exit $rc: $(cat w.err)"
A contact-angle wall.vtu --case per.toml --surface-y 0 > /dev/null && ok fit-surface-y || bad fit-surface-y "--surface-y 0 failed"
A contact-angle cap.vtu --case inclined.toml --json incl.json > incl.log 2> incl.err
grep -q "warning: body 'ramp' is inclined" incl.err && grep -q '"warning"' incl.json && ok inclined-warning \
  || bad inclined-warning "$(cat incl.err)"

if [[ $failures -ne 0 ]]; then
  echo "FAIL: cli_analyze_droplets: $failures check(s) failed" >&2
  exit 1
fi
echo "PASS: cli_analyze_droplets"
