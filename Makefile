# drillstring_monitor: everything starts from a fresh clone with only python3 (3.11+).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat requirements.txt setup.py | cksum | cut -d' ' -f1)
OUT    ?= out
PYTEST_FLAGS ?=
# one BLAS thread per process, as the console scripts do (drillstring_sim/cli/entry.py): OpenBLAS's
# spinning threads double the CPU time of these few-state matrices on a busy 2-core machine
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: venv demo test test-slow bench bags lint clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	rm -f $(VENV)/.installed-* && touch $@

demo: venv
	$(BIN)/drillstring_monitor demo --output $(OUT)

test: venv
	$(BIN)/python -m pytest -q -m "not slow" $(PYTEST_FLAGS) test

test-slow: venv
	$(BIN)/python -m pytest -q -m slow $(PYTEST_FLAGS) test

bench: venv
	$(BIN)/python bench/run.py

lint: venv
	$(BIN)/ruff check .

bags: venv
	$(BIN)/python bags/make_bags.py

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info .pytest_cache
