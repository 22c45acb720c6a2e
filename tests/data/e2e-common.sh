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
# The analyze message tests' checks (fail: the sourcing script's):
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
# err_has LABEL TEXT...: every TEXT in LABEL's stderr; err_lacks LABEL TEXT...: none of them
err_has() { local l=$1 t; shift; for t in "$@"; do grep -qF -- "$t" "$l.err" || fail "$l: expected '$t' in: $(cat "$l.err")"; done; }
err_lacks() { local l=$1 t; shift; for t in "$@"; do ! grep -qF -- "$t" "$l.err" || fail "$l: unexpected '$t' in: $(cat "$l.err")"; done; }
# no_warning LABEL: nothing on LABEL's stderr
no_warning() { [[ ! -s $1.err ]] || fail "$1: unexpected stderr: $(cat "$1.err")"; }
# json_warning FILE TEXT: the JSON's `warning` holds TEXT
json_warning() {
  /usr/bin/python3 -c "import json, sys; sys.exit(0 if sys.argv[2] in json.load(open(sys.argv[1])).get('warning', '') else 1)" "$1" "$2" ||
    fail "$1: no '$2' in its warning: $(/usr/bin/python3 -c "import json, sys; print(json.load(open(sys.argv[1])).get('warning'))" "$1")"
}
