#!/usr/bin/env bash
# End to end: fixes from a user walkthrough of `pfsph analyze` (and of `run` and `check`):
#  (a) a path that does not exist: a message naming it and what was expected, exit 2, for
#      every analyze command, run, run --restart, check and export (not CLI11's "run: Path
#      does not exist");
#  (b) a surface at the lattice's 0 (a sum of offsets: 8.8e-20) is printed and written as 0
#      by infiltration and contact-angle (the first 3 ms of a droplet on a sandstone block).
#
# Usage (ctest does this): bash tests/cli_analyze_walkthrough_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-analyze-walkthrough "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
# expect_error LABEL TEXT... -- COMMAND...: exit 2 and every TEXT in its stderr
expect_error() {
  local label=$1 texts=() t
  shift
  while [[ $1 != -- ]]; do texts+=("$1"); shift; done
  shift
  expect_rc 2 "$label" "$@"
  for t in "${texts[@]}"; do
    grep -qF -- "$t" "$label.err" || fail "$label: expected '$t' in: $(cat "$label.err")"
  done
}

step "(a) a missing path names itself and what was expected"
RUNDIR="(expected a run directory holding snapshots.pvd, or its snapshots.pvd)"
for cmd in front sliding infiltration head-profile; do
  expect_error "missing-$cmd" "pfsph: error: no/such: no such file or directory $RUNDIR" -- "$PFSPH" analyze $cmd no/such
done
expect_error missing-ca "pfsph: error: no/such: no such file or directory (expected a snapshot .vtu, or a run directory" -- \
  "$PFSPH" analyze contact-angle no/such
expect_error missing-dp "pfsph: error: no/such.vtu: no such file (expected a snapshot .vtu)" -- \
  "$PFSPH" analyze droplet-pressure no/such.vtu
mkdir adir && : > afile.toml
expect_error dir-dp "pfsph: error: adir: is a directory (expected a snapshot .vtu)" -- "$PFSPH" analyze droplet-pressure adir
expect_error missing-vb "pfsph: error: no/such.vtu: no such file (expected a snapshot .vtu)" -- \
  "$PFSPH" analyze velocity-bands no/such.vtu --plane 0 --edges 0,1e-3
expect_error missing-ro "pfsph: error: no/such.csv: no such file (expected a particle file" -- \
  "$PFSPH" analyze roughness no/such.csv
expect_error missing-run "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" run no/such.toml --quiet
expect_error missing-check "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" check no/such.toml
expect_error dir-check "pfsph: error: adir: is a directory (expected a case file (TOML))" -- "$PFSPH" check adir
expect_error missing-export "pfsph: error: no/such.toml: no such file (expected a case file (TOML))" -- \
  "$PFSPH" export no/such.toml --out x.csv
expect_error missing-restart "pfsph: error: --restart no/such: no such directory (expected the output directory of an earlier run)" -- \
  "$PFSPH" run --restart no/such --quiet
expect_error file-restart "pfsph: error: --restart afile.toml: not a directory" -- "$PFSPH" run --restart afile.toml --quiet
! grep -q "Path does not exist\|File does not exist\|Directory does not exist" ./*.err || fail "(a) a CLI11 message is left"

step "(b) a surface at the lattice's 0 is 0"
# (the block's top particles at -0.6e-3 + 5.5 dx: top + dx/2 = 8.8e-20 in floating point)
cat > drop.toml <<'EOF'
[case]
name = "drop-on-sandstone"
[domain]
lo = [-1.5e-3, -0.6e-3, -1.5e-3]
hi = [1.5e-3, 1.8e-3, 1.5e-3]
escape = "remove"
[particles]
dx = 1.0e-4
h_factor = 3.42
[fluid]
c = 3.5
gamma = 7.0
s_ff = 7.0e-6
[[material]]
name = "sandstone"
porous = true
theta_s = 0.186
theta_r = 0.0
K_s = 6.39e-6
S_s = 3.09e-6
vg_alpha = 1.0
vg_n = 2.0
[gravity]
g = [0.0, -9.81, 0.0]
[time]
end = 0.003
[physics]
richards_every = "auto"
[output]
snapshot_every = 0.0015
series_every = 50
[[body]]
name = "block"
kind = "solid"
material = "sandstone"
lo = [-1.5e-3, -0.6e-3, -1.5e-3]
hi = [1.5e-3, 0.0, 1.5e-3]
psi = -3.8
[[body]]
name = "drop"
kind = "fluid"
shape = "sphere"
center = [0.0, 0.7e-3, 0.0]
radius = 0.6e-3
EOF
expect_rc 0 drop "$PFSPH" run drop.toml --out drop --threads 1 --quiet
expect_rc 0 inf-drop "$PFSPH" analyze infiltration drop --json inf-drop.json
grep -q "surface at y = 0 m;" inf-drop.out || fail "(b) infiltration's surface: $(cat inf-drop.out)"
grep -q '"surface": 0.0' inf-drop.json || fail "(b) inf-drop.json's surface: $(grep surface inf-drop.json)"
LAST=$(ls drop/snapshots/*.vtu | tail -1)
expect_rc 0 ca-drop "$PFSPH" analyze contact-angle "$LAST" --json ca-drop.json
grep -q "^surface y: 0 m$" ca-drop.out || fail "(b) contact-angle's surface: $(cat ca-drop.out)"
grep -q '"surface_y": 0.0' ca-drop.json || fail "(b) ca-drop.json's surface_y: $(grep surface ca-drop.json)"
expect_rc 0 ca-run "$PFSPH" analyze contact-angle drop
grep -q "^surface y: 0 m;" ca-run.out || fail "(b) contact-angle over the run: $(cat ca-run.out)"

echo "cli-analyze-walkthrough: ok"
