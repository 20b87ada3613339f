# ftcbed: two commands do everything on a fresh machine with Python 3.11.
#   make run   - set up .venv, install, fly the paper scenario, print where outputs went
#   make test  - set up .venv if needed and run the whole test suite
#   make test-fast - the same without the tests marked slow (the inner loop)
#   make lint  - ruff over the tree, mypy over the product packages (.ci/typecheck.sh)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/paper-calm

.PHONY: install run test test-fast test-timings lint bench benchmark-docs mutation clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,dask,gym,control,lint]'
	$(PYENV) FTCBED_JIT=1 $(BIN)/python -m ftcbed.warmup
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/ftcbed run scenarios/paper-calm.yaml --out $(OUT)

# the test runs write and read bytecode (__pycache__/, git-ignored; pytest's rewritten test
# modules too) also where PYTHONDONTWRITEBYTECODE is set, as in this machine's sessions:
# without it each pytest worker and each CLI subprocess compiles every module again
# (docs/testing.md, "Suite speed")
PYENV := PYTHONDONTWRITEBYTECODE=

# JOBS: pytest-xdist workers (the suite is CPU-bound: one per core)
JOBS ?= 2

# the kernels' tests once more as Python (FTCBED_JIT=0): what the compiled run guards,
# the Python source of the same kernels must pass too (a check in one mode only is a gap)
KERNEL_TESTS := tests/test_observer.py tests/test_filters.py tests/test_law_records.py \
	tests/test_baselines.py tests/test_ideal_kernel.py tests/test_jsbsim_kernel.py \
	tests/test_fault_signs.py tests/test_gym_batch.py tests/test_airspeed_hold.py \
	tests/test_backstepping_design.py

test: $(STAMP)
	$(PYENV) MPLBACKEND=Agg $(BIN)/python -m pytest -q -n $(JOBS)
	$(PYENV) FTCBED_JIT=0 MPLBACKEND=Agg $(BIN)/python -m pytest -q -n $(JOBS) -m "not slow" $(KERNEL_TESTS)

test-fast: $(STAMP)
	$(PYENV) MPLBACKEND=Agg $(BIN)/python -m pytest -q -n $(JOBS) -m "not slow"

# the wall times of test-fast and of test's two passes, each with the load average before
# and after, and the 20 slowest tests as markdown (docs/testing.md, "Suite speed")
test-timings: $(STAMP)
	$(BIN)/python tests/timings.py --jobs $(JOBS)

# ruff over everything, mypy over the product packages (settings: pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .
	MYPY=$(BIN)/mypy .ci/typecheck.sh

bench: $(STAMP)
	$(BIN)/python bench/run_bench.py

# the FTC benchmark's leaderboard (docs/benchmark.md): the built-in laws and the example
# plug-in on the quick tier, then the report, docs/benchmark.md's tables and the page's
# screenshot (needs Debian's chromium). BENCH_OUT keeps the run stores (resumable).
BENCH_OUT ?= out/benchmark
BENCH_LAWS ?= proposed fractional pid pitch_pi:PitchPI
benchmark-docs: $(STAMP)
	for law in $(BENCH_LAWS); do \
	  PYTHONPATH=examples $(BIN)/ftcbed benchmark run ftc-uav-v1 --tier quick --jobs $(JOBS) \
	    --controller $$law --out $(BENCH_OUT)/$$(echo $$law | tr : _) || exit $$?; done
	$(BIN)/ftcbed benchmark report $(foreach l,$(BENCH_LAWS),$(BENCH_OUT)/$(subst :,_,$(l))) \
	  --out $(BENCH_OUT)/report --docs docs/benchmark.md

# mutation testing (docs/testing.md): MODULE is one or more keys of MODULES in
# tests/mutation/run_mutation.py (ideal wind observer filter metrics proposed backstepping fractional
# smooth_sign actuator_model airspeed_hold prefilter pid paper_model actuator faults sensors dryden trim fcs
# store telemetry schema) or all; SAMPLE
# mutants each (seeded); one module at a time, niced: hours of CPU for all
MODULE ?= ideal
SAMPLE ?= 30
mutation: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[mutation]'
	nice -n 10 $(BIN)/python tests/mutation/run_mutation.py $(MODULE) --sample $(SAMPLE) \
	  --out-dir out/mutation

clean:
	rm -rf $(VENV) out
