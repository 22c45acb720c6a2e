# pfsph: the README's commands. Each target installs what is missing, builds and runs.
BUILD ?= build
JOBS ?= $(shell getconf _NPROCESSORS_ONLN)
STUDY ?=

.PHONY: all deps build demo test validate bench fuzz clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# The built-in default case: a water droplet settling on a flat hydrophobic surface.
demo: build
	@$(BUILD)/pfsph run cases/droplet-flat.toml --out out/demo --force
	@echo "demo: output in out/demo (open out/demo/snapshots.pvd in ParaView; series in out/demo/series.csv)"

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# Physics validation studies (long; see docs/validation.md). STUDY=<name> runs one, GROUP=
# engine|fractures|matrix one capability's (engine: about 15 min);
# SET="key=value ..." overrides case keys in every run and VALIDATE_OUT=DIR keeps such a
# sensitivity study's results apart from validation/out; RANKS=N runs every case on N MPI
# ranks (with THREADS=T threads each, default 1); JOBS=N runs a study's independent runs N
# at a time (default 2, with 2/N threads each; 1: one at a time).
validate: build
	@python3 validation/validate.py --pfsph $(BUILD)/pfsph $(if $(STUDY),--study $(STUDY),) \
	  $(foreach g,$(GROUP),--group $(g)) \
	  $(foreach s,$(SET),--set $(s)) $(if $(VALIDATE_OUT),--out $(VALIDATE_OUT),) \
	  $(if $(RANKS),--ranks $(RANKS) --threads $(or $(THREADS),1),) $(if $(JOBS),--jobs $(JOBS),)

bench: build
	@bash scripts/install-deps.sh bench
	@bash bench/run_bench.sh

# Bad input must get a clear error, never a crash or a hang: random changes to the shipped
# cases, to a particle file a case reads, random --set overrides, a run's directory changed
# before a restart, a run's output changed before `pfsph analyze` (scripts/fuzz_cases.py;
# `make test` runs 120 of each).
# TRIALS=N per target (default 2000), SEED=S (the same seed, the same trials).
fuzz: build
	@python3 scripts/fuzz_cases.py --pfsph $(BUILD)/pfsph --target cases --trials $(or $(TRIALS),2000) --seed $(or $(SEED),1) --keep fuzz-findings
	@python3 scripts/fuzz_cases.py --pfsph $(BUILD)/pfsph --target particles --trials $(or $(TRIALS),2000) --seed $(or $(SEED),1) --keep fuzz-findings
	@python3 scripts/fuzz_cases.py --pfsph $(BUILD)/pfsph --target sets --trials $(or $(TRIALS),2000) --seed $(or $(SEED),1) --keep fuzz-findings
	@python3 scripts/fuzz_cases.py --pfsph $(BUILD)/pfsph --target restart --trials $(or $(TRIALS),2000) --seed $(or $(SEED),1) --keep fuzz-findings
	@python3 scripts/fuzz_cases.py --pfsph $(BUILD)/pfsph --target analyze --trials $(or $(TRIALS),2000) --seed $(or $(SEED),1) --keep fuzz-findings

clean:
	rm -rf $(BUILD)
