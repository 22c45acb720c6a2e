#!/usr/bin/env bash
# The viscous term tested by physics in the fast suite: validation study `poiseuille-flow`
# (flow from rest between parallel plates at 10, 20 and 40 layers, about 40 s on 2 cores)
# must PASS: the steady curvature within 3 % of F/nu, the no-slip planes 0-1 dx inside the
# walls, the transient within 2 % of the analytic series, first-order convergence of the
# mean velocity to the parallel-plate law (docs/validation.md, "poiseuille-flow").
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup poiseuille "$@"

rc=0
python3 "$SRC/validation/validate.py" --pfsph "$PFSPH" --study poiseuille-flow --out val > val.out 2> val.err || rc=$?
cat val.out
[[ $rc -eq 0 ]] || fail "the study failed (exit $rc): $(tail -3 val.err)"
grep -q "^validate: poiseuille-flow PASS " val.out || fail "no PASS line"
[[ -s val/poiseuille-flow.csv && -s val/poiseuille-flow.png ]] || fail "the table or the plot is missing"
[[ $(wc -l < val/poiseuille-flow.csv) -eq 4 ]] || fail "the table has not one row per resolution: $(cat val/poiseuille-flow.csv)"
echo "PASS"
