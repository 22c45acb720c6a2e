#!/usr/bin/env bash
# End to end: water a porous matrix gives to the fluid (its total head above the water's:
# a wall held at psi = +0.5 m) is booked to the fluid particles (Theta_f > 1, spec §4 has no
# exfiltration), the balance holds, and the run says so in a warning (stderr and run.json);
# the same box held at psi = -0.5 m takes water up and gives no such warning.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup exfiltration "$@"
SETS=(--threads 1 --quiet --set time.max_steps=60 --set material.wall.porous=true
  --set material.wall.theta_s=0.186 --set material.wall.theta_r=0 --set material.wall.K_s=1e-4
  --set material.wall.S_s=3.09e-6 --set material.wall.vg_alpha=1.0 --set material.wall.vg_n=2.0
  --set body.walls.fixed_head=true)
expect_rc 0 wet "$PFSPH" run "$CASE" --out wet "${SETS[@]}" --set body.walls.psi=0.5
grep -q "took up water from the matrix beyond saturation" wet.err || fail "no warning on stderr: $(cat wet.err)"
expect_rc 0 dry "$PFSPH" run "$CASE" --out dry "${SETS[@]}" --set body.walls.psi=-0.5
if grep -q "beyond saturation" dry.err; then fail "a warning for a matrix that takes water up: $(cat dry.err)"; fi
python3 - <<'PY' || fail "run.json or series.csv"
import csv, json
for d, want in (("wet", True), ("dry", False)):
    j = json.load(open(f"{d}/run.json"))
    has = any("beyond saturation" in w for w in j.get("warnings", []))
    assert has == want, (d, j.get("warnings"))
    rows = list(csv.DictReader(open(f"{d}/series.csv")))
    fluid = [float(r["water_fluid"]) for r in rows]
    drift = max(abs(float(r["water_drift"])) for r in rows)
    assert drift < 1e-12, (d, drift)
    # the fluid's water rises above its 1000 particles' worth when wet, falls when dry
    v0 = 2e-4 ** 3
    assert (fluid[-1] > 1000 * v0 * 1.01) == want, (d, fluid[0], fluid[-1])
PY
echo "PASS"
