#!/usr/bin/env bash
# End to end, [[matrix_source]] edge cases on tests/data/e2e-matrix-source.toml (a short
# run of it):
#  (a) analyze infiltration of a run whose series.csv holds its header alone (the rows cut
#      off; its snapshots are there) reports the snapshots and no source water: it read each
#      source column's last value of no rows (and crashed);
#  (b) a restart whose case.toml lists two sources in the other order is refused naming the
#      source: each source's water in the checkpoint is by position, and would be booked to
#      the other.
#
# Usage (ctest does this): bash tests/cli_matrix_source_edges_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-matrix-source-edges "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
RAIN="$SRC/tests/data/e2e-matrix-source.toml"

step "(a) analyze infiltration of a series of its header alone"
expect_rc 0 short "$PFSPH" run "$RAIN" --out short --threads 1 --quiet --set time.end=20 --set output.snapshot_every=10
head -n 1 short/series.csv > header-only.csv && mv header-only.csv short/series.csv
expect_rc 0 inf "$PFSPH" analyze infiltration short --json inf.json
grep -qF "matrix sources" inf.out && fail "(a) a source line without rows: $(cat inf.out)"
/usr/bin/python3 -c "import json,sys; j=json.load(open('inf.json')); sys.exit(0 if len(j['snapshots']) == 3 and 'water_source_in' not in j else 1)" ||
  fail "(a) analyze infiltration's JSON: $(cat inf.json)"

step "(b) a restart with the sources in the other order"
cp "$RAIN" two.toml
cat >> two.toml <<'TOML'
[[matrix_source]]
name = "drip"
lo = [0.0, 0.0, 0.0]
hi = [0.02, 0.02, 0.01]
rate = 4e-10
TOML
expect_rc 0 two "$PFSPH" run two.toml --out two --threads 1 --quiet --set time.max_steps=40 --set output.checkpoint_every=40
/usr/bin/python3 - two/case.toml <<'PY'
import sys
text = open(sys.argv[1]).read()
sep = "\n[[matrix_source]]\n"
head, rain, drip = text.split(sep)
open(sys.argv[1], "w").write(head + sep + drip.rstrip("\n") + "\n" + sep + rain)
PY
expect_rc 2 swapped "$PFSPH" run --restart two --threads 1 --quiet --set time.max_steps=80
err_has swapped "'matrix_source.drip' differs from the case that wrote the checkpoint"
# (without its series.csv, whose header had said so, the restart went on with the sources'
# water swapped: drip's run.json had rain's requested volume)
rm two/series.csv
expect_rc 2 swapped-no-series "$PFSPH" run --restart two --threads 1 --quiet --set time.max_steps=80
err_has swapped-no-series "'matrix_source.drip' differs from the case that wrote the checkpoint"
echo "PASS"
