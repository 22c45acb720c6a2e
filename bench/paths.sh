# Sourced by the bench scripts before they cd to the repository: the caller's paths
# (PFSPH_BIN, PFSPH_BENCH_OUT, case arguments) stay the caller's.
CALLER_DIR="$PWD"
from_caller() { if [[ "$1" = /* ]]; then printf '%s' "$1"; else printf '%s/%s' "$CALLER_DIR" "$1"; fi; }
# The pfsph binary: PFSPH_BIN (a bare name is a command on PATH, as in a shell) or ROOT's build.
pfsph_binary() {
    local p="${PFSPH_BIN:-$1/build/pfsph}"
    if [[ "$p" == */* ]]; then from_caller "$p"; else command -v "$p" || printf '%s' "$p"; fi
}
