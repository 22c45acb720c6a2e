#!/usr/bin/env bash
# Start-up errors on several processes are collective (mpirun with a different command line
# per rank, as a node that cannot see the case file would give): the rank that fails alone
# is named, its error printed once, every rank exits 2 and nothing hangs:
#  (a) the case file missing on rank 1, and on rank 0;
#  (b) a --set of an unknown key on rank 1 only;
#  (c) a case that resolves to other values on rank 1 (its --set): refused, naming rank 1;
#  (d) a restart directory missing on rank 1;
#  (e) errors every rank meets are said once, as before (no rank named);
#  (f) without --threads each rank takes its share of the node's hardware threads (2 ranks
#      unbound: half of those their mask allows; it took all of them on each rank, 10x
#      slower, and under a mask of fewer cores than the node's still all of the mask), said and in
#      run.json; more threads than the node has over its ranks are warned of (and listed in
#      run.json's warnings, as every printed warning); SIGUSR1 to
#      mpirun stops every rank with a checkpoint, exit 4, and a hint that keeps the threads.
#
# Usage (ctest does this): bash tests/cli_mpi_start_test.sh <pfsph binary> <source dir>
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/data/e2e-common.sh"
e2e_setup cli-mpi-start "$@"

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "--- $*"; }
command -v mpirun >/dev/null || fail "mpirun not found (scripts/install-deps.sh installs openmpi-bin)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(timeout 120 mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1)
ONE=(-np 1 "$PFSPH" run)
# once LABEL TEXT: TEXT exactly once in LABEL's stderr
once() { [[ $(grep -cF -- "$2" "$1.err") -eq 1 ]] || fail "$1: expected '$2' once in: $(cat "$1.err")"; }

step "(a) the case file missing on one rank"
expect_rc 2 missing1 "${MPIRUN[@]}" "${ONE[@]}" "$CASE" --out o --threads 1 : "${ONE[@]}" nosuch.toml --out o --threads 1
once missing1 "pfsph: error on rank 1: nosuch.toml: no such file (expected a case file (TOML))"
once missing1 "the start is refused on all 2 ranks"
[[ ! -e o ]] || fail "(a) the refused start wrote $(ls o)"
expect_rc 2 missing0 "${MPIRUN[@]}" "${ONE[@]}" nosuch.toml --out o --threads 1 : "${ONE[@]}" "$CASE" --out o --threads 1
once missing0 "pfsph: error on rank 0: nosuch.toml: no such file"

step "(b) an unknown key on one rank"
expect_rc 2 badkey "${MPIRUN[@]}" "${ONE[@]}" "$CASE" --out o --threads 1 : "${ONE[@]}" "$CASE" --out o --threads 1 --set fluid.nosuch=1
once badkey "pfsph: error on rank 1: $CASE: --set fluid.nosuch=1: unknown key 'fluid.nosuch'"

step "(c) another case on one rank"
expect_rc 2 other "${MPIRUN[@]}" "${ONE[@]}" "$CASE" --out o --threads 1 : "${ONE[@]}" "$CASE" --out o --threads 1 --set fluid.c=3
once other "pfsph: error: rank 1 read another case than rank 0"
expect_rc 2 otherargs "${MPIRUN[@]}" "${ONE[@]}" "$CASE" --out o --threads 1 : "${ONE[@]}" "$CASE" --out p --threads 1
once otherargs "pfsph: error: rank 1 got other arguments than rank 0"
[[ ! -e o && ! -e p ]] || fail "(c) a refused start wrote its directory"

step "(d) a restart directory missing on one rank"
expect_rc 0 first "$PFSPH" run "$CASE" --out r --threads 1 --quiet --set time.max_steps=2
expect_rc 2 restart1 "${MPIRUN[@]}" "${ONE[@]}" --restart r --threads 1 : "${ONE[@]}" --restart nosuch --threads 1
once restart1 "pfsph: error on rank 1: --restart nosuch: no such directory"

step "(e) an error of every rank: said once, as on one process"
expect_rc 2 all "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out o --threads 1 --set fluid.nosuch=1
once all "pfsph: error: $CASE: --set fluid.nosuch=1: unknown key 'fluid.nosuch'"
err_lacks all "on rank"

step "(f) threads per rank without --threads; SIGUSR1 under mpirun"
cpus=$(nproc --all)
# (the 2 ranks share the test's mask, the whole node or fewer cores: half of them each)
share=$(( $(nproc) / 2 > 0 ? $(nproc) / 2 : 1 ))
expect_rc 0 share "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out share --set time.max_steps=3
err_has share "$share thread$([[ $share -eq 1 ]] || echo s) on each of 2 ranks"
err_lacks share "warning"
python3 -c "import json, sys; t = json.load(open('share/run.json'))['threads']; sys.exit(0 if t == $share else f'threads {t}')" ||
  fail "(f) run.json's threads"
many=$(( cpus + 1 ))
expect_rc 0 many "${MPIRUN[@]}" -np 2 "$PFSPH" run "$CASE" --out many --set time.max_steps=1 --threads $many
once many "pfsph: warning: 2 ranks on a node x $many threads each = $(( 2 * many )) threads, but the node has $cpus hardware threads"
python3 -c "import json, sys; w = json.load(open('many/run.json'))['warnings']; sys.exit(0 if any('threads, but the node has' in x for x in w) else w)" ||
  fail "(f) run.json lacks the warning of more threads than the node has"
# (mpirun itself, not under timeout: timeout would die of the signal)
"${MPIRUN[@]:2}" -np 2 "$PFSPH" run "$CASE" --out usr1 --set time.max_steps=100000000 --set time.end=0 \
  --set output.series_every=10 > usr1.out 2> usr1.err &
pid=$!
for _ in $(seq 1 600); do
  [[ -f usr1/series.csv && $(wc -l < usr1/series.csv) -ge 4 ]] && break
  sleep 0.1
done
kill -USR1 $pid
rc=0
wait $pid || rc=$?
[[ $rc -eq 4 ]] || fail "(f) SIGUSR1 to mpirun: exit $rc, expected 4: $(cat usr1.err)"
python3 -c "import json, sys; j = json.load(open('usr1/run.json')); sys.exit(0 if j['status'] == 'interrupted' and 'SIGUSR1' in j['reason'] else j['status'])" ||
  fail "(f) SIGUSR1: run.json"
once usr1 "continue with: mpirun -np 2 pfsph run --restart usr1 --threads $share (or on another number of ranks)"
echo "PASS"
