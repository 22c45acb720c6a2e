#!/usr/bin/env bash
# End to end: `pfsph analyze roughness` on a file written by `pfsph export` takes the lattice
# spacing its header records ("pfsph export of ..., dx = D": the CSV's '#' line, the XYZ
# comment, the LAMMPS title) and says so; only a file without one (another program's) has
# its dx inferred from the coordinates' gaps, and --dx still wins over both.
#
# Usage (ctest does this): bash tests/cli_roughness_header_dx_test.sh <pfsph binary> <source dir>
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-roughness-header-dx "$@"
fail() { echo "FAIL: $*" >&2; exit 1; }
CASE="$SRC/validation/cases/hurst-surface.toml"  # (dx = 2e-4 m, 128 x 128 nodes)
dx_of() { python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print(j['dx'], j['nx'], j['dx_from'])" "$1"; }

for ext in csv xyz data; do
  expect_rc 0 export-$ext "$PFSPH" export "$CASE" --out wall.$ext --body fracture
  expect_rc 0 header-$ext "$PFSPH" analyze roughness wall.$ext --normal z --json $ext.json
  grep -qF "dx = 0.0002 m (the file's header (pfsph export))" header-$ext.out || fail "($ext) $(cat header-$ext.out)"
  [[ $(dx_of $ext.json) == "0.0002 128 the file's header (pfsph export)" ]] || fail "($ext) $(dx_of $ext.json)"
done
# The header's dx is the one used: recorded as twice the lattice's, the columns are 2 dx wide
# (65 across the 127 dx the 128 nodes span)
sed '1s/dx = 0.0002/dx = 0.0004/' wall.csv > wide.csv
grep -q "dx = 0.0004" wide.csv || fail "the edited header: $(head -1 wide.csv)"
expect_rc 0 wide "$PFSPH" analyze roughness wide.csv --normal z --json wide.json
[[ $(dx_of wide.json) == "0.0004 65 the file's header (pfsph export)" ]] || fail "(wide) $(dx_of wide.json)"
# Without the header line (another program's file): inferred, and said so (the gap between two
# rounded coordinates: 0.0001999999999999988 m here, where the header gives the case's 2e-4)
grep -v '^#' wall.csv > bare.csv
expect_rc 0 bare "$PFSPH" analyze roughness bare.csv --normal z --json bare.json
grep -qF "(inferred: the smallest coordinate gap)" bare.out || fail "(bare) $(cat bare.out)"
python3 -c "import json, sys; j = json.load(open('bare.json')); sys.exit(not (abs(j['dx'] - 2e-4) < 1e-12 and j['nx'] == 128))" ||
  fail "(bare) $(dx_of bare.json)"
[[ $(dx_of bare.json) == *" 128 inferred: the smallest coordinate gap" ]] || fail "(bare) $(dx_of bare.json)"
# --dx over the header
expect_rc 0 given "$PFSPH" analyze roughness wide.csv --normal z --dx 2e-4 --json given.json
[[ $(dx_of given.json) == "0.0002 128 --dx" ]] || fail "(--dx) $(dx_of given.json)"
echo "PASS"
