# Shared set-up of the end-to-end CLI tests (sourced, not run): arguments, the tiny case,
# a fresh work directory (kept on failure with PFSPH_KEEP_TEST_DIR=1), cd into it.
# Usage: source tests/data/e2e-common.sh; e2e_setup <name> "$@"
e2e_setup() {
  local name=$1
  shift
  [[ $# -ge 2 ]] || { echo "usage: $0 <pfsph binary> <source dir>" >&2; exit 2; }
  PFSPH=$(readlink -f "$1")
  SRC=$(readlink -f "$2")
  CASE="$SRC/tests/data/e2e-tiny.toml"
  export PFSPH_TEST_DATA="$SRC/tests/data"  # python helpers (vtu_reader.py)
  [[ -x "$PFSPH" ]] || { echo "FAIL: $PFSPH is not an executable" >&2; exit 1; }
  [[ -f "$CASE" ]] || { echo "FAIL: test case $CASE is missing" >&2; exit 1; }
  WORK=$(mktemp -d "${TMPDIR:-/tmp}/pfsph-$name.XXXXXX")
  trap e2e_cleanup EXIT
  cd "$WORK"
}
e2e_cleanup() {
  local rc=$?
  if [[ $rc -ne 0 && ${PFSPH_KEEP_TEST_DIR:-0} == 1 ]]; then
    echo "(work directory kept: $WORK)" >&2
  else
    rm -rf "$WORK"
    [[ $rc -eq 0 ]] || echo "(set PFSPH_KEEP_TEST_DIR=1 to keep the work directory)" >&2
  fi
}
# expect_rc WANT LABEL COMMAND...: runs COMMAND, stdout to LABEL.out and stderr to LABEL.err;
# fails (the sourcing script's `fail`) unless it exits WANT.
expect_rc() {
  local want=$1 label=$2
  shift 2
  local rc=0
  "$@" > "$label.out" 2> "$label.err" || rc=$?
  [[ $rc -eq $want ]] || { cat "$label.err" >&2; fail "$label: '$*' exited with $rc, expected $want"; }
}
