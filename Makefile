# drillstring_monitor: everything starts from a fresh clone with only python3 (3.11+).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
REQS   := requirements.txt requirements-dev.txt
STAMP  := $(VENV)/.installed-$(shell cat $(REQS) setup.py | cksum | cut -d' ' -f1)
OUT    ?= out
PYTEST_FLAGS ?=
# `make test` and `make check` run the tests on this many pytest-xdist workers (2: this project's 2-core
# machines; `TEST_WORKERS=0` runs them in one process). The ROS tests take a free DDS domain each from the
# per-host lock files (test/ros/ros_helpers.py), so workers never share a graph. worksteal: a worker that is
# done takes tests from the other's queue (the slowest tests take a minute; a fixed split ended unbalanced).
# `make test-slow` stays in one process: its soaks measure losses and rates on an otherwise idle machine
TEST_WORKERS ?= 2
XDIST := -n $(TEST_WORKERS) --dist worksteal
# one BLAS thread per process, as the console scripts do (drillstring_sim/cli/entry.py): OpenBLAS's
# spinning threads double the CPU time of these few-state matrices on a busy 2-core machine
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: venv demo check test test-slow bench bags lint format-check format typecheck clean

venv: $(STAMP)

# the runtime's pins and the tools' pins in one resolve (requirements.txt, requirements-dev.txt)
$(STAMP): $(REQS) setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt -r requirements-dev.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	rm -f $(VENV)/.installed-* && touch $@

demo: venv
	$(BIN)/drillstring_monitor demo --output $(OUT)

# everything a submission must pass: lint, format, types, tests
check: lint format-check typecheck
	$(BIN)/python -m pytest -q -m "not slow" $(XDIST) $(PYTEST_FLAGS) test

# the tests, after lint and the format check (cheap, and what a reviewer reads first)
test: lint format-check
	$(BIN)/python -m pytest -q -m "not slow" $(XDIST) $(PYTEST_FLAGS) test

test-slow: venv
	$(BIN)/python -m pytest -q -m slow $(PYTEST_FLAGS) test

bench: venv
	$(BIN)/python bench/run.py

lint: venv
	$(BIN)/ruff check .

format-check: venv
	$(BIN)/ruff format --check .

format: venv
	$(BIN)/ruff format .

# mypy over both packages' core/ (configuration: setup.cfg's [mypy])
typecheck: venv
	$(BIN)/mypy

bags: venv
	$(BIN)/python bags/make_bags.py

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info .pytest_cache .mypy_cache
