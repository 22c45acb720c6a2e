#!/usr/bin/env bash
# Bad input gets a clear error, never a crash or a hang: a short, seeded campaign of
# scripts/fuzz_cases.py (random changes to the shipped case files, to a particle file a
# case reads, and random --set overrides: pfsph check, then a few steps of each case check
# accepts; a run's directory changed, then continued with --restart; a run's output changed,
# then analysed). Fails on any
# finding: an exit code other than pfsph's, a signal, a timeout without a warning, or an
# error message that names neither the case nor the particle file. `make fuzz` runs longer
# campaigns.
set -euo pipefail
source "$(dirname "$0")/data/e2e-common.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
e2e_setup fuzz "$@"

for target in cases particles sets restart analyze; do
  rc=0
  python3 "$SRC/scripts/fuzz_cases.py" --pfsph "$PFSPH" --target $target --trials 120 --seed 29 \
    --time-limit 60 --keep kept > $target.log 2> $target.err || rc=$?
  cat $target.log
  [[ $rc -eq 0 ]] || fail "$target: the fuzzer found something (or failed, exit $rc): $(tail -5 $target.err)"
  grep -q "^fuzz: trials=120 .* findings=0$" $target.log || fail "$target: no summary line"
  # (a campaign in which every case was refused would test only the parser)
  accepted=$(sed -n 's/.* accepted=\([0-9]*\) .*/\1/p' $target.log)
  # (most random --set values are refused: fewer are accepted there)
  want=5; [[ $target == sets ]] && want=2
  [[ $accepted -ge $want ]] || fail "$target: only $accepted of 120 changed cases were accepted and run"
done
echo "PASS"
