#!/usr/bin/env bash
# The benchmark scripts' own argument handling, without running a benchmark: a stand-in
# pfsph records how it was called and fails, so each script stops at its first run.
# - PFSPH_BIN and case arguments relative to the caller's directory are found (the scripts
#   cd to the repository first; before, a relative path was looked up there);
# - mpi_memory.sh's default rank list "2 4 8" is accepted (it had been refused), a bad
#   list is refused.
#
# Usage (ctest does this): bash tests/bench_scripts_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup bench-scripts "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
mkdir -p caller/bin
cat > caller/bin/fake-pfsph <<EOF
#!/usr/bin/env bash
printf '%s\n' "\$@" > "$WORK/calls.txt"
exit 3
EOF
chmod +x caller/bin/fake-pfsph
cp "$CASE" caller/my-case.toml
cd caller

# mpi_memory.sh: the default ranks pass the check; the relative binary and case are found.
export PFSPH_BIN=bin/fake-pfsph
export PFSPH_BENCH_OUT=bench-out  # (not the source tree's bench/out)
expect_rc 1 mem bash "$SRC/bench/mpi_memory.sh" --steps 1 my-case.toml
grep -q "on one process failed" mem.out || fail "mpi_memory.sh: $(cat mem.out mem.err)"
[[ -f "$WORK/calls.txt" ]] || fail "mpi_memory.sh did not call the relative PFSPH_BIN"
grep -qx "$WORK/caller/my-case.toml" "$WORK/calls.txt" || fail "mpi_memory.sh, the case: $(cat "$WORK/calls.txt")"
expect_rc 2 mem-bad bash "$SRC/bench/mpi_memory.sh" --ranks "2 x"
grep -q "expects integers of at least 2, got '2 x'" mem-bad.out || fail "mpi_memory.sh: $(cat mem-bad.out)"
expect_rc 2 mem-one bash "$SRC/bench/mpi_memory.sh" --ranks 1

# mpi_cost.sh: the same.
rm -f "$WORK/calls.txt"
expect_rc 1 cost bash "$SRC/bench/mpi_cost.sh" --reps 1 --steps 1 my-case.toml
[[ -f "$WORK/calls.txt" ]] || fail "mpi_cost.sh did not call the relative PFSPH_BIN: $(cat cost.out)"
grep -qx "$WORK/caller/my-case.toml" "$WORK/calls.txt" || fail "mpi_cost.sh, the case: $(cat "$WORK/calls.txt")"

# inflow_cost.sh and richards_cost.sh write their own cases: the binary is found.
for s in inflow_cost richards_cost; do
    rm -f "$WORK/calls.txt"
    rc=0
    bash "$SRC/bench/$s.sh" --reps 1 --steps 1 > "$s.out" 2>&1 || rc=$?
    [[ $rc -ne 0 ]] || fail "$s.sh succeeded with a failing pfsph"
    [[ -f "$WORK/calls.txt" ]] || fail "$s.sh did not call the relative PFSPH_BIN: $(cat "$s.out")"
done

# A binary that is not there is named by the path the script looked at.
expect_rc 2 none env PFSPH_BIN=bin/none bash "$SRC/bench/mpi_cost.sh"
grep -q "not found at $WORK/caller/bin/none " none.out || fail "mpi_cost.sh, a missing binary: $(cat none.out)"

[[ -d bench-out/mpi && -d bench-out/mpi-memory ]] || fail "PFSPH_BENCH_OUT was not used: $(ls)"
echo "bench scripts: ok"
