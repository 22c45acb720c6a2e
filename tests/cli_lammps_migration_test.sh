#!/usr/bin/env bash
# End to end: a study moved from the thesis's LAMMPS to pfsph (docs/case-format.md, "Coming
# from LAMMPS").
#  (a) the guide's example case, taken from the doc as it stands, reads a LAMMPS data file
#      as the thesis's LAMMPS wrote it (`Atoms # meso`, image flags, Masses of rho0 dx^3,
#      the sc lattice starting at the box corner, CRLF line ends), checks without a warning,
#      saying what each type became, and runs two steps; without its offset the warning
#      gives that offset;
#  (b) `Atoms # meso` reads as `Atoms # sph` (the same columns): the same particles;
#  (c) `kind` over a file of walls and water warns with the count of each type; a `types`
#      table mapping them alike, or a file of one type, does not;
#  (d) `pfsph export --atom-style sph` writes a LAMMPS data file of that style as read_data
#      documents it (header counts, a Masses line per type, 8 columns per atom, types in
#      range, unique ids, atoms inside the box), which reads back to the same particles; a
#      snapshot whose water has gone past a closed side warns that the box does not hold it.
#
# Usage (ctest does this): bash tests/cli_lammps_migration_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-lammps-migration "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
DOC="$SRC/docs/case-format.md"

# (a) The guide's TOML block.
/usr/bin/python3 - "$DOC" > from-lammps.toml <<'PY' || fail "no TOML example in the doc's 'Coming from LAMMPS'"
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
m = re.search(r"^## Coming from LAMMPS\n(.*?)(?=^## |\Z)", text, re.S | re.M)
if not m: sys.exit(1)
blocks = re.findall(r"```toml\n(.*?)```", m.group(1), re.S)
if not blocks: sys.exit(1)
print(blocks[0], end="")
PY
grep -q 'file = "fracture.data"' from-lammps.toml || fail "the guide's case reads no fracture.data: $(cat from-lammps.toml)"

# fracture.data: two 4-layer walls (type 1) across z, water (type 2) in the gap's top, on
# LAMMPS's sc lattice of 2e-4 m from the box corner (0, 0, 0), as write_data of the
# thesis's time wrote atom style meso: 'id type rho e cv x y z ix iy iz', CRLF line ends.
/usr/bin/python3 - <<'PY'
dx = 2e-4
walls, water = [], []
for i in range(20):
    for j in range(30):
        for k in range(18):
            p = (i * dx, j * dx, k * dx)
            if k < 4 or k >= 14:
                walls.append(p)
            elif 20 <= j < 28:
                water.append(p)
def write(path, style, atoms, eol):
    lines = ["LAMMPS data file via write_data, version 5 Jun 2019, timestep = 0", "",
             f"{len(atoms)} atoms", f"{len({t for t, _ in atoms})} atom types", "",
             "0 0.004 xlo xhi", "0 0.006 ylo yhi", "0 0.0036 zlo zhi", "", "Masses", ""]
    lines += [f"{t} 8e-09" for t in sorted({t for t, _ in atoms})]
    lines += ["", f"Atoms # {style}", ""]
    for n, (t, (x, y, z)) in enumerate(atoms, 1):
        lines.append(f"{n} {t} 1000 0 1 {x!r} {y!r} {z!r} 0 0 0")
    open(path, "w", newline="").write(eol.join(lines) + eol)
both = [(1, p) for p in walls] + [(2, p) for p in water]
write("fracture.data", "meso", both, "\r\n")
write("fracture-sph.data", "sph", both, "\n")
write("walls-only.data", "meso", [(1, p) for p in walls], "\n")
PY

expect_rc 0 check "$PFSPH" check from-lammps.toml --threads 1
grep -q "^particles: 1600 fluid, 4800 solid, 6400 total" check.out || fail "the guide's case: $(cat check.out)"
grep -qxF "body 'fracture' reads fracture.data: type 1: 4800 'rock', type 2: 1600 fluid" check.out ||
  fail "check does not say what the file's types became: $(cat check.out)"
no_warning check
# (a types table with the roles swapped checks as well, but says what each type became)
sed 's/^types = .*/types = { 1 = "fluid", 2 = "rock" }/' from-lammps.toml > swapped.toml
expect_rc 0 swapped "$PFSPH" check swapped.toml --threads 1 --set time.max_steps=1
grep -qxF "body 'fracture' reads fracture.data: type 1: 4800 fluid, type 2: 1600 'rock'" swapped.out ||
  fail "swapped types: $(cat swapped.out)"
expect_rc 0 run "$PFSPH" run from-lammps.toml --out run --threads 1 --quiet --set time.max_steps=2
no_warning run
[[ -f run/snapshots.pvd ]] || fail "the guide's case ran but wrote no snapshots.pvd"

# Without the offset the atoms lie dx/2 off pfsph's sites: the warning gives the offset.
sed '/^offset/d' from-lammps.toml > no-offset.toml
expect_rc 0 no-offset "$PFSPH" check no-offset.toml --threads 1 --set time.max_steps=1
err_has no-offset "6400 of 6400 particles lie more than dx/4 from a lattice site" \
  "all 6400 of them sit the same distance off the sites, and offset = [0.0001, 0.0001, 0.0001] puts them on the sites"
# (on the sites, or off them by no one shift: no offset is offered)
/usr/bin/python3 - fracture-sph.data > jittered.data <<'PY'
import sys
for n, line in enumerate(open(sys.argv[1]).read().split("\n")):
    w = line.split()
    if len(w) == 11 and w[0].isdigit():
        w[5] = repr(float(w[5]) + (1.0e-4 if int(w[0]) % 2 else 0.0))
        line = " ".join(w)
    print(line)
PY
sed 's/"fracture.data"/"jittered.data"/' no-offset.toml > jittered.toml
expect_rc 0 jittered "$PFSPH" check jittered.toml --threads 1 --set time.max_steps=1
err_has jittered "6400 of 6400 particles lie more than dx/4 from a lattice site"
err_lacks jittered "puts them on the sites"
# (a file in far coordinates, taken back by an offset of -1000 m: the offered offset has the
# digits that move it by dx/2, -999.9999 m, where 6 digits said -1000, the offset as it was;
# off the sites, two of its atoms fall into one cell)
/usr/bin/python3 - fracture-sph.data > far.data <<'PY'
import sys
for line in open(sys.argv[1]).read().split("\n"):
    w = line.split()
    if len(w) == 11 and w[0].isdigit():
        w[5:8] = [repr(float(v) + 1000.0) for v in w[5:8]]
    elif len(w) == 4 and w[2].endswith("lo"):
        w[0:2] = [repr(float(v) + 1000.0) for v in w[0:2]]
    print(" ".join(w))
PY
sed -e 's/"fracture.data"/"far.data"/' -e 's/^\(file = .*\)$/\1\noffset = [-1000.0, -1000.0, -1000.0]/' no-offset.toml > far.toml
expect_rc 2 far "$PFSPH" check far.toml --threads 1 --set time.max_steps=1
err_has far "offset = [-999.9999, -999.9999, -999.9999] puts them on the sites"

# (b) meso and sph: one set of particles (the export names neither file's style).
sed 's/"fracture.data"/"fracture-sph.data"/' from-lammps.toml > from-sph.toml
expect_rc 0 exp-meso "$PFSPH" export from-lammps.toml --out meso.csv
expect_rc 0 exp-sph "$PFSPH" export from-sph.toml --out sph.csv
diff <(grep -v '^#' meso.csv) <(grep -v '^#' sph.csv) > /dev/null || fail "Atoms # meso and # sph read differently"
[[ $(grep -c ',fluid$' meso.csv) == 1600 && $(grep -c ',rock$' meso.csv) == 4800 ]] ||
  fail "meso.csv: not 1600 fluid and 4800 rock particles"

# (c) kind over several types.
sed 's/^types = .*/kind = "fluid"/' from-lammps.toml > kind.toml
expect_rc 0 kind "$PFSPH" check kind.toml --threads 1 --set time.max_steps=1
err_has kind "fracture.data: body 'fracture' (kind.toml:" "gives kind = \"fluid\", so all 6400 particles of the file become fluid" \
  "(type 1: 4800, type 2: 1600)" "types = { 1 = \"fluid\", 2 = \"fluid\" }"
grep -q "^particles: 6400 fluid, 0 solid" kind.out || fail "kind = fluid: $(cat kind.out)"
sed 's/^types = .*/kind = "solid"\nmaterial = "rock"/' from-lammps.toml > kind-solid.toml
expect_rc 0 kind-solid "$PFSPH" export kind-solid.toml --out all-rock.csv
err_has kind-solid "become 'rock' solid" "types = { 1 = \"rock\", 2 = \"rock\" }"
sed 's/^types = .*/types = { 1 = "rock", 2 = "rock" }/' from-lammps.toml > alike.toml
expect_rc 0 alike "$PFSPH" export alike.toml --out all-rock2.csv
no_warning alike
cmp -s <(grep -v '^#' all-rock.csv) <(grep -v '^#' all-rock2.csv) || fail "kind = solid and types alike differ"
sed -e 's/"fracture.data"/"walls-only.data"/' -e 's/^types = .*/kind = "solid"\nmaterial = "rock"/' from-lammps.toml > one.toml
expect_rc 0 one "$PFSPH" export one.toml --out walls.csv
no_warning one

# (d) Export as atom style sph: the file read_data expects, and the same particles again.
expect_rc 0 exp-data "$PFSPH" export from-lammps.toml --out out.data --atom-style sph
# (the types are pfsph's, not the imported file's 1 rock, 2 water: the summary says so)
grep -qxF "LAMMPS types: 1 fluid (1600), 2 rock (4800); a LAMMPS input groups the atoms by these numbers" exp-data.out ||
  fail "export's summary: $(cat exp-data.out)"
/usr/bin/python3 - out.data <<'PY' || fail "out.data is not a LAMMPS data file of atom style sph (above)"
import sys
lines = open(sys.argv[1]).read().split("\n")
head, i, counts, box = lines[0], 1, {}, {}
while i < len(lines) and not lines[i].strip().startswith(("Masses", "Atoms")):
    w = lines[i].split("#")[0].split()
    if w[-2:] == ["atom", "types"]: counts["types"] = int(w[0])
    elif w[-1:] == ["atoms"]: counts["atoms"] = int(w[0])
    elif len(w) == 4 and w[2].endswith("lo"): box[w[2][0]] = (float(w[0]), float(w[1]))
    i += 1
assert set(box) == {"x", "y", "z"} and "atoms" in counts and "types" in counts, (counts, box)
sections = {}
while i < len(lines):
    name = lines[i].split("#")
    key, style = name[0].strip(), name[1].strip() if len(name) > 1 else ""
    assert key in ("Masses", "Atoms", "Velocities"), f"line {i + 1}: unexpected section {lines[i]!r}"
    assert lines[i + 1].strip() == "", f"line {i + 2}: a section keyword is followed by a blank line"
    i += 2
    body = []
    while i < len(lines) and lines[i].strip():
        body.append(lines[i].split("#")[0].split()); i += 1
    sections[key] = (style, body)
    while i < len(lines) and not lines[i].strip(): i += 1
style, atoms = sections["Atoms"]
assert style == "sph", style
assert len(atoms) == counts["atoms"], (len(atoms), counts)
masses = {int(m[0]) for m in sections["Masses"][1]}
assert masses == set(range(1, counts["types"] + 1)), masses
ids = set()
for a in atoms:
    assert len(a) == 8, a                      # id type rho esph cv x y z
    n, t = int(a[0]), int(a[1])
    assert 1 <= t <= counts["types"] and n not in ids, a
    ids.add(n)
    assert float(a[2]) == 1000.0, a            # rho = rho0
    for k, axis in enumerate("xyz"):
        lo, hi = box[axis]
        assert lo <= float(a[5 + k]) < hi, (a, axis, box[axis])
print(f"out.data: {len(atoms)} atoms of {counts['types']} types, atom style sph")
PY
sed 's/"fracture.data"/"out.data"/' from-lammps.toml | sed '/^offset/d' | sed '/^types/d' > back.toml
expect_rc 0 back "$PFSPH" export back.toml --out back.data --atom-style sph
no_warning back
diff <(tail -n +2 out.data) <(tail -n +2 back.data) > /dev/null || fail "out.data: the round trip differs"

# A snapshot whose water has gone past a closed side (less than the h (1 + skin) / 2 a run
# allows): its export warns that the file's box (the domain) does not hold those atoms.
cat > fall.toml <<'TOML'
[domain]
lo = [0.0, 0.0, 0.0]
hi = [2.0e-3, 2.0e-3, 2.0e-3]
[particles]
dx = 2.0e-4
h = 6.84e-4
[fluid]
c = 2.5
s_ff = 1.0e-5
[time]
max_steps = 30
[[body]]
name = "water"
lo = [0.0, 0.0, 0.0]
hi = [2.0e-3, 1.0e-3, 2.0e-3]
velocity = [0.0, -0.5, 0.0]
TOML
expect_rc 0 fall "$PFSPH" run fall.toml --out fall --threads 1 --quiet
first=$(ls fall/snapshots/snap_*.vtu | head -1) last=$(ls fall/snapshots/snap_*.vtu | tail -1)
expect_rc 0 fall-first "$PFSPH" export "$first" --out first.data
no_warning fall-first
expect_rc 0 fall-last "$PFSPH" export "$last" --out last.data
err_has fall-last "--out last.data: " "of the snapshot's particles lie outside the domain along its closed axes (" \
  "below ylo 0 (by up to " "LAMMPS read_data (boundary f) does not assign atoms outside the box"
below=$(awk '/^Atoms/ { on = 1; next } /^Velocities/ { on = 0 } on && NF == 5 && $4 < 0 { n++ } END { print n + 0 }' last.data)
(( below > 0 )) || fail "last.data: no atom below ylo, so the warning had nothing to say"
grep -qF "$below below ylo 0" fall-last.err || fail "the warning does not count the $below atoms below ylo: $(cat fall-last.err)"

echo "cli_lammps_migration_test: OK"
