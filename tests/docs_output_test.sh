#!/usr/bin/env bash
# docs/output.md against a real run, so that the reference cannot drift from the code:
#  (a) the tiny case (no held-head body): every series.csv column of its header is a row of
#      docs/output.md's series.csv table and every row of that table is in the header, but
#      the rows whose "present" cell says "only ..." (those must be absent here); the same
#      for the DataArray names of its first snapshot against the snapshot table;
#  (b) a column held at its head (tests/data/e2e-column-two-held.toml): every column and
#      every array it writes is documented (a `name.<body>` row stands for name.ANY), and
#      `head_fixed`, documented as "only" in such a case, is there;
#  (c) a column under rain (tests/data/e2e-matrix-source.toml): the same, with the matrix
#      source's columns.
#
# Usage (ctest does this): bash tests/docs_output_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup docs-output "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
DOC="$SRC/docs/output.md"
[[ -f $DOC ]] || fail "$DOC is missing"

# check_against_doc RUN_DIR MODE: MODE "both" (the tiny case) or "written" (only what is
# written must be documented; the "only ..." rows listed in $RUN_DIR.need must be there).
check_against_doc() {
  /usr/bin/python3 - "$DOC" "$1" "$2" <<'PY'
import re, sys
sys.path.insert(0, __import__("os").environ["PFSPH_TEST_DATA"])
from vtu_reader import read_vtu

doc, run, mode = sys.argv[1:4]
text = open(doc, encoding="utf-8").read()

def table(section):
    """The first table of `## section`: {name: conditional} from rows `| `name` | ... | present |`."""
    m = re.search(rf"^## {re.escape(section)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    if not m: sys.exit(f"FAIL: {doc}: no section '## {section}'")
    rows, started = {}, False
    for line in m.group(1).splitlines():
        if not line.startswith("|"):
            if started: break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not cells or not cells[0].startswith("`"):
            continue
        started = True
        name = cells[0].strip("`")
        rows[name] = cells[-1].startswith("only")
    if not rows: sys.exit(f"FAIL: {doc}: no table rows in '## {section}'")
    return rows

def matches(name, documented):
    """A documented `a.<body>` stands for a.ANY."""
    if "<" in documented:
        return re.fullmatch(re.escape(documented.split("<")[0]) + r".+", name) is not None
    return name == documented

def compare(what, written, rows):
    errors = []
    for w in written:
        if not any(matches(w, d) for d in rows):
            errors.append(f"{what}: '{w}' is written but not in docs/output.md's table")
    for d, only in rows.items():
        present = any(matches(w, d) for w in written)
        if mode == "both" and not only and not present:
            errors.append(f"{what}: '{d}' is in docs/output.md's table but not written by {run}")
        if mode == "both" and only and present:
            errors.append(f"{what}: '{d}' is documented as 'only ...' but written by {run}, a case without it")
    return errors

header = open(f"{run}/series.csv").readline().rstrip("\n").split(",")
n, t, s, arrays = read_vtu(f"{run}/snapshots/snap_000000.vtu", lambda m: sys.exit("FAIL: " + m))
raw = open(f"{run}/snapshots/snap_000000.vtu", "rb").read()
names = re.findall(rb'<DataArray type="\w+" Name="([^"]+)"', raw[: raw.find(b"<AppendedData")])
names = [x.decode() for x in names]
errors = compare("series.csv", header, table("series.csv"))
errors += compare("snapshot", names, table("Snapshots"))
if mode == "written":
    for need in open(f"{run}.need").read().split():
        if not any(matches(w, need) for w in header + names):
            errors.append(f"'{need}' (documented 'only' in such a case) is not written by {run}")
if errors:
    sys.exit("FAIL: " + "\n".join(errors))
print(f"{run}: {len(header)} series columns, {len(names)} snapshot arrays match docs/output.md")
PY
}

step "(a) the tiny case: both ways"
expect_rc 0 tiny "$PFSPH" run "$CASE" --out tiny --threads 1 --quiet --set time.max_steps=10 \
  --set output.snapshot_every=0 --set output.checkpoint_every=0
check_against_doc tiny both || fail "(a) docs/output.md and the tiny run differ"

step "(b) a held-head column: what it writes is documented"
expect_rc 0 held "$PFSPH" run "$SRC/tests/data/e2e-column-two-held.toml" --out held --threads 1 --quiet \
  --set time.end=1 --set output.snapshot_every=0
printf "head_fixed\nwater_boundary_in.held-top\n" > held.need
check_against_doc held written || fail "(b) docs/output.md lacks what the held-head run writes"

step "(c) a column under rain: the matrix source's columns are documented"
expect_rc 0 rain "$PFSPH" run "$SRC/tests/data/e2e-matrix-source.toml" --out rain --threads 1 --quiet \
  --set time.end=10 --set output.snapshot_every=0
printf "water_source_in\nwater_source_requested\nwater_source_in.rain\n" > rain.need
check_against_doc rain written || fail "(c) docs/output.md lacks what the matrix-source run writes"

echo "PASS"
